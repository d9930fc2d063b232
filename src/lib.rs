//! # bevy_picture_character
//!
//! Turns a character in a picture into a rigged, textured 3D character and animates it with
//! motion capture in Bevy, after Chen, Dai, Hsiao and Nishita, "Creating and Animating 3D
//! Characters From an Image".
//!
//! What exists so far:
//!
//! * [`core`]: the fitting pipeline without the ECS, one module a stage of the paper:
//!   templates from glTF, the character's coverage (from alpha, a mask, or estimated from the
//!   picture's background), the contour loop C, annotated joints (AnimatedDrawings'
//!   `char_cfg.yaml`) and pose adjustment (§3), the fitting view, the silhouette loop S,
//!   correspondences by vertex or by landmark (head top, hands, feet, armpits, neck sides,
//!   crotch, and across each limb; found from the skeleton's recognised body
//!   joints, by name or by shape) and their RON file, silhouette, skin (scale-free,
//!   cotangent or as-rigid-as-possible, held inside the outline, then its folds undone
//!   vertex by vertex), skeleton and thickness fitting (§4.1–4.4), the picture as texture
//!   (§4.5, the back of the head from the drawn head's outline, the surfaces seen edge-on
//!   given colours from inside the outline's stroke, whose width is measured from the
//!   picture), the picture completed where the character was (exemplar inpainting), metrics
//!   ([`core::metrics::FitFigures`]) and an overlay picture;
//!   [`core::fit()`] runs the fitting stages, and a [`core::FitSession`] keeps a fit whose
//!   correspondences can be dragged: each move re-solves the factored skin system.
//! * [`defaults`]: the project's default assets (a skinned humanoid mannequin template, a box
//!   template, generated pictures and BVH motions) and the deterministic generator that makes
//!   them; the files live under `assets/`.
//! * [`character`]: a fitted character as Bevy assets (mesh with both sets of texture
//!   coordinates and skin attributes, texture image, and its matte material: Bevy's PBR
//!   shader extended to read the well-seen coordinates where the texture would be stretched
//!   on screen, [`character::CharacterMaterial`]).
//! * [`motion`]: motion capture — [`motion::bvh`] reads BVH files of any common dialect
//!   (any rotation order, CRLF, centimetres or inches, Z up) into Y-up metres, also as Bevy
//!   assets; their joints are mapped onto any humanoid skeleton without a hand-written map,
//!   retargeted, made Bevy animation clips and played with cross-fades, or fed live frame by
//!   frame.
//! * [`export`]: `.glb` files with the `gltf` crate ([`export::glb`]: meshes, skins,
//!   embedded textures, the paint's reflectance, animations; or an animation appended to any
//!   `.glb`) and a fitted character with its motions laid out for them, or a motion added to
//!   any skinned character file ([`export::character`]).
//! * The `picture-character` tool (`src/bin/`): `fit` (one picture or a folder of drawings
//!   in parallel, to `.glb` with a JSON report), `retarget` (a motion added to a character
//!   file), `render` (PNG frames or a turntable, headless) and `inspect` (skeletons and joint
//!   maps).
//! * [`render`]: a headless renderer that draws a Bevy scene into a PNG with no window, used
//!   by the tests and examples (on Mesa's lavapipe where there is no GPU).
//! * [`plugin`] and [`PictureCharacterPlugin`]: the Bevy glue. Templates, correspondence
//!   files, joint files, BVH motions and `.picchar.ron` projects load as assets; a
//!   [`plugin::PictureCharacter`] on an entity is fitted on the `AsyncComputeTaskPool` (its
//!   progress in [`plugin::FitStatus`], the messages [`plugin::CharacterFitted`] and
//!   [`plugin::CharacterFitFailed`]; a change refits, the newest inputs win, a failure keeps
//!   the last good fit) and becomes a skinned, textured character with named joints and its
//!   motions as clips, playing in place; rigid props ([`core::prop`]) are fitted beside it and
//!   the completed picture stands behind them as a backdrop with a ground for the shadows
//!   ([`core::compose`]); [`plugin::FittedPictureCharacter::matching_camera`] sees it all as
//!   the picture was drawn.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_picture_character::prelude::*;
//!
//! fn setup(mut commands: Commands, assets: Res<AssetServer>) {
//!     // A project file names the picture, its masks, the template, the correspondences,
//!     // the motions and the props.
//!     commands.spawn(PictureCharacterProject(
//!         assets.load("pictures/room_scene/scene.picchar.ron"),
//!     ));
//!     // Or the parts by hand: a cut-out (its alpha is the mask) fitted by its joints.
//!     commands.spawn(
//!         PictureCharacter::new(
//!             assets.load("pictures/arms_out/cutout.png"),
//!             assets.load::<CharacterTemplate>("templates/mannequin.glb"),
//!             CorrespondenceSource::Joints(assets.load("pictures/arms_out/char_cfg.yaml")),
//!         )
//!         .with_motion(assets.load("motions/walk.bvh")),
//!     );
//! }
//!
//! /// A camera that sees the scene as the picture once it is fitted.
//! fn look(
//!     mut commands: Commands,
//!     mut fitted: MessageReader<CharacterFitted>,
//!     characters: Query<&FittedPictureCharacter>,
//! ) {
//!     for message in fitted.read() {
//!         if let Ok(character) = characters.get(message.entity) {
//!             let (projection, transform) = character.matching_camera();
//!             commands.spawn((Camera3d::default(), projection, transform));
//!         }
//!     }
//! }
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, PictureCharacterPlugin))
//!     .add_systems(Startup, setup)
//!     .add_systems(Update, look)
//!     .run();
//! ```
//!
//! Where this departs from `DESIGN.md`: the plugin is `src/plugin/` (assets, project files,
//! the fit's life on an entity, the background job, spawning); the editor does not exist yet.
//! A prop that carries the character has its top brought down to the character's feet (the
//! drawn top face's band kept as a rise along its back edge), so that a picture drawn a little
//! from above still gives a box to stand on ([`core::prop::FittedProp::carry`]).

pub mod character;
pub mod core;
pub mod defaults;
pub mod export;
pub mod motion;
pub mod plugin;
pub mod render;

pub use plugin::PictureCharacterPlugin;

/// The types most apps need.
pub mod prelude {
    pub use crate::plugin::{
        CharacterFitFailed, CharacterFitted, CharacterTemplate, CorrespondenceSource, FitStatus,
        FittedPictureCharacter, MaskSource, PictureCharacter, PictureCharacterProject, PictureProp,
    };
    pub use crate::{
        PictureCharacterPlugin,
        character::{CharacterMaterial, CharacterMaterialPlugin},
        motion::play::PlayMotion,
    };
}
