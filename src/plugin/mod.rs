//! The Bevy plugin: the glue between the fitting core and an app. Inputs load as assets
//! ([`assets`], [`project`]); a [`PictureCharacter`] on an entity is fitted in the background
//! (`fitting`, `job`) and becomes meshes, a skeleton, textures, materials and clips
//! ([`spawn`]);
//! motions play through [`crate::motion`], a travelling character stopping at a prop's side
//! (`obstacles`). No algorithm lives here.

pub mod assets;
pub mod components;
pub mod error;
mod fitting;
mod job;
mod obstacles;
pub mod project;
pub mod spawn;

pub use assets::{AnnotatedJoints, CharacterTemplate, CorrespondenceSet};
pub use components::{
    CharacterCorrespondences, CharacterFitFailed, CharacterFitted, CharacterMask, CharacterPart,
    CompanionBody, FitProgress, FitStatus, FittedPictureCharacter, PictureCharacter,
    PictureCompanion, PictureProp, PictureRoom,
};
pub use error::PictureCharacterError;
pub(crate) use fitting::{CharacterFit, RefitInPlace, modified};
pub use project::{CharacterProject, ListedInputs, PictureCharacterProject};

use crate::core::FitOptions;
use crate::draw::CharacterMaterialPlugin;
use crate::motion::{
    asset::MotionAssetPlugin, play::MotionPlaybackPlugin, stream::MotionStreamPlugin,
};
use bevy::{app::PluginGroupBuilder, prelude::*};

/// Everything an app needs for picture characters: the character material's renderer, BVH
/// motions as assets, their playback and live streams, the input assets (templates,
/// correspondence and joint files) and the [`PictureCharacterPlugin`] that fits characters.
/// Set the fit's options with
/// `PictureCharacterPlugins.set(PictureCharacterPlugin { fit: options })`.
///
/// They need the asset, image, mesh, material and animation assets of Bevy's
/// `DefaultPlugins` (or of the plugins that register them).
pub struct PictureCharacterPlugins;

impl PluginGroup for PictureCharacterPlugins {
    fn build(self) -> PluginGroupBuilder {
        PluginGroupBuilder::start::<Self>()
            .add(CharacterMaterialPlugin)
            .add(MotionAssetPlugin)
            .add(MotionPlaybackPlugin)
            .add(MotionStreamPlugin)
            .add(assets::InputAssetPlugin)
            .add(PictureCharacterPlugin::default())
    }
}

/// Fits picture characters: `.picchar.ron` projects load as assets, and each
/// [`PictureCharacter`] (or [`PictureCharacterProject`]) is fitted in the background into a
/// skinned, textured character, refitted in place when only its correspondences change. Part
/// of [`PictureCharacterPlugins`], which add the assets and playback it builds on.
#[derive(Clone, Debug, Default)]
pub struct PictureCharacterPlugin {
    /// How characters are fitted where there is a choice: the skin's shape energy and the
    /// spacing of the silhouette along the outline (§4.1–4.2). Kept as the
    /// [`FitSettings`] resource, which a fit reads when it starts.
    pub fit: FitOptions,
}

/// How characters are fitted where there is a choice; a fit reads it when it starts.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct FitSettings {
    pub options: FitOptions,
}

/// The fitting systems, in the order they run each frame in `Update`: projects applied,
/// changed inputs marked, fits started, finished fits spawned (a frame after they finish, so
/// that an input changed meanwhile is seen first), new sessions fitted in the background
/// taken in, refits done in place, the characters and props placed.
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct PictureCharacterSystems;

impl Plugin for PictureCharacterPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(FitSettings { options: self.fit })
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
                    fitting::finish_refits,
                    fitting::refit_in_place,
                    fitting::finish_settles,
                    spawn::place_models,
                )
                    .chain()
                    .in_set(PictureCharacterSystems),
            )
            // Where the frame's pose is: after the animation, before the transforms.
            .add_systems(
                PostUpdate,
                obstacles::stop_at_props
                    .after(bevy::app::AnimationSystems)
                    .before(TransformSystems::Propagate),
            );
    }
}
