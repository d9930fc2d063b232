//! Live motion capture, timed on loopback: the mannequin's skeleton (no mesh, no renderer)
//! driven over VMC by 1, 10 and 100 performers, against 100 mannequins playing the walk's
//! clip.
//!
//! * **Latency**: from the tracker sending a frame to every streamed character to every
//!   character's hips posed by it in its transforms, updating the app as fast as it goes
//!   (the sending, the reading threads' decoding and as many updates as it takes).
//! * **Per-frame cost**: one update of the app, every character given a new frame since the
//!   last (sent, and read by its source's thread, before the timed update; or handed to its
//!   stream in code), against one update of the clips, each after what a game does between
//!   updates ([`between_updates`]).
//!
//! ```text
//! cargo bench --bench live --profile dev
//! ```

use bevy::{animation::AnimationPlugin, prelude::*, time::TimeUpdateStrategy};
use bevy_picture_character::{
    core::template::{TemplateModel, TemplateOptions, load_template},
    defaults::paths,
    motion::{
        bvh::{Motion, MotionOptions},
        clip::{RootMotion, clip_for_template},
        live::{LiveStatus, vmc::VmcEncoder, vmc::VmcSource},
        mapping::JointMapOverrides,
        play::{MotionPlaybackPlugin, PlayMotion},
        stream::{MotionStream, MotionStreamPlugin, StreamTarget},
    },
    plugin::spawn::spawn_skeleton,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::time::{Duration, Instant};

/// The longest a frame may take to come through before the bench gives up on it.
const PATIENCE: Duration = Duration::from_secs(5);

/// The time between two timed updates (most of a frame at 60 a second, as a game spends
/// rendering and on everything else), in which the streamed characters' frames come.
const BETWEEN_UPDATES: Duration = Duration::from_millis(12);

/// What a game does between two updates, for every case alike: waits [`BETWEEN_UPDATES`]
/// and goes through more memory than the caches hold (as rendering does), so that each
/// timed update finds its caches as cold as a game's does, and as the others' do.
fn between_updates(elsewhere: &mut [u8]) {
    std::thread::sleep(BETWEEN_UPDATES);
    for byte in elsewhere.iter_mut().step_by(64) {
        *byte = byte.wrapping_add(1);
    }
}

/// Larger than the machine's caches.
const ELSEWHERE: usize = 64 << 20;

struct Crowd {
    app: App,
    /// Each character, and its hips joint's entity.
    characters: Vec<(Entity, Entity)>,
    /// Where each streamed character listens.
    sources: Vec<SocketAddr>,
    tracker: UdpSocket,
    encoder: VmcEncoder,
    walk: Motion,
    /// How many frames were sent, and the tracker's clock.
    sent: usize,
    clock: f32,
}

fn asset(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join(path)
}

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        AssetPlugin::default(),
        AnimationPlugin,
        MotionPlaybackPlugin,
        MotionStreamPlugin,
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )));
    app
}

/// `count` mannequins, streamed over VMC (`live`) or playing the walk.
fn crowd(count: usize, live: bool, template: &TemplateModel, walk: &Motion) -> Crowd {
    let skeleton = template
        .skeleton
        .clone()
        .expect("the mannequin has a skeleton");
    let hips = skeleton.find("Hips").expect("the mannequin has hips");
    let mut app = app();
    let clip = clip_for_template(walk, template, &Default::default(), RootMotion::Travel)
        .expect("the walk plays on the mannequin");
    let clip = app
        .world_mut()
        .resource_mut::<Assets<AnimationClip>>()
        .add(clip);
    let mut characters = Vec::new();
    let mut sources = Vec::new();
    for _ in 0..count {
        let world = app.world_mut();
        let character = if live {
            let target = StreamTarget {
                skeleton: skeleton.clone(),
                skin: template.skin.clone(),
                overrides: JointMapOverrides::default(),
            };
            let source = VmcSource::listen(SocketAddr::from(([127, 0, 0, 1], 0)), target)
                .expect("a loopback port");
            sources.push(source.address());
            world.spawn(source).id()
        } else {
            world.spawn(PlayMotion::new(clip.clone())).id()
        };
        let joints = spawn_skeleton(&mut world.commands(), &skeleton, character);
        world.flush();
        characters.push((character, joints[hips]));
    }
    let mut crowd = Crowd {
        app,
        characters,
        sources,
        tracker: UdpSocket::bind("127.0.0.1:0").expect("a loopback port"),
        encoder: VmcEncoder::new(&walk.joints).expect("the walk is humanoid"),
        walk: walk.clone(),
        sent: 0,
        clock: 0.0,
    };
    // Every streamed character's stream made (from its first frame), every clip playing.
    crowd.send();
    let started = Instant::now();
    while started.elapsed() < PATIENCE {
        crowd.app.update();
        let world = crowd.app.world_mut();
        let ready = match live {
            true => world.query::<&MotionStream>().iter(world).count(),
            false => world.query::<&AnimationPlayer>().iter(world).count(),
        };
        if ready == count {
            break;
        }
    }
    crowd
}

