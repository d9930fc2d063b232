//! The per-frame CPU cost of animating many characters: 100 and 1000 CesiumMan scenes
//! (spawned by Bevy's glTF loader) playing either the project's walk retargeted onto
//! CesiumMan's skeleton ([`PlayMotion`]) or CesiumMan's own glTF animation as Bevy loaded
//! it. Both end as Bevy clips on Bevy's animation player, so they should cost the same. Only
//! the main world's update is timed (animation, transforms), not rendering.
//!
//! Needs the real test data (`PICCHAR_TESTDATA`) for CesiumMan and a Vulkan adapter (Mesa's
//! lavapipe will do) to build the app:
//!
//! ```text
//! PICCHAR_TESTDATA=../shared/testdata WGPU_BACKEND=vulkan cargo bench --bench animation
//! ```

use bevy::{
    app::Main, gltf::Gltf, prelude::*, time::TimeUpdateStrategy,
    world_serialization::WorldAssetRoot,
};
use bevy_picture_character::{
    core::template::{TemplateOptions, load_template},
    motion::{
        bvh::{Motion, MotionOptions},
        clip::{RootMotion, clip_for_template},
        play::{MotionPlaybackPlugin, PlayMotion},
    },
    render::{HeadlessRenderer, HeadlessSettings},
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::path::{Path, PathBuf};
use std::time::Duration;

const MODEL: &str = "CesiumMan.glb";

#[derive(Clone, Copy, Debug)]
enum Driven {
    Retargeted,
    Gltf,
}

#[derive(Resource)]
struct Setup {
    count: usize,
    walk: AnimationClip,
    driven: Driven,
}

fn spawn_characters(
    mut commands: Commands,
    setup: Res<Setup>,
    assets: Res<AssetServer>,
    mut clips: ResMut<Assets<AnimationClip>>,
) {
    let walk = clips.add(setup.walk.clone());
    let side = (setup.count as f32).sqrt().ceil() as usize;
    for k in 0..setup.count {
        let at = Vec3::new((k % side) as f32, 0.0, (k / side) as f32) * 1.5;
        let mut character = commands.spawn((
            WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset(MODEL))),
            Transform::from_translation(at),
        ));
        if let Driven::Retargeted = setup.driven {
            character.insert(PlayMotion::new(walk.clone()));
        }
    }
}

/// Starts the glTF's own animation on every player its loader made.
fn play_gltf_animation(world: &mut World, gltf: &Handle<Gltf>) -> bool {
    let Some(clip) = world
        .resource::<Assets<Gltf>>()
        .get(gltf)
        .and_then(|g| g.animations.first().cloned())
    else {
        return false;
    };
    let (graph, node) = AnimationGraph::from_clip(clip);
    let graph = world.resource_mut::<Assets<AnimationGraph>>().add(graph);
    let players: Vec<Entity> = world
        .query_filtered::<Entity, (With<AnimationPlayer>, Without<AnimationGraphHandle>)>()
        .iter(world)
        .collect();
    for entity in &players {
        let mut player = AnimationPlayer::default();
        player.play(node).repeat();
        world
            .entity_mut(*entity)
            .insert((player, AnimationGraphHandle(graph.clone())));
    }
    !players.is_empty()
}

/// Builds the app and runs it until every character plays; `None` without test data or a
/// Vulkan adapter.
fn app(count: usize, driven: Driven, data: &Path) -> Option<HeadlessRenderer> {
    let models = data.join("gltf/khronos");
    let template = load_template(&models.join(MODEL), &TemplateOptions::default()).ok()?;
    let walk_file = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/motions/walk.bvh");
    let motion = Motion::load(&walk_file, &MotionOptions::default()).ok()?;
    let walk =
        clip_for_template(&motion, &template, &Default::default(), RootMotion::Travel).ok()?;
    let settings = HeadlessSettings {
        width: 64,
        height: 64,
        asset_folder: models.display().to_string(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        app.add_plugins(MotionPlaybackPlugin)
            .insert_resource(Setup {
                count,
                walk,
                driven,
            })
            .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
                1.0 / 60.0,
            )))
            .add_systems(Startup, spawn_characters);
    })
    .ok()?;
    let gltf: Handle<Gltf> = renderer.world_mut().resource::<AssetServer>().load(MODEL);
    let mut started = false;
    for _ in 0..2000 {
        let world = renderer.world_mut();
        world.run_schedule(Main);
        if let Driven::Gltf = driven
            && !started
            && world.query::<&AnimationPlayer>().iter(world).count() >= count
        {
            started = play_gltf_animation(world, &gltf);
        }
        let playing = world
            .query::<&AnimationPlayer>()
            .iter(world)
            .filter(|p| !p.all_finished() && p.playing_animations().count() > 0)
            .count();
        if playing >= count {
            return Some(renderer);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    eprintln!("{count} characters ({driven:?}) never all played");
    None
}

fn characters(c: &mut Criterion) {
    let Some(data) = std::env::var_os("PICCHAR_TESTDATA").map(PathBuf::from) else {
        eprintln!("animation bench: skipped: PICCHAR_TESTDATA is not set");
        return;
    };
    let mut group = c.benchmark_group("animating CesiumMan characters, main world update");
    group.sample_size(20);
    for count in [100, 1000] {
        for driven in [Driven::Retargeted, Driven::Gltf] {
            let Some(mut renderer) = app(count, driven, &data) else {
                eprintln!("animation bench: skipped: no adapter or no CesiumMan");
                return;
            };
            group.bench_function(format!("{count} characters, {driven:?} clip"), |b| {
                b.iter(|| renderer.world_mut().run_schedule(Main))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, characters);
criterion_main!(benches);
