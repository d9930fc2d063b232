//! # bevy_picture_character
//!
//! Turns a character in a picture into a rigged, textured 3D character and animates it with
//! motion capture in Bevy, after Chen, Dai, Hsiao and Nishita, "Creating and Animating 3D
//! Characters From an Image": a skeleton-rigged template is fitted to the character's outline,
//! the picture becomes its texture, and BVH motions play on it through Bevy's skinning.
//!
//! ## Quick start
//!
//! Add [`PictureCharacterPlugins`] beside Bevy's `DefaultPlugins`, and spawn a
//! [`PictureCharacter`](plugin::PictureCharacter): a picture, a template, and how the
//! template meets the picture (the joints found in the character's outline,
//! [`CorrespondenceSource::Automatic`](core::CorrespondenceSource::Automatic); the picture's
//! annotated joints; or a correspondence file).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_picture_character::prelude::*;
//!
//! fn setup(mut commands: Commands, assets: Res<AssetServer>) {
//!     // A cut-out (its alpha is the mask) fitted by the joints found in its outline.
//!     commands.spawn(PictureCharacter::new(
//!         assets.load("pictures/step_forward/cutout.png"),
//!         assets.load::<CharacterTemplate>("templates/mannequin.glb"),
//!         CorrespondenceSource::Automatic,
//!     ));
//!     // One fitted by its annotated joints, walking.
//!     commands.spawn(
//!         PictureCharacter::new(
//!             assets.load("pictures/arms_out/cutout.png"),
//!             assets.load::<CharacterTemplate>("templates/mannequin.glb"),
//!             CorrespondenceSource::Joints(assets.load("pictures/arms_out/char_cfg.yaml")),
//!         )
//!         .with_motion(assets.load("motions/walk.bvh")),
//!     );
//!     // Or a project file naming the picture, its masks, the template, the
//!     // correspondences, the motions and the props.
//!     commands.spawn(PictureCharacterProject(
//!         assets.load("pictures/room_scene/scene.picchar.ron"),
//!     ));
//! }
//!
//! /// A camera that sees the scene as the picture, once the character is fitted.
//! fn look(
//!     fitted: On<CharacterFitted>,
//!     mut commands: Commands,
//!     characters: Query<&FittedPictureCharacter>,
//! ) {
//!     if let Ok(character) = characters.get(fitted.entity) {
//!         let (projection, transform) = character.matching_camera();
//!         commands.spawn((Camera3d::default(), projection, transform));
//!     }
//! }
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, PictureCharacterPlugins))
//!     .add_systems(Startup, setup)
//!     .add_observer(look)
//!     .run();
//! ```
//!
//! ## What you get
//!
//! The character is fitted in the background; its [`FitStatus`](plugin::FitStatus) says how
//! far it has come. When it is done the entity has a
//! [`FittedPictureCharacter`](plugin::FittedPictureCharacter): the skinned mesh, its named
//! joints, the texture and material, a clip for each motion (the first one playing), the
//! props and the room (below), and the camera that sees it as the picture was drawn; a
//! [`CharacterFitted`](plugin::CharacterFitted) is sent and triggered on the entity, or a
//! [`CharacterFitFailed`](plugin::CharacterFitFailed) that says which input was wrong.
//! Changing the correspondences refits the character in place in the same frame (the motion
//! plays on) by re-solving; the skin is then fitted afresh for them in the background, which
//! gives the fit a first fit of those correspondences would
//! ([`FitStatus::Settling`](plugin::FitStatus::Settling) until it lands). The editor asks
//! for its own refits, in the frame: a drag's steps re-solve, and its end, like any other of
//! its edits to the correspondences, fits the skin afresh. A new pose (turned by hand, or
//! other joints: given, moved in the editor or found afresh) or new parts drawn in front fit
//! a new session on the same template and outline in the background, the fit before staying
//! in place until it lands
//! ([`FitStatus::Refitting`](plugin::FitStatus::Refitting)); any other change fits it again
//! in the background.
//!
//! The joints found in the outline ([`core::stick_figure`]: head, neck, chest, shoulders,
//! elbows, hands, hips, knees and feet, each with a confidence) need a figure whose arms and
//! legs stand apart from its body; where they do not, the fit fails with an error that says
//! so, and the joints are given by hand (`char_cfg.yaml`).
//!
//! A four-legged template (the Khronos Fox) is recognised as such ([`core::body`]): it is
//! turned side-on to the drawing and posed to a four-legged annotation or to the joints
//! found in a four-legged outline, its front legs read as a humanoid's arms; it takes no
//! person's motion.
//!
//! A limb drawn in front of the body (an arm across the chest) is lost inside the
//! character's outline: mark it with a mask of its own or brush strokes over it
//! ([`PictureCharacter::parts`](plugin::PictureCharacter::parts), `parts:` in a project
//! file, the editor's brush) and it is fitted to what is marked in the same fit (§3,
//! [`core::part`]).
//!
//! ## A composed picture
//!
//! With `backdrop` (a project's `backdrop: true`), the picture becomes the room its models
//! stand in ([`core::room`]): it is completed where they were, split at the line where its
//! floor meets its wall, and laid out as a floor lying on the ground under their feet and a
//! wall standing behind them, with a plain wall and ground going on round the picture's.
//! Seen through [`FittedPictureCharacter::matching_camera`](plugin::FittedPictureCharacter::matching_camera)
//! the scene is the picture; seen from anywhere else the floor lies flat. The fit itself is
//! orthographic, but a room's matching camera is a pinhole ([`core::room::PictureCamera`]):
//! only a camera looking down on a floor from a height sees it as drawn. Its eye stands at
//! the horizon the floor's lines recede to ([`core::horizon`]), at the distance that sees the
//! fit's plane at the fit's scale; the room's surfaces are textured by projecting the picture
//! from it, so they are seen exactly as drawn, and the models, thin against that distance,
//! within a few pixels of their fit. Without a backdrop the matching camera stays
//! orthographic and exact. `picture-character compose` writes such a scene as one `.glb`.
//!
//! A picture of several characters gives each its mask, template, correspondences and
//! motions ([`PictureCharacter::companions`](plugin::PictureCharacter::companions),
//! `companions:` in a project): the job fits them beside the first character, on threads of
//! its own, each in a view of its own, then stands each where the picture shows it
//! ([`core::standing`]): scaled about the room camera's eye, which sees it exactly as
//! before, until its feet meet the floor, or the top of the prop under them — a character
//! drawn lower in the picture stands nearer the viewer. Who hides whom comes from where
//! each meets the floor, and what a nearer model covers of one behind is completed in its
//! texture. Without a room they stand as drawn. They walk with their motions' travel as the
//! first character does ([`PictureCharacter::root_motion`](plugin::PictureCharacter::root_motion)),
//! stopping at a prop's side. The editor edits the first character's fit, and moves, turns
//! and scales every model of the scene; the companions are fitted again when the project
//! changes.
//!
//! ## Files from anyone
//!
//! Every reader answers a file with what it holds or an error that says what is wrong
//! (naming the file, or the line, which the tool, the editor and Bevy's asset errors
//! put beside the file's name) — not a panic, a hang or an allocation the file's claims
//! would ask for — within limits that are named constants, raised by options where a user
//! has a reason:
//! pictures by [`core::picture::PictureLimits`] (in [`core::FitOptions`]), motions by
//! [`motion::bvh::MotionLimits`] (joints, poses; values must be finite), templates by
//! [`core::template::MAX_TEMPLATE_BYTES`], [`core::template::TemplateOptions::max_vertices`],
//! [`core::template::MAX_COORDINATE`], [`core::template::MAX_TEMPLATE_NODES`] and
//! [`core::template::MAX_TEMPLATE_PIECES`] (and each accessor checked against its attribute,
//! its count and its buffer before gltf reads it), projects by their lists' lengths and
//! their painting's work ([`plugin::project`]), correspondence lists by
//! [`core::correspondence_file::MAX_CORRESPONDENCES`], annotations'
//! nesting by [`core::annotation::MAX_NESTING`] (and aliases refused). A `.gltf`'s buffers
//! must be files in its folder, as a project's files must lie in the asset folder. Everything written for a user
//! is written whole or not at all, and replaces a file only where asked
//! ([`core::atomic_file`]). The `fuzz` module (feature `fuzzing`, for the project's own
//! checks) is the harness that holds the readers to this, from mutated real files.
//!
//! ## Where to look next
//!
//! * [`plugin`]: the components, events, settings and project files.
//! * [`core`]: the fit without the ECS — [`core::job`] runs a whole job, a
//!   [`core::FitSession`] re-solves moved correspondences in milliseconds, and each stage of
//!   the paper is a function of its own.
//! * [`motion`]: BVH files of any common dialect, mapped onto any humanoid skeleton,
//!   retargeted, played as clips or fed live from the network (VMC, BVH over TCP) and
//!   recorded as BVH.
//! * [`export`]: `.glb` files of a fitted character with its motions, or of its whole scene,
//!   and the fit's report.
//! * [`draw`]: a fitted character as Bevy mesh, image and material assets, and the room's
//!   material, which keeps the picture's colours and takes shadows.
//! * `editor` (feature `editor`, on by default): the correspondence editor, its state and
//!   actions apart from its egui panels and 3D view (correspondences dragged, added and
//!   deleted; joints turned by hand; parts drawn in front marked with a brush; strokes
//!   painted on the texture; all undoable), and its
//!   files (projects saved and opened, autosave and recovery, `.glb` export, motions
//!   added); `cargo run --example studio` opens it.
//! * [`render`]: headless rendering to PNG, for tests, examples and the tool.
//! * The `picture-character` tool (`src/bin/`): `fit`, `compose`, `retarget`, `render` and
//!   `inspect` from the command line.

pub mod core;
pub mod defaults;
pub mod draw;
#[cfg(feature = "editor")]
pub mod editor;
pub mod export;
#[cfg(feature = "fuzzing")]
pub mod fuzz;
pub mod motion;
pub mod plugin;
pub mod render;

pub use plugin::{PictureCharacterPlugin, PictureCharacterPlugins};

/// The types most apps need.
pub mod prelude {
    pub use crate::core::{CorrespondenceSource, MaskSource};
    pub use crate::plugin::{
        CharacterFitFailed, CharacterFitted, CharacterTemplate, FitSettings, FitStatus,
        FittedPictureCharacter, PictureCharacter, PictureCharacterProject, PictureProp,
    };
    pub use crate::{
        PictureCharacterPlugin, PictureCharacterPlugins,
        draw::{CharacterMaterial, CharacterMaterialPlugin},
        motion::play::PlayMotion,
    };
}
