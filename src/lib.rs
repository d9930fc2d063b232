//! # bevy_picture_character
//!
//! Turns a character in a picture into a rigged, textured 3D character and animates it with
//! motion capture in Bevy, after Chen, Dai, Hsiao and Nishita, "Creating and Animating 3D
//! Characters From an Image".
//!
//! What exists so far:
//!
//! * [`core`]: the fitting pipeline without the ECS, one module a stage of the paper:
//!   templates from glTF, the contour loop C, annotated joints (AnimatedDrawings'
//!   `char_cfg.yaml`) and pose adjustment (§3), the fitting view, the silhouette loop S,
//!   correspondences by vertex or by landmark (found from the skeleton's recognised body
//!   joints, by name or by shape) and their RON file, silhouette, skin (scale-free,
//!   cotangent or as-rigid-as-possible, held inside the outline and unfolded), skeleton and
//!   thickness fitting (§4.1–4.4), the picture as texture (§4.5, the back of the head from
//!   the drawn head's outline), the picture completed where the character was (exemplar
//!   inpainting), metrics ([`core::metrics::FitFigures`]) and an overlay picture;
//!   [`core::fit()`] runs the fitting stages.
//! * [`defaults`]: the project's default assets (a skinned humanoid mannequin template, a box
//!   template, generated pictures and BVH motions) and the deterministic generator that makes
//!   them; the files live under `assets/`.
//! * [`character`]: a fitted character as Bevy assets (mesh with texture coordinates and
//!   skin attributes, texture image, a matte material).
//! * [`motion`]: motion capture — [`motion::bvh`] reads BVH files of any common dialect
//!   (any rotation order, CRLF, centimetres or inches, Z up) into Y-up metres, also as Bevy
//!   assets; their joints are mapped onto any humanoid skeleton without a hand-written map,
//!   retargeted, made Bevy animation clips and played with cross-fades, or fed live frame by
//!   frame.
//! * [`export`]: `.glb` files with the `gltf` crate ([`export::glb`]: meshes, skins,
//!   embedded textures, animations) and a fitted character with its motions laid out for them
//!   ([`export::character`]).
//! * The `picture-character` tool (`src/bin/`): `fit` (one picture or a folder of drawings
//!   in parallel, to `.glb` with a JSON report), `render` (PNG frames or a turntable, headless)
//!   and `inspect` (skeletons and joint maps).
//! * [`render`]: a headless renderer that draws a Bevy scene into a PNG with no window, used
//!   by the tests and examples (on Mesa's lavapipe where there is no GPU).
//! * [`PictureCharacterPlugin`]: loads `.bvh` assets and plays motions (`PlayMotion`,
//!   `MotionStream`); the fitting and texturing systems will join it.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_picture_character::PictureCharacterPlugin;
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, PictureCharacterPlugin))
//!     .run();
//! ```

pub mod character;
pub mod core;
pub mod defaults;
pub mod export;
pub mod motion;
mod plugin;
pub mod render;

pub use plugin::PictureCharacterPlugin;

/// The types most apps need.
pub mod prelude {
    pub use crate::PictureCharacterPlugin;
}
