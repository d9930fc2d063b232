//! A drawn character driven live by motion capture over the network: the arms-out drawing,
//! fitted by its joints, posed frame by frame from a VMC stream (as VSeeFace, Virtual
//! Motion Capture and other trackers send it) or from BVH over TCP (as a mocap suite
//! broadcasts it). A small sender plays a BVH file as either stream, so that the whole loop
//! runs on one machine:
//!
//! ```text
//! cargo run --release --example live -- --send assets/motions/walk.bvh --vmc 39539
//! cargo run --release --example live -- --vmc 39539
//! cargo run --release --example live -- --send assets/motions/walk.bvh --bvh-tcp 127.0.0.1:7001
//! cargo run --release --example live -- --bvh-tcp 127.0.0.1:7001 --headless --frames 30 --out frames/
//! ```
//!
//! `--vmc PORT` listens on that UDP port of every interface (a tracker on a phone sends to
//! this machine's address); its sender sends to the port on this machine. `--bvh-tcp`'s
//! sender listens at the address and plays the file to whoever connects; the character's
//! side connects to it (and again whenever it goes away), and reads the stream's hierarchy
//! from `--hierarchy FILE.bvh`, the project's walk (the mannequin's skeleton) by default.
//! Either sender plays the file at its frame rate, round and round. `--record FILE.bvh`
//! records the stream on the character's skeleton, written when the example ends. With
//! `--headless` no window opens: `--frames` frames go to `--out` as PNGs, and the stream's
//! status is printed.

use bevy::prelude::*;
use bevy_picture_character::{
    core::CorrespondenceSource,
    defaults::paths,
    motion::{
        bvh::{Motion, MotionOptions},
        live::{
            LiveStatus,
            bvh_tcp::BvhTcpSource,
            vmc::{VmcEncoder, VmcSource},
        },
        mapping::JointMapOverrides,
        record::MotionRecording,
        stream::StreamTarget,
    },
    prelude::*,
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, sunlight},
};
use std::io::Write;
use std::net::{Ipv4Addr, SocketAddr, TcpListener, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The project's asset folder, wherever the example is run from.
const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// The frame's size: the drawing's.
const SIZE: (u32, u32) = (512, 640);

/// Where the frames come from.
#[derive(Clone, Copy, Debug)]
enum Live {
    /// VMC to this UDP port.
    Vmc(u16),
    /// BVH over TCP from (or, sending, at) this address.
    BvhTcp(SocketAddr),
}

struct Arguments {
    send: Option<PathBuf>,
    live: Live,
    hierarchy: PathBuf,
    record: Option<PathBuf>,
    headless: bool,
    frames: u32,
    out: PathBuf,
}

fn arguments() -> Result<Arguments, String> {
    let mut live = None;
    let mut parsed = Arguments {
        send: None,
        live: Live::Vmc(0),
        hierarchy: Path::new(ASSETS).join(paths::WALK),
        record: None,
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
            "--record" => parsed.record = Some(value()?.into()),
            "--out" => parsed.out = value()?.into(),
            "--headless" => parsed.headless = true,
            "--vmc" | "--bvh-tcp" | "--frames" => {
                let given = value()?;
                let wrong = |takes: &str| format!("{arg}: `{given}` is not {takes}");
                match arg.as_str() {
                    "--frames" => {
                        parsed.frames = given.parse().map_err(|_| wrong("a whole number"))?
                    }
                    "--vmc" => live = Some(Live::Vmc(given.parse().map_err(|_| wrong("a port"))?)),
                    _ => {
                        let address = given.parse().map_err(|_| wrong("HOST:PORT"))?;
                        live = Some(Live::BvhTcp(address));
                    }
                }
            }
            other => return Err(format!("unknown argument {other}")),
        }
    }
    parsed.live = live.ok_or("--vmc PORT or --bvh-tcp HOST:PORT is needed")?;
    Ok(parsed)
}

/// Plays `file`'s frames at its frame rate, round and round, as `live` says: to each
/// connection made to its address, one at a time, or as VMC to its port on this machine.
fn send(file: &Path, live: Live) -> Result<(), String> {
    let motion = Motion::load(file, &MotionOptions::default()).map_err(|e| e.to_string())?;
    let every = Duration::from_secs_f32(motion.frame_time.max(1e-3));
    println!(
        "sending {} ({} frames, {:.0} a second) {live:?}",
        file.display(),
        motion.frame_count(),
        1.0 / every.as_secs_f32()
    );
    match live {
        Live::Vmc(port) => send_vmc(&motion, every, port),
        Live::BvhTcp(address) => send_bvh_tcp(file, every, address),
    }
}

