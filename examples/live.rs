//! A drawn character driven live by motion capture over the network: the arms-out drawing,
//! fitted by its joints, posed frame by frame from BVH over TCP as a mocap suite broadcasts
//! it. A small sender plays a BVH file as such a stream, so that the whole loop runs on one
//! machine:
//!
//! ```text
//! cargo run --release --example live -- --send assets/motions/walk.bvh --bvh-tcp 127.0.0.1:7001
//! cargo run --release --example live -- --bvh-tcp 127.0.0.1:7001
//! cargo run --release --example live -- --bvh-tcp 127.0.0.1:7001 --headless --frames 30 --out frames/
//! ```
//!
//! The sender listens at the address and plays the file to whoever connects, at its frame
//! rate, round and round. The character's side connects to it (and again whenever it goes
//! away); the stream's hierarchy is `--hierarchy FILE.bvh`, the project's walk (the
//! mannequin's skeleton) by default. With `--headless` no window opens: `--frames` frames go
//! to `--out` as PNGs, and the stream's status is printed.

use bevy::prelude::*;
use bevy_picture_character::{
    core::CorrespondenceSource,
    defaults::paths,
    motion::{
        bvh::{Motion, MotionOptions},
        live::{BvhTcpSource, LiveStatus},
        mapping::{JointMapOverrides, map_joints},
        stream::MotionStream,
    },
    prelude::*,
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, sunlight},
};
use std::io::Write;
use std::net::{SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

/// The project's asset folder, wherever the example is run from.
const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// The frame's size: the drawing's.
const SIZE: (u32, u32) = (512, 640);

struct Arguments {
    send: Option<PathBuf>,
    address: SocketAddr,
    hierarchy: PathBuf,
    headless: bool,
    frames: u32,
    out: PathBuf,
}

fn arguments() -> Result<Arguments, String> {
    let mut address = None;
    let mut parsed = Arguments {
        send: None,
        address: SocketAddr::from(([127, 0, 0, 1], 7001)),
        hierarchy: Path::new(ASSETS).join(paths::WALK),
        headless: false,
        frames: 30,
        out: PathBuf::from("live-frames"),
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--send" => parsed.send = Some(value()?.into()),
            "--hierarchy" => parsed.hierarchy = value()?.into(),
            "--out" => parsed.out = value()?.into(),
            "--headless" => parsed.headless = true,
            "--bvh-tcp" | "--frames" => {
                let given = value()?;
                let takes = if arg == "--frames" {
                    "a whole number"
                } else {
                    "HOST:PORT"
                };
                let wrong = || format!("{arg}: `{given}` is not {takes}");
                if arg == "--frames" {
                    parsed.frames = given.parse().map_err(|_| wrong())?;
                } else {
                    address = Some(given.parse().map_err(|_| wrong())?);
                }
            }
            other => return Err(format!("unknown argument {other}")),
        }
    }
    parsed.address = address.ok_or("--bvh-tcp HOST:PORT is needed")?;
    Ok(parsed)
}

/// Plays `file`'s frames at its frame rate, round and round, to each connection made to
/// `address`, one at a time.
fn send(file: &Path, address: SocketAddr) -> Result<(), String> {
    let motion = Motion::load(file, &MotionOptions::default()).map_err(|e| e.to_string())?;
    let text = std::fs::read_to_string(file).map_err(|e| e.to_string())?;
    let mut lines = text.lines();
    lines.by_ref().find(|line| line.starts_with("Frame Time:"));
    let rows: Vec<&str> = lines.filter(|line| !line.trim().is_empty()).collect();
    let listener = TcpListener::bind(address).map_err(|e| format!("{address}: {e}"))?;
    let every = Duration::from_secs_f32(motion.frame_time.max(1e-3));
    println!(
        "sending {} ({} frames, {:.0} a second) to whoever connects to {address}",
        file.display(),
        rows.len(),
        1.0 / every.as_secs_f32()
    );
    for connection in listener.incoming() {
        let Ok(mut connection) = connection else {
            continue;
        };
        println!("connected: {:?}", connection.peer_addr());
        'playing: loop {
            for row in &rows {
                if writeln!(connection, "{row}").is_err() {
                    break 'playing;
                }
                std::thread::sleep(every);
            }
        }
        println!("the receiver went away");
    }
    Ok(())
}

/// The stream's hierarchy, read before the app starts, and where its frames come from.
#[derive(Resource)]
struct Stream {
    hierarchy: Motion,
    address: SocketAddr,
}

#[derive(Component)]
struct Drawing;

