//! The project's walk, retargeted onto the mannequin and played by Bevy's animation player
//! with GPU skinning, rendered headless: half a stride apart, the legs are elsewhere and the
//! shadow on the ground has moved.

use crate::common::{RENDER_LOCK, asset_dir, gpu_or_skip, is_clay, load, luminance, output_dir};
use bevy::{
    camera::visibility::DynamicSkinnedMeshBounds, mesh::skinning::SkinnedMesh, prelude::*,
    time::TimeUpdateStrategy, world_serialization::WorldAssetRoot,
};
use bevy_picture_character::{
    defaults::paths,
    motion::{
        bvh::{Motion, MotionOptions},
        clip::{RootMotion, clip_for_template},
        play::{MotionPlaybackPlugin, PlayMotion},
    },
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, Stage},
};
use image::RgbaImage;
use std::time::Duration;

#[derive(Resource)]
struct Walk(AnimationClip);

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut clips: ResMut<Assets<AnimationClip>>,
    walk: Res<Walk>,
    target: Res<HeadlessTarget>,
    assets: Res<AssetServer>,
) {
    Stage::default().spawn(
        &mut commands,
        &mut meshes,
        &mut materials,
        Some(target.render_target()),
    );
    commands.spawn((
        WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset(paths::MANNEQUIN))),
        PlayMotion::new(clips.add(walk.0.clone())),
    ));
}

/// Renders the walk at `seconds`.
fn frame_at(renderer: &mut HeadlessRenderer, seconds: f32, name: &str) -> RgbaImage {
    let world = renderer.world_mut();
    for mut player in world.query::<&mut AnimationPlayer>().iter_mut(world) {
        for (_, animation) in player.playing_animations_mut() {
            animation.seek_to(seconds);
        }
    }
    renderer
        .capture_png(&output_dir().join(name))
        .expect("capture a frame")
}

#[test]
fn a_walk_moves_the_legs_and_the_shadow() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !gpu_or_skip("a_walk_moves_the_legs_and_the_shadow") {
        return;
    }
    let motion = Motion::load(&asset_dir().join(paths::WALK), &MotionOptions::default()).unwrap();
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let walk =
        clip_for_template(&motion, &template, &Default::default(), RootMotion::Travel).unwrap();
    let settings = HeadlessSettings {
        width: 640,
        height: 480,
        asset_folder: asset_dir().display().to_string(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        app.add_plugins(MotionPlaybackPlugin)
            .insert_resource(Walk(walk))
            .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::ZERO))
            .add_systems(Startup, setup);
    })
    .expect("start the headless renderer");
    let ready = renderer.update_until(600, |world| {
        world.query::<&SkinnedMesh>().iter(world).next().is_some()
            && world
                .query::<&AnimationPlayer>()
                .iter(world)
                .next()
                .is_some()
    });
    assert!(ready, "the mannequin never appeared with a player");
    // Its bounds follow the skinned pose, so a walk away from the bind pose is never culled.
    let world = renderer.world_mut();
    assert!(
        world
            .query_filtered::<(), (With<SkinnedMesh>, With<DynamicSkinnedMeshBounds>)>()
            .iter(world)
            .next()
            .is_some(),
        "the skinned mesh has no dynamic bounds"
    );
    let first = frame_at(&mut renderer, 0.0, "playback_walk_0.png");
    let later = frame_at(&mut renderer, 0.5, "playback_walk_1.png");

    // The character's rows (clay in either frame); the legs are the lower part.
    let (w, h) = first.dimensions();
    let clay = |x, y| is_clay(&first, x, y) || is_clay(&later, x, y);
    let rows: Vec<u32> = (0..h).filter(|&y| (0..w).any(|x| clay(x, y))).collect();
    let (top, bottom) = (rows[0], *rows.last().unwrap());
    let knees = top + (bottom - top) * 3 / 4;
    let (mut legs_moved, mut body) = (0, 0);
    let mut shadow_moved = 0;
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (is_clay(&first, x, y), is_clay(&later, x, y));
            if y >= knees && a != b {
                legs_moved += 1;
            }
            if a || b {
                body += 1;
            } else if y > top && (luminance(&first, x, y) - luminance(&later, x, y)).abs() > 20.0 {
                shadow_moved += 1;
            }
        }
    }
    eprintln!(
        "walk: {body} character pixels; {legs_moved} below the knees and {shadow_moved} of ground changed"
    );
    assert!(body > 2_000, "the character is hardly there: {body} pixels");
    assert!(
        legs_moved > 300,
        "the lower legs barely moved: {legs_moved} pixels"
    );
    assert!(
        shadow_moved > 300,
        "the shadow barely moved: {shadow_moved} pixels"
    );
}