fn send_vmc(motion: &Motion, every: Duration, port: u16) -> Result<(), String> {
    let encoder = VmcEncoder::new(&motion.joints).map_err(|e| e.to_string())?;
    let left_out = encoder.left_out(&motion.joints);
    if !left_out.is_empty() {
        println!("not humanoid bones, so not sent: {}", left_out.join(", "));
    }
    let socket = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).map_err(|e| e.to_string())?;
    let to = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
    let started = Instant::now();
    loop {
        for f in 0..motion.frame_count() {
            let clock = started.elapsed().as_secs_f32();
            let packet = encoder.packet(&motion.joints, motion.frame(f), clock);
            // Nobody listening yet is no failure: VMC is sent whether or not anyone hears.
            let _ = socket.send_to(&packet, to);
            std::thread::sleep(every);
        }
    }
}

fn send_bvh_tcp(file: &Path, every: Duration, address: SocketAddr) -> Result<(), String> {
    let text = std::fs::read_to_string(file).map_err(|e| e.to_string())?;
    let mut lines = text.lines();
    lines.by_ref().find(|line| line.starts_with("Frame Time:"));
    let rows: Vec<&str> = lines.filter(|line| !line.trim().is_empty()).collect();
    let listener = TcpListener::bind(address).map_err(|e| format!("{address}: {e}"))?;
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

/// Where the frames come from (for BVH over TCP, with the hierarchy read before the app
/// starts), and where they are recorded.
#[derive(Resource)]
struct Stream {
    live: Live,
    hierarchy: Option<Motion>,
    record: Option<PathBuf>,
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

/// Once the drawing is fitted: the camera that sees it as drawn, and the live source (and
/// the recording) on its body.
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
        let Some(skeleton) = character.fit.model.skeleton.clone() else {
            error!("the fitted character has no skeleton to drive");
            continue;
        };
        let driven = StreamTarget {
            skeleton,
            skin: character.fit.model.skin.clone(),
            overrides: JointMapOverrides::default(),
        };
        let mut body = commands.entity(character.body);
        let started = match (stream.live, &stream.hierarchy) {
            (Live::Vmc(port), _) => {
                let address = SocketAddr::from((Ipv4Addr::UNSPECIFIED, port));
                VmcSource::listen(address, driven)
                    .map(|source| {
                        body.insert(source);
                    })
                    .map_err(|e| format!("UDP port {port}: {e}"))
            }
            (Live::BvhTcp(address), Some(hierarchy)) => driven
                .stream(&hierarchy.joints)
                .map_err(|e| e.to_string())
                .and_then(|motion_stream| {
                    let source =
                        BvhTcpSource::connect(address, hierarchy).map_err(|e| e.to_string())?;
                    body.insert((motion_stream, source));
                    Ok(())
                }),
            (Live::BvhTcp(_), None) => Err("BVH over TCP needs its hierarchy".into()),
        };
        match started {
            Ok(()) => {
                if let Some(path) = &stream.record {
                    body.insert(MotionRecording::to(path));
                }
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
            "no frame came {:?} (is the sender running?)",
            args.live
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
    // The headless renderer does not exit as an app does: the recording is finished here.
    let recording: Vec<Entity> = (world.query_filtered::<Entity, With<MotionRecording>>())
        .iter(world)
        .collect();
    for entity in recording {
        world.entity_mut(entity).remove::<MotionRecording>();
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match arguments() {
        Ok(args) => args,
        Err(e) => {
            eprintln!(
                "{e}\nusage: live (--vmc PORT | --bvh-tcp HOST:PORT) [--send FILE.bvh | --hierarchy FILE.bvh] [--record FILE.bvh] [--headless --frames N --out DIR]"
            );
            return ExitCode::from(2);
        }
    };
    if let Some(file) = &args.send {
        return match send(file, args.live) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("{e}");
                ExitCode::FAILURE
            }
        };
    }
    let hierarchy = match args.live {
        Live::Vmc(_) => None,
        Live::BvhTcp(_) => match Motion::load(&args.hierarchy, &MotionOptions::default()) {
            Ok(hierarchy) => Some(hierarchy),
            Err(e) => {
                eprintln!("{}: {e}", args.hierarchy.display());
                return ExitCode::FAILURE;
            }
        },
    };
    let stream = Stream {
        live: args.live,
        hierarchy,
        record: args.record.clone(),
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