fn setup(mut commands: Commands, assets: Res<AssetServer>) {
    let folder = paths::CHARACTERS[0];
    commands.spawn((
        Drawing,
        PictureCharacter::new(
            assets.load(format!("{folder}/cutout.png")),
            assets.load(paths::MANNEQUIN),
            CorrespondenceSource::Joints(assets.load(format!("{folder}/char_cfg.yaml"))),
        ),
    ));
    commands.spawn(sunlight(Vec3::new(0.4, -1.0, -0.6), 6_000.0, 20.0));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 600.0,
        ..default()
    });
}

/// Once the drawing is fitted: the camera that sees it as drawn, and the stream on its body.
fn on_fitted(
    mut commands: Commands,
    mut fitted: MessageReader<CharacterFitted>,
    characters: Query<&FittedPictureCharacter, With<Drawing>>,
    stream: Res<Stream>,
    target: Option<Res<HeadlessTarget>>,
) {
    for message in fitted.read() {
        let Ok(character) = characters.get(message.entity) else {
            continue;
        };
        let (projection, transform) = character.matching_camera();
        let mut camera = commands.spawn((Camera3d::default(), projection, transform));
        if let Some(target) = &target {
            camera.insert(target.render_target());
        }
        let Some(skeleton) = character.fit.model.skeleton.as_ref() else {
            error!("the fitted character has no skeleton to drive");
            continue;
        };
        let map = map_joints(
            &stream.hierarchy.skeleton(),
            skeleton,
            character.fit.model.skin.as_ref(),
            &JointMapOverrides::default(),
        )
        .map_err(|e| e.to_string());
        let driven = map.and_then(|map| {
            let motion_stream =
                MotionStream::new(&stream.hierarchy, skeleton, &map).map_err(|e| e.to_string())?;
            let source = BvhTcpSource::connect(stream.address, &stream.hierarchy)
                .map_err(|e| e.to_string())?;
            Ok((motion_stream, source))
        });
        match driven {
            Ok(driven) => {
                commands.entity(character.body).insert(driven);
            }
            Err(e) => error!("the stream cannot drive this character: {e}"),
        }
    }
}

/// The stream's status, once a second.
fn report(time: Res<Time>, mut last: Local<f32>, sources: Query<&LiveStatus>) {
    if time.elapsed_secs() - *last < 1.0 {
        return;
    }
    *last = time.elapsed_secs();
    for status in &sources {
        info!("{status:?}");
    }
}

fn add_scene(app: &mut App, stream: Stream) {
    app.insert_resource(stream)
        .add_plugins(PictureCharacterPlugins)
        .add_systems(Startup, setup)
        .add_systems(Update, (on_fitted, report));
}

fn headless(args: &Arguments, stream: Stream) -> Result<(), String> {
    let settings = HeadlessSettings {
        width: SIZE.0,
        height: SIZE.1,
        asset_folder: ASSETS.into(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| add_scene(app, stream))
        .map_err(|e| e.to_string())?;
    let streaming = renderer.update_until(3_000, |world| {
        world
            .query::<&LiveStatus>()
            .iter(world)
            .any(|s| s.frames > 0)
    });
    if !streaming {
        return Err(format!(
            "no frame came from {} (is the sender running?)",
            args.address
        ));
    }
    for frame in 0..args.frames {
        let path = args.out.join(format!("frame_{frame:03}.png"));
        renderer.capture_png(&path).map_err(|e| e.to_string())?;
    }
    let world = renderer.world_mut();
    for status in world.query::<&LiveStatus>().iter(world) {
        println!(
            "{} frames in {}: {status:?}",
            args.frames,
            args.out.display()
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match arguments() {
        Ok(args) => args,
        Err(e) => {
            eprintln!(
                "{e}\nusage: live --bvh-tcp HOST:PORT [--send FILE.bvh | --hierarchy FILE.bvh] [--headless --frames N --out DIR]"
            );
            return ExitCode::from(2);
        }
    };
    if let Some(file) = &args.send {
        return match send(file, args.address) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("{e}");
                ExitCode::FAILURE
            }
        };
    }
    let hierarchy = match Motion::load(&args.hierarchy, &MotionOptions::default()) {
        Ok(hierarchy) => hierarchy,
        Err(e) => {
            eprintln!("{}: {e}", args.hierarchy.display());
            return ExitCode::FAILURE;
        }
    };
    let stream = Stream {
        hierarchy,
        address: args.address,
    };
    if args.headless {
        return match headless(&args, stream) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(AssetPlugin {
        file_path: ASSETS.into(),
        ..default()
    }));
    add_scene(&mut app, stream);
    app.run();
    ExitCode::SUCCESS
}
