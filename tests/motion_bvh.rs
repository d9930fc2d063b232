//! Every BVH file the project ships and every one in the real test data reads into a motion
//! with its data's frame count, finite poses and a skeleton of human height standing Y up.

use crate::common::{asset_dir, bvh_files, testdata};
use bevy::math::Vec3;
use bevy_picture_character::{
    core::body::humanoid::{BodyJoint, Humanoid},
    defaults::paths,
    motion::bvh::{Motion, MotionOptions},
};
use std::path::Path;

/// Frames of data in the file: the non-empty lines after `Frame Time`.
fn data_rows(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip_while(|l| !l.trim_start().starts_with("Frame Time"))
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .count()
}

fn check(path: &Path) {
    let motion = Motion::load(path, &MotionOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.file_name().unwrap().to_string_lossy();
    assert_eq!(motion.frame_count(), data_rows(path), "{name}");
    for f in 0..motion.frame_count() {
        for pose in motion.frame(f) {
            assert!(
                pose.translation.is_finite() && pose.rotation.is_finite(),
                "{name}: frame {f}"
            );
            assert!(pose.rotation.is_normalized(), "{name}: frame {f}");
        }
    }
    // Standing up: over the first frame the joints spread more along Y than along Z, and the
    // highest one is above the root.
    let rest = motion.rest_positions();
    let world: Vec<Vec3> = motion.world_pose(0).iter().map(|&(_, p)| p).collect();
    let extent = |points: &[Vec3]| {
        points.iter().fold(Vec3::NEG_INFINITY, |m, p| m.max(*p))
            - points.iter().fold(Vec3::INFINITY, |m, p| m.min(*p))
    };
    let (rest_extent, posed_extent) = (extent(&rest), extent(&world));
    assert!(
        rest_extent.y > rest_extent.z,
        "{name}: rest extent {rest_extent}"
    );
    assert!(
        posed_extent.y > posed_extent.z,
        "{name}: first frame extent {posed_extent}"
    );
    let top = rest.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    assert!(top > rest[0].y, "{name}: nothing above the root");
    eprintln!(
        "{name}: {} joints, {} frames of {:.4} s ({:.1} s), rest height {:.2} m{}",
        motion.joints.len(),
        motion.frame_count(),
        motion.frame_time,
        motion.duration(),
        rest_extent.y,
        if motion.warnings.is_empty() {
            String::new()
        } else {
            format!("; {}", motion.warnings.join("; "))
        }
    );
}

#[test]
fn the_projects_motions_read() {
    for file in [paths::WALK, paths::WAVE] {
        check(&asset_dir().join(file));
    }
}

#[test]
fn every_real_bvh_file_reads() {
    let Some(data) = testdata("every_real_bvh_file_reads") else {
        return;
    };
    let files = bvh_files(&data);
    assert!(files.len() >= 7, "{files:?}");
    for path in &files {
        check(path);
    }
}

/// The body parts of every real motion's skeleton are recognised from its names, and — with
/// the names taken away — from its shape alone, to the same limb joints.
#[test]
fn every_real_skeleton_is_read_as_a_humanoid_by_name_and_by_shape() {
    let Some(data) = testdata("every_real_skeleton_is_read_as_a_humanoid_by_name_and_by_shape")
    else {
        return;
    };
    let mut files = vec![asset_dir().join(paths::WALK)];
    files.extend(bvh_files(&data));
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let skeleton = Motion::load(&path, &MotionOptions::default())
            .unwrap()
            .skeleton();
        let by_name = Humanoid::classify(&skeleton, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut nameless = skeleton.clone();
        for (k, joint) in nameless.joints.iter_mut().enumerate() {
            joint.name = format!("joint{k}");
        }
        let by_shape =
            Humanoid::classify(&nameless, None).unwrap_or_else(|e| panic!("{name} by shape: {e}"));
        let label = |h: &Humanoid, part| {
            h.get(part)
                .map(|j| skeleton.joints[j].name.as_str())
                .unwrap_or("-")
        };
        for part in BodyJoint::REQUIRED {
            eprintln!(
                "{name}: {part:?}: {} / {}",
                label(&by_name, part),
                label(&by_shape, part)
            );
        }
        for part in BodyJoint::limb_joints() {
            assert_eq!(
                label(&by_name, part),
                label(&by_shape, part),
                "{name}: {part:?}"
            );
        }
    }
}

/// `asset_server.load("motions/walk.bvh")` gives the same motion as reading the file, and a
/// broken file fails to load instead of panicking.
#[test]
fn bvh_files_load_as_bevy_assets() {
    use bevy::{asset::LoadState, prelude::*};
    use bevy_picture_character::motion::asset::MotionAssetPlugin;
    let broken = std::env::temp_dir().join("picchar-broken-motion");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::copy(asset_dir().join(paths::WALK), broken.join("walk.bvh")).unwrap();
    std::fs::write(
        broken.join("broken.bvh"),
        "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n",
    )
    .unwrap();
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: broken.display().to_string(),
            ..default()
        },
        MotionAssetPlugin,
    ));
    let server = app.world().resource::<AssetServer>().clone();
    let walk: Handle<Motion> = server.load("walk.bvh");
    let bad: Handle<Motion> = server.load("broken.bvh");
    // Loading runs on other threads: under a busy test run it can take a while.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while std::time::Instant::now() < deadline {
        app.update();
        let settled = |h: &Handle<Motion>| {
            matches!(
                server.load_state(h),
                LoadState::Loaded | LoadState::Failed(_)
            )
        };
        if settled(&walk) && settled(&bad) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let motions = app.world().resource::<Assets<Motion>>();
    let loaded = motions.get(&walk).expect("the walk loaded");
    let direct = Motion::load(&asset_dir().join(paths::WALK), &MotionOptions::default()).unwrap();
    assert_eq!(loaded.frame_count(), direct.frame_count());
    assert_eq!(loaded.joints, direct.joints);
    match server.load_state(&bad) {
        LoadState::Failed(error) => {
            let message = error.to_string();
            assert!(message.contains("line 4"), "{message}");
        }
        state => panic!("the broken file: {state:?}"),
    }
}