impl Crowd {
    /// Sends the walk's next frame to every streamed character.
    fn send(&mut self) {
        self.sent += 1;
        self.clock += 1.0 / 60.0;
        let frame = self.sent % self.walk.frame_count();
        let packet = (self.encoder).packet(&self.walk.joints, self.walk.frame(frame), self.clock);
        for to in &self.sources {
            self.tracker
                .send_to(&packet, to)
                .expect("loopback takes it");
        }
    }

    fn hips(&self) -> Vec<Vec3> {
        (self.characters.iter())
            .map(|&(_, hips)| self.app.world().get::<Transform>(hips).unwrap().translation)
            .collect()
    }

    /// How many frames the streamed characters have taken in all.
    fn frames_taken(&mut self) -> u64 {
        let world = self.app.world_mut();
        world
            .query::<&LiveStatus>()
            .iter(world)
            .map(|s| s.frames)
            .sum()
    }
}

fn latency(c: &mut Criterion, template: &TemplateModel, walk: &Motion) {
    let mut group = c.benchmark_group("live: a VMC frame sent to its pose in the transforms");
    group.sample_size(30);
    for count in [1, 10, 100] {
        let mut crowd = crowd(count, true, template, walk);
        group.bench_function(format!("{count} streamed characters"), |b| {
            b.iter_custom(|iterations| {
                let mut total = Duration::ZERO;
                for _ in 0..iterations {
                    let before = crowd.hips();
                    let sent = Instant::now();
                    crowd.send();
                    while crowd
                        .hips()
                        .iter()
                        .zip(&before)
                        .any(|(now, was)| now == was)
                    {
                        crowd.app.update();
                        assert!(sent.elapsed() < PATIENCE, "a frame never came through");
                    }
                    total += sent.elapsed();
                }
                total
            })
        });
    }
    group.finish();
}

fn per_frame(c: &mut Criterion, template: &TemplateModel, walk: &Motion) {
    let mut group = c.benchmark_group("live: one update of 100 characters");
    group.sample_size(30);
    let mut elsewhere = vec![0u8; ELSEWHERE];
    let mut streamed = crowd(100, true, template, walk);
    let taken_before = streamed.frames_taken();
    let mut updates = 0u64;
    group.bench_function("100 streamed over VMC, a new frame each", |b| {
        b.iter_custom(|iterations| {
            let mut total = Duration::ZERO;
            for _ in 0..iterations {
                streamed.send();
                // Read by the sources' threads before the update is timed.
                between_updates(&mut elsewhere);
                let started = Instant::now();
                streamed.app.update();
                total += started.elapsed();
                updates += 1;
            }
            total
        })
    });
    let taken = streamed.frames_taken() - taken_before;
    eprintln!(
        "{taken} frames taken in {updates} updates of 100 streamed characters ({:.1} a character an update)",
        taken as f64 / (100 * updates.max(1)) as f64
    );
    // The same, the frames handed to the streams in code: the retargeting and posing alone,
    // without the reading threads' work beside it.
    let mut pushed = 0;
    group.bench_function("100 streamed, a new frame each pushed in code", |b| {
        b.iter_custom(|iterations| {
            let mut total = Duration::ZERO;
            for _ in 0..iterations {
                pushed += 1;
                let frame = streamed
                    .walk
                    .frame(pushed % streamed.walk.frame_count())
                    .to_vec();
                let world = streamed.app.world_mut();
                for mut stream in world.query::<&mut MotionStream>().iter_mut(world) {
                    stream.push(frame.clone());
                }
                between_updates(&mut elsewhere);
                let started = Instant::now();
                streamed.app.update();
                total += started.elapsed();
            }
            total
        })
    });
    let mut playing = crowd(100, false, template, walk);
    group.bench_function("100 playing the walk's clip", |b| {
        b.iter_custom(|iterations| {
            let mut total = Duration::ZERO;
            for _ in 0..iterations {
                // As long between updates as the streamed characters have.
                between_updates(&mut elsewhere);
                let started = Instant::now();
                playing.app.update();
                total += started.elapsed();
            }
            total
        })
    });
    group.finish();
}

fn live(c: &mut Criterion) {
    let template = load_template(&asset(paths::MANNEQUIN), &TemplateOptions::default())
        .expect("the project's mannequin");
    let walk =
        Motion::load(&asset(paths::WALK), &MotionOptions::default()).expect("the project's walk");
    latency(c, &template, &walk);
    per_frame(c, &template, &walk);
}

criterion_group!(benches, live);
criterion_main!(benches);
