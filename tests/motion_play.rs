//! Playing clips with Bevy's animation player: a character's joints are found by name and
//! animated, and changing its clip cross-fades from the old to the new one.

use crate::common::{asset_dir, load, spawn_joints};
use bevy::{animation::AnimationPlugin, prelude::*, time::TimeUpdateStrategy};
use bevy_picture_character::{
    defaults::paths,
    motion::{
        bvh::{Motion, MotionOptions},
        clip::{RootMotion, clip_for_template},
        play::{MotionPlaybackPlugin, PlayMotion},
    },
};
use std::time::Duration;

/// An app that plays clips, each update a thirtieth of a second on.
pub(crate) fn clip_app() -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin::default(),
        AnimationPlugin,
        MotionPlaybackPlugin,
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 30.0,
    )));
    app
}

#[test]
fn changing_the_clip_cross_fades_to_the_new_one() {
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let skeleton = template.skeleton.as_ref().unwrap();
    let clip = |file| {
        let motion = Motion::load(&asset_dir().join(file), &MotionOptions::default()).unwrap();
        clip_for_template(&motion, &template, &Default::default(), RootMotion::Travel).unwrap()
    };
    let mut app = clip_app();
    let (walk, wave) = {
        let mut clips = app.world_mut().resource_mut::<Assets<AnimationClip>>();
        (clips.add(clip(paths::WALK)), clips.add(clip(paths::WAVE)))
    };
    let world = app.world_mut();
    let character = world.spawn(PlayMotion::new(walk)).id();
    let joints = spawn_joints(world, skeleton, character);
    let arm = joints[skeleton.find("RightArm").unwrap()];
    let rest = world.get::<Transform>(arm).unwrap().rotation;
    for _ in 0..5 {
        app.update();
    }
    let playing = |app: &mut App| {
        let player = app.world().get::<AnimationPlayer>(character).unwrap();
        player.playing_animations().count()
    };
    assert_eq!(playing(&mut app), 1);
    let walking = app.world().get::<Transform>(arm).unwrap().rotation;
    assert!(
        walking.angle_between(rest) > 0.01,
        "the walk does not move the arm"
    );

    app.world_mut()
        .get_mut::<PlayMotion>(character)
        .unwrap()
        .clip = wave;
    app.update();
    app.update();
    assert_eq!(playing(&mut app), 2, "both clips play while they blend");
    // The fade lasts 0.3 s: ten frames later only the wave is left.
    for _ in 0..12 {
        app.update();
    }
    assert_eq!(playing(&mut app), 1);
    let waving = app.world().get::<Transform>(arm).unwrap().rotation;
    // The wave raises the right arm well above where the walk swings it.
    assert!(
        waving.angle_between(walking) > 0.5,
        "the arm turned only {} rad",
        waving.angle_between(walking)
    );
}
