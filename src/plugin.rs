//! The Bevy plugin.

use crate::motion::{asset::MotionAssetPlugin, play::MotionPlaybackPlugin};
use bevy::prelude::*;

/// Adds picture characters to an app: BVH files load as [`crate::motion::bvh::Motion`]
/// assets, and [`crate::motion::play::PlayMotion`] plays clips on characters. Fitting and
/// texturing systems join as they land.
#[derive(Default)]
pub struct PictureCharacterPlugin;

impl Plugin for PictureCharacterPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((MotionAssetPlugin, MotionPlaybackPlugin));
    }
}
