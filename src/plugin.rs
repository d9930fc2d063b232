//! The Bevy plugin.

use bevy::prelude::*;

/// Adds picture characters to an app. Fitting, texturing and motion systems register here as
/// they land; for now the plugin adds nothing.
#[derive(Default)]
pub struct PictureCharacterPlugin;

impl Plugin for PictureCharacterPlugin {
    fn build(&self, _app: &mut App) {}
}
