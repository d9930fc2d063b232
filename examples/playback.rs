//! The mannequin on a lit ground plane playing a BVH motion, retargeted onto its skeleton
//! without a hand-written map and skinned by Bevy.
//!
//! ```text
//! cargo run --example playback [-- --motion path/to/file.bvh]
//! cargo run --example playback -- --headless --frames 60 --out frames/
//! ```
//!
//! The motion defaults to the project's walk; any BVH file works (CMU, Mixamo, Rokoko,
//! AnimatedDrawings …). With `--headless` no window opens: `--frames` frames of the motion,
//! 30 a second, go to `--out` as PNGs.

use bevy::{
    mesh::skinning::SkinnedMesh, prelude::*, time::TimeUpdateStrategy,
    world_serialization::WorldAssetRoot,
};
use bevy_picture_character::{
    core::template::{TemplateOptions, load_template},
    defaults::paths,
    motion::{
        bvh::{Motion, MotionOptions},
        clip::{RootMotion, clip_for_template},
        play::{MotionPlaybackPlugin, PlayMotion},
    },
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, Stage},
};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

/// The clip to play, made before the app starts.
#[derive(Resource)]
struct Clip(AnimationClip);

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut clips: ResMut<Assets<AnimationClip>>,
    clip: Res<Clip>,
    target: Option<Res<HeadlessTarget>>,
    assets: Res<AssetServer>,
) {
    Stage {
        camera_position: Vec3::new(2.6, 1.6, 4.6),
        camera_target: Vec3::new(0.0, 0.8, 0.6),
        ..default()
    }
    .spawn(
        &mut commands,
        &mut meshes,
        &mut materials,
        target.map(|t| t.render_target()),
    );
    commands.spawn((
        WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset(paths::MANNEQUIN))),
        PlayMotion::new(clips.add(clip.0.clone())),
    ));
}

struct Arguments {
    motion: PathBuf,
    headless: bool,
    frames: u32,
    out: PathBuf,
}

fn arguments() -> Result<Arguments, String> {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut parsed = Arguments {
        motion: assets.join(paths::WALK),
        headless: false,
        frames: 60,
        out: PathBuf::from("playback-frames"),
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--motion" => parsed.motion = value()?.into(),
            "--headless" => parsed.headless = true,
            "--frames" => {
                parsed.frames = value()?
                    .parse()
                    .map_err(|_| "--frames needs a whole number".to_string())?
            }
            "--out" => parsed.out = value()?.into(),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(parsed)
}

fn main() -> ExitCode {
    let args = match arguments() {
        Ok(args) => args,
        Err(e) => {
            eprintln!("{e}\nusage: playback [--motion FILE.bvh] [--headless --frames N --out DIR]");
            return ExitCode::from(2);
        }
    };
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let clip = Motion::load(&args.motion, &MotionOptions::default())
        .map_err(|e| e.to_string())
        .and_then(|motion| {
            let template =
                load_template(&assets.join(paths::MANNEQUIN), &TemplateOptions::default())
                    .map_err(|e| e.to_string())?;
            clip_for_template(&motion, &template, &Default::default(), RootMotion::Travel)
                .map_err(|e| e.to_string())
        });
    let clip = match clip {
        Ok(clip) => Clip(clip),
        Err(e) => {
            eprintln!("{}: {e}", args.motion.display());
            return ExitCode::FAILURE;
        }
    };
    if !args.headless {
        App::new()
            .add_plugins((
                DefaultPlugins.set(AssetPlugin {
                    file_path: assets.display().to_string(),
                    ..default()
                }),
                MotionPlaybackPlugin,
            ))
            .insert_resource(clip)
            .add_systems(Startup, setup)
            .run();
        return ExitCode::SUCCESS;
    }

    let settings = HeadlessSettings {
        width: 800,
        height: 600,
        asset_folder: assets.display().to_string(),
    };
    let renderer = HeadlessRenderer::new(&settings, |app| {
        app.add_plugins(MotionPlaybackPlugin)
            .insert_resource(clip)
            // Time stands still; each frame is sought to.
            .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::ZERO))
            .add_systems(Startup, setup);
    });
    let mut renderer = match renderer {
        Ok(renderer) => renderer,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let ready = renderer.update_until(600, |world| {
        world.query::<&SkinnedMesh>().iter(world).next().is_some()
            && world
                .query::<&AnimationPlayer>()
                .iter(world)
                .next()
                .is_some()
    });
    if !ready {
        eprintln!("the mannequin never appeared");
        return ExitCode::FAILURE;
    }
    for frame in 0..args.frames {
        let path = args.out.join(format!("frame_{frame:04}.png"));
        let world = renderer.world_mut();
        for mut player in world.query::<&mut AnimationPlayer>().iter_mut(world) {
            for (_, animation) in player.playing_animations_mut() {
                animation.seek_to(frame as f32 / 30.0);
            }
        }
        if let Err(e) = renderer.capture_png(&path) {
            eprintln!("{}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    }
    println!("{} frames in {}", args.frames, args.out.display());
    ExitCode::SUCCESS
}
