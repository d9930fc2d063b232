//! The studio: the correspondence editor in a window, on a picture character. It opens on the
//! project's arms-out drawing with the mannequin (fitted by its joints, walking), or on a
//! project file or a picture (fitted by the `char_cfg.yaml` beside it, or by the joints found
//! in its outline where there is none) in the asset folder. Its recent projects are kept in
//! `$XDG_CONFIG_HOME/bevy_picture_character/recent.ron`.
//!
//! ```text
//! cargo run --release --example studio [-- ASSET_PATH]
//! cargo run --release --example studio -- [ASSET_PATH] --frames 30 --screenshot studio.png
//! cargo run --release --example studio -- pictures/room_scene/scene.picchar.ron --through-picture
//! ```
//!
//! With `--frames N --screenshot FILE` it runs N frames after the character is fitted, saves
//! the window as a PNG and exits (for the README's pictures, and for checks).
//! `--through-picture` opens the 3D view on the picture's matching camera, not orbiting.

use bevy::{
    prelude::*,
    render::view::screenshot::{Screenshot, save_to_disk},
    window::WindowResolution,
};
use bevy_picture_character::{
    defaults::paths,
    editor::{
        CharacterEditor, EditorCamera, EditorFiles, Eye, PictureCharacterEditorPlugin, View3d,
        files::picture_character,
    },
    prelude::*,
    render::sunlight,
};
use std::path::PathBuf;
use std::process::ExitCode;

/// The project's asset folder, wherever the example is run from.
const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// What to open, and whether to take a screenshot and stop.
#[derive(Resource, Clone, Debug)]
struct Options {
    /// A project file or a picture, relative to the asset folder.
    open: String,
    screenshot: Option<(u32, PathBuf)>,
    through_picture: bool,
}

fn parse(mut args: impl Iterator<Item = String>) -> Result<Options, String> {
    let mut open = None;
    let (mut frames, mut screenshot) = (None, None);
    let mut through_picture = false;
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--frames" => {
                let n = args.next().ok_or("--frames needs a number")?;
                frames = Some(
                    n.parse()
                        .map_err(|_| format!("--frames {n}: not a number"))?,
                );
            }
            "--screenshot" => {
                screenshot = Some(PathBuf::from(
                    args.next().ok_or("--screenshot needs a file")?,
                ))
            }
            "--through-picture" => through_picture = true,
            path if !path.starts_with("--") && open.is_none() => open = Some(path.to_owned()),
            other => return Err(format!("unexpected argument `{other}`")),
        }
    }
    let screenshot = match (frames, screenshot) {
        (frames, Some(file)) => Some((frames.unwrap_or(30), file)),
        (Some(_), None) => return Err("--frames goes with --screenshot FILE".into()),
        (None, None) => None,
    };
    Ok(Options {
        open: open.unwrap_or_else(|| paths::ARMS_OUT_PROJECT.into()),
        screenshot,
        through_picture,
    })
}

fn setup(
    mut commands: Commands,
    assets: Res<AssetServer>,
    files: Res<EditorFiles>,
    options: Res<Options>,
) {
    if options.open.ends_with(".picchar.ron") {
        commands.spawn(PictureCharacterProject(assets.load(options.open.clone())));
    } else {
        // A picture: the mannequin fitted by the joints beside it (or those found in its
        // outline), walking and waving.
        let motions = vec![assets.load(paths::WALK), assets.load(paths::WAVE)];
        let template = assets.load(paths::MANNEQUIN);
        commands.spawn(picture_character(
            &files,
            &options.open,
            template,
            motions,
            &assets,
        ));
    }
    commands.spawn(EditorCamera::default());
    commands.spawn(sunlight(Vec3::new(0.4, -1.0, -0.6), 6_000.0, 20.0));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 800.0,
        ..default()
    });
}

/// A ground under the character's feet, once it is first fitted, to take its shadow (unless
/// its scene has one).
fn add_ground(
    fitted: On<CharacterFitted>,
    mut commands: Commands,
    characters: Query<&FittedPictureCharacter>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut done: Local<bool>,
) {
    let Ok(character) = characters.get(fitted.entity) else {
        return;
    };
    if std::mem::replace(&mut *done, true) || character.room.is_some() {
        return;
    }
    let (lo, hi) = character.fit.model.mesh.bounds();
    let size = 4.0 * (hi - lo).max_element();
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(size, size))),
        MeshMaterial3d(materials.add(Color::srgb(0.55, 0.6, 0.55))),
        Transform::from_translation(((lo + hi) / 2.0).with_y(lo.y)),
    ));
}

/// With `--screenshot`: N frames after the character is fitted, the window is saved; once
/// the file is there the studio exits.
fn screenshot(
    mut commands: Commands,
    options: Res<Options>,
    editor: Res<CharacterEditor>,
    statuses: Query<&FitStatus>,
    mut frames: Local<u32>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some((wanted, file)) = &options.screenshot else {
        return;
    };
    let settled = editor
        .target
        .and_then(|t| statuses.get(t).ok())
        .is_some_and(FitStatus::is_settled);
    if !settled && *frames == 0 {
        return;
    }
    *frames += 1;
    if *frames == *wanted {
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(file.clone()));
    } else if *frames > *wanted && file.is_file() {
        println!("wrote {}", file.display());
        exit.write(AppExit::Success);
    }
}

fn main() -> ExitCode {
    let options = match parse(std::env::args().skip(1)) {
        Ok(options) => options,
        Err(error) => {
            eprintln!("error: {error}");
            eprintln!(
                "usage: studio [ASSET_PATH] [--frames N --screenshot FILE] [--through-picture]"
            );
            return ExitCode::from(2);
        }
    };
    if let Some((_, file)) = &options.screenshot {
        // A file from an earlier run must not end the run before this one's is saved.
        let _ = std::fs::remove_file(file);
    }
    let mut files = EditorFiles::in_folder(ASSETS);
    // The recent projects, kept where the desktop keeps programs' settings.
    let config = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|home| PathBuf::from(home).join(".config")));
    if let Some(config) = config {
        files = files.remembering_recent(config.join("bevy_picture_character/recent.ron"));
    }
    let view = View3d {
        eye: match options.through_picture {
            true => Eye::Picture,
            false => Eye::Orbit,
        },
        ..default()
    };
    let exit = App::new()
        .insert_resource(files)
        .insert_resource(view)
        .add_plugins((
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: Some(Window {
                        title: "picture character studio".into(),
                        resolution: WindowResolution::new(1440, 810),
                        ..default()
                    }),
                    ..default()
                })
                .set(AssetPlugin {
                    file_path: ASSETS.into(),
                    ..default()
                }),
            PictureCharacterPlugins,
            PictureCharacterEditorPlugin,
        ))
        .insert_resource(options)
        .add_systems(Startup, setup)
        .add_systems(Update, screenshot)
        .add_observer(add_ground)
        .run();
    match exit {
        AppExit::Success => ExitCode::SUCCESS,
        AppExit::Error(_) => ExitCode::FAILURE,
    }
}
