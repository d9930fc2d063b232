//! A streamed character with a clip of its own, and a stream recorded: the stream takes
//! the joints over from the clip while frames come, holds the last pose when they stop,
//! then eases back into the clip; a recording written as BVH on the character's skeleton
//! plays back as the stream posed it.

use crate::common::{asset_dir, spawn_joints};
use crate::motion_play::clip_app;
use crate::motion_retarget::{Walk, assert_posed_as_the_clip, walk_on_the_mannequin};
use bevy::prelude::*;
use bevy_picture_character::{
    defaults::paths,
    motion::{
        bvh::{Motion, MotionOptions},
        clip::{RootMotion, clip_for_template},
        mapping::{JointMapOverrides, map_joints},
        play::PlayMotion,
        record::MotionRecording,
        retarget::retarget,
        stream::{MotionStream, MotionStreamPlugin},
    },
};

/// Frames a second of the apps here ([`clip_app`]'s): the walk's own rate.
const FPS: f64 = 30.0;

/// An app that plays clips and streams.
fn app() -> App {
    let mut app = clip_app();
    app.add_plugins(MotionStreamPlugin);
    app
}

fn stream_of(walk: &Walk) -> MotionStream {
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    MotionStream::new(&walk.motion.joints, skeleton, &walk.map).unwrap()
}

fn push(app: &mut App, character: Entity, walk: &Walk, frame: usize) {
    (app.world_mut().get_mut::<MotionStream>(character).unwrap())
        .push(walk.motion.frame(frame).to_vec());
}

fn rotations(app: &App, joints: &[Entity]) -> Vec<Quat> {
    (joints.iter())
        .map(|&j| app.world().get::<Transform>(j).unwrap().rotation)
        .collect()
}

/// The angle between two rotations, read from the turn between them: its axis part's
/// length is the sine of half the angle, which keeps small angles that an arc cosine would
/// round to a milliradian.
fn angle(a: Quat, b: Quat) -> f32 {
    2.0 * (a.inverse() * b).xyz().length().min(1.0).asin()
}

/// The largest angle between two poses' joint rotations.
fn farthest(a: &[Quat], b: &[Quat]) -> f32 {
    (a.iter().zip(b))
        .map(|(a, b)| angle(*a, *b))
        .fold(0.0, f32::max)
}

#[test]
fn a_stream_takes_over_from_the_clip_holds_its_last_pose_then_eases_back_into_the_clip() {
    let walk = walk_on_the_mannequin();
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    let motion = Motion::load(&asset_dir().join(paths::WAVE), &MotionOptions::default()).unwrap();
    let wave = clip_for_template(
        &motion,
        &walk.template,
        &Default::default(),
        RootMotion::Travel,
    )
    .unwrap();
    let mut app = app();
    let wave = (app.world_mut().resource_mut::<Assets<AnimationClip>>()).add(wave);
    // Two characters waving, started together: one streamed, one left to its clip.
    let world = app.world_mut();
    let streamed = world
        .spawn((PlayMotion::new(wave.clone()), stream_of(&walk)))
        .id();
    let joints = spawn_joints(world, skeleton, streamed);
    let waving = world.spawn(PlayMotion::new(wave)).id();
    let clip_joints = spawn_joints(world, skeleton, waving);
    for _ in 0..5 {
        app.update();
    }
    push(&mut app, streamed, &walk, 12);
    app.update();
    // The stream has the joints, whatever the clip plays beneath.
    assert_posed_as_the_clip(app.world(), &joints, skeleton, &walk.moved, (12, 12));
    // No more frames: held for a second (less a frame, to be clear of the edge)…
    let hold = app.world().get::<MotionStream>(streamed).unwrap().hold;
    for _ in 1..(hold.as_secs_f64() * FPS) as usize {
        app.update();
    }
    assert_posed_as_the_clip(app.world(), &joints, skeleton, &walk.moved, (12, 12));
    // …then eased back: each joint turned from the clip's pose toward the held one by the
    // same share, less every frame…
    let held = rotations(&app, &joints);
    let mut shares = Vec::new();
    for _ in 0..20 {
        app.update();
        let (now, clip) = (rotations(&app, &joints), rotations(&app, &clip_joints));
        let share: Vec<f32> = (0..joints.len())
            .filter(|&j| angle(held[j], clip[j]) > 0.2)
            .map(|j| angle(now[j], clip[j]) / angle(held[j], clip[j]))
            .collect();
        assert!(!share.is_empty(), "the wave and the walk differ");
        let (low, high) = (
            share.iter().copied().fold(f32::MAX, f32::min),
            share.iter().copied().fold(0.0, f32::max),
        );
        assert!(high - low < 0.02, "{share:?}");
        shares.push(high);
    }
    eprintln!("the held pose's share while easing back: {shares:?}");
    assert!(shares.windows(2).all(|s| s[1] <= s[0] + 1e-4), "{shares:?}");
    assert!(
        shares[0] > 0.9 && shares[8] < 0.8 && shares[8] > 0.2,
        "{shares:?}"
    );
    // …until the clip has the joints again, where it is now.
    let left = farthest(&rotations(&app, &joints), &rotations(&app, &clip_joints));
    assert!(left < 1e-5, "{left} rad from the clip");
}

