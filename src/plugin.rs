//! The Bevy plugin.

use crate::motion::{
    asset::MotionAssetPlugin, play::MotionPlaybackPlugin, stream::MotionStreamPlugin,
};
use bevy::prelude::*;

/// Adds picture characters to an app: BVH files load as [`crate::motion::bvh::Motion`]
/// assets, [`crate::motion::play::PlayMotion`] plays clips on characters and
/// [`crate::motion::stream::MotionStream`] poses them from live frames. Fitting and
/// texturing systems join as they land.
#[derive(Default)]
pub struct PictureCharacterPlugin;

impl Plugin for PictureCharacterPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((MotionAssetPlugin, MotionPlaybackPlugin, MotionStreamPlugin));
    }
}
