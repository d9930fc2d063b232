//! The project's room scene composed in 3D from its picture alone: the character fitted by
//! its joints and walking, the stack of books fitted with the box template under its feet,
//! and the room laid out around them: the picture completed behind them, split into the
//! floor they stand on and the wall behind, both taking their shadows. The camera starts as
//! the picture, then flies out of it to circle the scene.
//!
//! ```text
//! cargo run --release --example compose
//! cargo run --release --example compose -- --headless --out frames/ [--frames 24]
//! cargo run --release --example compose -- --project pictures/room_pair/pair.picchar.ron
//! ```
//!
//! With `--headless` no window opens: the frames go to `--out` as PNGs, the first one the
//! picture's own view. `--project` composes another project (an asset path): the room with
//! two characters, for one.

use bevy::{
    core_pipeline::tonemapping::Tonemapping, prelude::*, time::TimeUpdateStrategy,
    window::WindowResolution,
};
use bevy_picture_character::{
    defaults::paths,
    prelude::*,
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, sunlight},
};
use std::f32::consts::PI;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// The project's asset folder, wherever the example is run from.
const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// The rendered frame's size: the scene picture's.
const SIZE: (u32, u32) = (960, 720);

/// Seconds the camera holds the picture's view before it moves, and one circle's length.
const HOLD: f32 = 1.0;
const CIRCLE: f32 = 8.0;

/// Seconds the camera takes to fly from the picture's view to its circle (where the
/// picture's view is a perspective one, as a room's is).
const FLIGHT: f32 = 1.5;

/// Seconds of scene time per update when rendering headless (a captured frame takes two or
/// three updates).
const TIME_STEP: f32 = 0.15;

/// The scene's root: the fitted picture.
#[derive(Component)]
struct Scene;

/// The camera, once the scene is fitted.
#[derive(Component)]
struct SceneCamera;

/// The project composed: an asset path.
#[derive(Resource)]
struct Project(String);

fn setup(mut commands: Commands, assets: Res<AssetServer>, project: Res<Project>) {
    commands.spawn((
        Scene,
        PictureCharacterProject(assets.load(project.0.clone())),
    ));
    // Sunlight from the upper left, a little from the front: the character's shadow falls on
    // the books and on the floor to their right.
    commands.spawn(sunlight(Vec3::new(0.6, -1.0, -0.3), 5_000.0, 30.0));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 700.0,
        ..default()
    });
}

/// Spawns the camera in the picture's view when the scene has been fitted, and reports a
/// failure.
fn on_fitted(
    mut commands: Commands,
    mut fitted: MessageReader<CharacterFitted>,
    mut failed: MessageReader<CharacterFitFailed>,
    scenes: Query<&FittedPictureCharacter, With<Scene>>,
    cameras: Query<(), With<SceneCamera>>,
    target: Option<Res<HeadlessTarget>>,
) {
    for message in failed.read() {
        error!("the scene could not be fitted: {}", message.error);
    }
    for message in fitted.read() {
        let Ok(scene) = scenes.get(message.entity) else {
            continue;
        };
        info!(
            "the scene is fitted: {} vertices in {:.0} ms",
            scene.fit.model.mesh.positions.len(),
            scene.fit.timings.total
        );
        if !cameras.is_empty() {
            // A refit: the camera that is there goes on.
            continue;
        }
        let (projection, transform) = scene.matching_camera();
        // No tone mapping: the backdrop then shows the picture's own colours.
        let mut camera = commands.spawn((
            SceneCamera,
            Camera3d::default(),
            Tonemapping::None,
            projection,
            transform,
        ));
        if let Some(target) = &target {
            camera.insert(target.render_target());
        }
    }
}

/// The camera's view `t` seconds after the scene appeared: the picture's own view at first,
/// then, after a second's flight from it, a circle round the character, above it, swinging
/// from one side to the other.
fn view_at(scene: &FittedPictureCharacter, t: f32) -> (Projection, Transform) {
    if t < HOLD {
        return scene.matching_camera();
    }
    let (projection, transform) = circling(scene, t);
    let flown = ((t - HOLD) / FLIGHT).min(1.0);
    match (scene.matching_camera(), &projection) {
        ((Projection::Perspective(from), start), Projection::Perspective(to)) if flown < 1.0 => {
            let ease = flown * flown * (3.0 - 2.0 * flown);
            (
                Projection::Perspective(PerspectiveProjection {
                    fov: from.fov + (to.fov - from.fov) * ease,
                    ..from
                }),
                Transform {
                    translation: start.translation.lerp(transform.translation, ease),
                    rotation: start.rotation.slerp(transform.rotation, ease),
                    ..transform
                },
            )
        }
        _ => (projection, transform),
    }
}