/// An app streaming the walk's first `frames` frames to a character recording them to
/// `file` in the tests' output folder (not written yet); the character and the path.
fn recorded_walk(walk: &Walk, file: &str, frames: usize) -> (App, Entity, std::path::PathBuf) {
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    let path = crate::common::output_dir().join(file);
    let _ = std::fs::remove_file(&path);
    let mut app = app();
    let world = app.world_mut();
    let character = world
        .spawn((stream_of(walk), MotionRecording::to(&path)))
        .id();
    spawn_joints(world, skeleton, character);
    for frame in 0..frames {
        push(&mut app, character, walk, frame);
        app.update();
    }
    (app, character, path)
}

#[test]
fn a_recorded_stream_is_a_bvh_file_on_the_characters_skeleton_that_plays_as_it_was_streamed() {
    let walk = walk_on_the_mannequin();
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    let frames = 30;
    let (mut app, character, path) = recorded_walk(&walk, "recorded_walk.bvh", frames);
    app.world_mut()
        .entity_mut(character)
        .remove::<MotionRecording>();
    let recorded = Motion::load(&path, &MotionOptions::default()).unwrap();
    assert_eq!(recorded.frame_count(), frames);
    assert!((recorded.frame_time - 1.0 / FPS as f32).abs() < 1e-6);
    // The mannequin's skeleton from its hips down.
    let names: Vec<&str> = recorded.joints.iter().map(|j| j.name.as_str()).collect();
    let hips = skeleton.find("Hips").unwrap();
    assert_eq!(names[0], "Hips");
    assert_eq!(names.len(), skeleton.joints.len() - hips);
    // Played back on the mannequin, it poses every joint as the stream did.
    let map = map_joints(
        &recorded.skeleton(),
        skeleton,
        walk.template.skin.as_ref(),
        &JointMapOverrides::default(),
    )
    .unwrap();
    let played = retarget(&recorded, skeleton, &map).unwrap();
    let mut worst = 0.0f32;
    for frame in 0..frames {
        let a = played.local_rotations(frame);
        let b = walk.moved.local_rotations(frame);
        worst = worst.max(farthest(a, b));
    }
    eprintln!("recorded against streamed: {worst:.2e} rad at worst");
    assert!(worst < 1e-4, "{worst}");
    // Its hips travel as the stream's did from where it started.
    let travel = |m: &bevy_picture_character::motion::retarget::Retargeted, f: usize| {
        m.hips_position(f) - m.hips_position(0)
    };
    let drift = travel(&played, frames - 1).distance(travel(&walk.moved, frames - 1));
    assert!(drift < 1e-3, "{drift} m");
}

#[test]
fn a_recording_is_written_when_the_app_exits() {
    let walk = walk_on_the_mannequin();
    let (mut app, _, path) = recorded_walk(&walk, "recorded_on_exit.bvh", 4);
    assert!(!path.exists(), "written before the end");
    app.world_mut().write_message(AppExit::Success);
    app.update();
    let recorded = Motion::load(&path, &MotionOptions::default()).unwrap();
    assert_eq!(recorded.frame_count(), 4);
}
