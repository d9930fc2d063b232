//! The Bevy plugin: the glue between the fitting core and an app. Inputs load as assets
//! ([`assets`], [`project`]); a [`PictureCharacter`] on an entity is fitted in the background
//! (`fitting`, `job`) and becomes meshes, a skeleton, textures, materials and clips
//! ([`spawn`]);
//! motions play through [`crate::motion`]. No algorithm lives here.

pub mod assets;
pub mod character;
pub mod error;
mod fitting;
mod job;
pub mod project;
pub mod spawn;

pub use assets::{AnnotatedJoints, CharacterTemplate, CorrespondenceSet};
pub use character::{
    CharacterFitFailed, CharacterFitted, CorrespondenceSource, FitStatus, FittedPictureCharacter,
    MaskSource, PictureCharacter, PictureProp,
};
pub use error::PictureCharacterError;
pub use project::{CharacterProject, PictureCharacterProject};

use crate::character::CharacterMaterialPlugin;
use crate::motion::{
    asset::MotionAssetPlugin, play::MotionPlaybackPlugin, stream::MotionStreamPlugin,
};
use bevy::prelude::*;

/// Adds picture characters to an app: templates, correspondence files, joint files, BVH
/// motions and `.picchar.ron` projects load as assets; each [`PictureCharacter`] (or
/// [`PictureCharacterProject`]) is fitted in the background into a skinned, textured
/// character; [`crate::motion::play::PlayMotion`] plays clips and
/// [`crate::motion::stream::MotionStream`] poses characters from live frames.
///
/// It needs the asset, image, mesh, material and animation assets of Bevy's `DefaultPlugins`
/// (or of the plugins that register them).
#[derive(Default)]
pub struct PictureCharacterPlugin;

/// The fitting systems, in the order they run each frame.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct PictureCharacterSystems;

impl Plugin for PictureCharacterPlugin {
    fn build(&self, app: &mut App) {
        // The headless renderer adds the material's plugin itself.
        if !app.is_plugin_added::<CharacterMaterialPlugin>() {
            app.add_plugins(CharacterMaterialPlugin);
        }
        app.add_plugins((
            MotionAssetPlugin,
            MotionPlaybackPlugin,
            MotionStreamPlugin,
            assets::InputAssetPlugin,
        ))
        .init_asset::<CharacterProject>()
        .init_asset_loader::<project::CharacterProjectLoader>()
        .add_message::<CharacterFitted>()
        .add_message::<CharacterFitFailed>()
        .add_systems(
            Update,
            (
                project::apply_projects,
                fitting::refit_changed_inputs,
                fitting::start_fits,
                fitting::finish_fits,
            )
                .chain()
                .in_set(PictureCharacterSystems),
        );
    }
}
