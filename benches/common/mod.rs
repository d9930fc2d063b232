//! What the app benchmarks share: an app with Bevy's default plugins but no renderer or
//! window, and the picture character plugins.

use bevy::prelude::*;
use bevy_picture_character::PictureCharacterPlugins;

/// The project's asset folder.
pub const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// An app that loads the project's assets and fits picture characters but draws nothing,
/// with `plugins` added before it is finished.
pub fn headless_app(plugins: impl FnOnce(&mut App)) -> App {
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(bevy::render::RenderPlugin {
                render_creation: bevy::render::settings::WgpuSettings {
                    backends: None,
                    ..default()
                }
                .into(),
                ..default()
            })
            .set(WindowPlugin {
                primary_window: None,
                exit_condition: bevy::window::ExitCondition::DontExit,
                ..default()
            })
            .set(AssetPlugin {
                file_path: ASSETS.into(),
                ..default()
            })
            .disable::<bevy::winit::WinitPlugin>()
            .disable::<bevy::log::LogPlugin>(),
    )
    .add_plugins(PictureCharacterPlugins);
    plugins(&mut app);
    app.finish();
    app.cleanup();
    app
}