/// The circling view `t` seconds after the scene appeared.
fn circling(scene: &FittedPictureCharacter, t: f32) -> (Projection, Transform) {
    let layout = &scene.layout;
    let (lo, hi) = scene.fit.model.mesh.bounds();
    let focus = ((lo + hi) / 2.0).with_y(lo.y + 0.3 * (hi.y - lo.y));
    let distance = 1.3 * layout.size().y;
    let swing = 0.9 * ((t - HOLD) / CIRCLE * 2.0 * PI).sin();
    let eye =
        focus + Quat::from_euler(EulerRot::YXZ, swing, -0.35, 0.0) * Vec3::new(0.0, 0.0, distance);
    (
        Projection::Perspective(PerspectiveProjection {
            fov: PI / 4.0,
            ..default()
        }),
        Transform::from_translation(eye).looking_at(focus, Vec3::Y),
    )
}

fn move_camera(
    time: Res<Time>,
    mut since: Local<Option<f32>>,
    scenes: Query<&FittedPictureCharacter, With<Scene>>,
    mut cameras: Query<(&mut Projection, &mut Transform), With<SceneCamera>>,
) {
    let (Ok(scene), Ok((mut projection, mut transform))) = (scenes.single(), cameras.single_mut())
    else {
        return;
    };
    let start = *since.get_or_insert(time.elapsed_secs());
    (*projection, *transform) = view_at(scene, time.elapsed_secs() - start);
}

fn add_scene(app: &mut App, project: &str) {
    app.insert_resource(Project(project.into()))
        .add_plugins(PictureCharacterPlugins)
        .add_systems(Startup, setup)
        .add_systems(Update, (on_fitted, move_camera).chain());
}

struct Options {
    headless: bool,
    out: PathBuf,
    frames: u32,
    project: String,
}

fn parse(mut args: impl Iterator<Item = String>) -> Option<Options> {
    let mut options = Options {
        headless: false,
        out: PathBuf::from("target/compose"),
        frames: 24,
        project: paths::ROOM_SCENE_PROJECT.into(),
    };
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--headless" => options.headless = true,
            "--out" => options.out = PathBuf::from(args.next()?),
            "--frames" => options.frames = args.next()?.parse().ok()?,
            "--project" => options.project = args.next()?,
            _ => return None,
        }
    }
    Some(options)
}

fn headless(options: &Options) -> Result<(), String> {
    let settings = HeadlessSettings {
        width: SIZE.0,
        height: SIZE.1,
        asset_folder: ASSETS.into(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        add_scene(app, &options.project);
        // Time steps of a fixed length, whatever the renderer's speed: long ones, so that a
        // few frames see the whole circle.
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            TIME_STEP,
        )));
    })
    .map_err(|e| e.to_string())?;
    let mut failure = None;
    let ready = renderer.update_until(3_000, |world| {
        let mut cameras = world.query_filtered::<(), With<SceneCamera>>();
        let mut statuses = world.query::<&FitStatus>();
        if let Some(FitStatus::Failed(error)) = statuses.iter(world).next() {
            failure = Some(format!("the scene could not be fitted: {error}"));
            return true;
        }
        cameras.iter(world).next().is_some()
    });
    if let Some(failure) = failure {
        return Err(failure);
    }
    if !ready {
        return Err("the scene was not fitted in time".into());
    }
    for frame in 0..options.frames {
        let path = options.out.join(format!("frame_{frame:03}.png"));
        renderer.capture_png(&path).map_err(|e| e.to_string())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let Some(options) = parse(std::env::args().skip(1)) else {
        eprintln!("usage: compose [--headless] [--out DIR] [--frames N] [--project ASSET_PATH]");
        return ExitCode::from(2);
    };
    if options.headless {
        return match headless(&options) {
            Ok(()) => ExitCode::SUCCESS,
            Err(error) => {
                eprintln!("error: {error}");
                ExitCode::FAILURE
            }
        };
    }
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: "picture character: the room scene".into(),
                    resolution: WindowResolution::new(SIZE.0, SIZE.1),
                    ..default()
                }),
                ..default()
            })
            .set(AssetPlugin {
                file_path: ASSETS.into(),
                ..default()
            }),
    );
    add_scene(&mut app, &options.project);
    app.run();
    ExitCode::SUCCESS
}
