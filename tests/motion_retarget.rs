//! Every real motion, mapped and retargeted onto the mannequin, RiggedFigure and CesiumMan
//! without a hand-written map: its bones point where the capture's do and its feet do not
//! sink into the ground.

use crate::common::{asset_dir, bvh_files, load, spawn_joints, testdata};
use bevy::math::Vec3;
use bevy_picture_character::{
    core::body::humanoid::BodyJoint,
    core::template::TemplateModel,
    defaults::paths,
    motion::{
        bvh::{Motion, MotionOptions},
        mapping::{JointMap, JointMapOverrides, MappingError, map_joints},
        retarget::{RestPose, Retargeted, retarget},
    },
};

/// The bones compared: a mapped part and the mapped part its bone points to.
const BONES: [(BodyJoint, BodyJoint); 11] = {
    use bevy_picture_character::core::body::humanoid::Side::{Left, Right};
    [
        (BodyJoint::UpperArm(Left), BodyJoint::LowerArm(Left)),
        (BodyJoint::LowerArm(Left), BodyJoint::Hand(Left)),
        (BodyJoint::UpperArm(Right), BodyJoint::LowerArm(Right)),
        (BodyJoint::LowerArm(Right), BodyJoint::Hand(Right)),
        (BodyJoint::UpperLeg(Left), BodyJoint::LowerLeg(Left)),
        (BodyJoint::LowerLeg(Left), BodyJoint::Foot(Left)),
        (BodyJoint::UpperLeg(Right), BodyJoint::LowerLeg(Right)),
        (BodyJoint::LowerLeg(Right), BodyJoint::Foot(Right)),
        (BodyJoint::Spine, BodyJoint::Chest),
        (BodyJoint::Chest, BodyJoint::Neck),
        (BodyJoint::Neck, BodyJoint::Head),
    ]
};

fn pair(map: &JointMap, part: BodyJoint) -> Option<(usize, usize)> {
    map.pairs
        .iter()
        .find(|p| p.part == Some(part))
        .map(|p| (p.motion, p.template))
}

/// The automatic joint map of `motion` onto `template`, and the motion retargeted by it.
fn map_and_retarget(motion: &Motion, template: &TemplateModel) -> (JointMap, Retargeted) {
    let skeleton = template.skeleton.as_ref().unwrap();
    let map = map_joints(
        &motion.skeleton(),
        skeleton,
        template.skin.as_ref(),
        &JointMapOverrides::default(),
    )
    .unwrap();
    let moved = retarget(motion, skeleton, &map).unwrap();
    (map, moved)
}

/// The mean cosine between the capture's and the retargeted world bone directions over all
/// frames, and the lowest foot height below the template's rest foot height (fraction of
/// its height).
fn retarget_figures(motion: &Motion, template: &TemplateModel) -> (f64, f32) {
    let skeleton = template.skeleton.as_ref().unwrap();
    let (map, moved) = map_and_retarget(motion, template);
    let rest = RestPose::of(skeleton);
    // A bone of no length in either skeleton (CMU's neck starts where its chest does) has no
    // direction to compare.
    let source_rest = motion.rest_positions();
    let bones: Vec<_> = BONES
        .iter()
        .filter_map(|&(a, b)| Some((pair(&map, a)?, pair(&map, b)?)))
        .filter(|&((ma, ta), (mb, tb))| {
            source_rest[ma].distance(source_rest[mb]) > 1e-4
                && rest.positions[ta].distance(rest.positions[tb]) > 1e-4
        })
        .collect();
    let feet: Vec<usize> = [
        BodyJoint::Foot(bevy_picture_character::core::body::humanoid::Side::Left),
        BodyJoint::Foot(bevy_picture_character::core::body::humanoid::Side::Right),
    ]
    .iter()
    .map(|&f| pair(&map, f).unwrap().1)
    .collect();
    let (lo, hi) = rest
        .positions
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
    let height = hi - lo;
    let (mut total, mut count) = (0.0f64, 0usize);
    let mut lowest = f32::INFINITY;
    for f in 0..moved.frame_count() {
        let source: Vec<Vec3> = motion.world_pose(f).iter().map(|&(_, p)| p).collect();
        let (rotations, target) = moved.world_pose(&rest, f);
        assert!(
            target.iter().all(|p| p.is_finite()) && rotations.iter().all(|q| q.is_finite()),
            "frame {f}"
        );
        for &((ma, ta), (mb, tb)) in &bones {
            let s = (moved.facing * (source[mb] - source[ma])).normalize_or_zero();
            let t = (target[tb] - target[ta]).normalize_or_zero();
            total += s.dot(t) as f64;
            count += 1;
        }
        for &foot in &feet {
            lowest = lowest.min((target[foot].y - rest.positions[foot].y) / height);
        }
    }
    (total / count.max(1) as f64, lowest)
}

#[test]
fn every_motion_retargets_onto_every_humanoid_template() {
    let mut templates = vec![("mannequin", load(&asset_dir().join(paths::MANNEQUIN)))];
    let mut motions = vec![asset_dir().join(paths::WALK), asset_dir().join(paths::WAVE)];
    if let Some(data) = testdata("every_motion_retargets_onto_every_humanoid_template") {
        for (name, file) in [
            ("RiggedFigure", "khronos/RiggedFigure.glb"),
            ("CesiumMan", "khronos/CesiumMan.glb"),
        ] {
            templates.push((name, load(&data.join("gltf").join(file))));
        }
        motions.extend(bvh_files(&data));
    }
    let mut failures = Vec::new();
    for path in &motions {
        let motion = Motion::load(path, &MotionOptions::default()).unwrap();
        let file = path.file_name().unwrap().to_string_lossy();
        for (name, template) in &templates {
            let (cosine, lowest) = retarget_figures(&motion, template);
            eprintln!(
                "{file} on {name}: mean bone cosine {cosine:.4}, lowest foot {:+.2}% of height",
                lowest * 100.0
            );
            if cosine < 0.95 || lowest < -0.02 {
                failures.push(format!("{file} on {name}: {cosine:.4}, {lowest:+.4}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_joint_map_can_be_checked_and_overridden_by_name() {
    let motion = Motion::load(&asset_dir().join(paths::WALK), &MotionOptions::default()).unwrap();
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let (source, target) = (motion.skeleton(), template.skeleton.clone().unwrap());
    let automatic = map_joints(
        &source,
        &target,
        template.skin.as_ref(),
        &Default::default(),
    )
    .unwrap();
    let table = automatic.table(&source, &target);
    eprintln!("{table}");
    assert!(table.contains("LowerArm(Left)"), "{table}");
    // Drop the head, and drive the neck from the head joint instead.
    let overrides =
        JointMapOverrides::parse(r#"(pairs: {"Head": None, "Spine2": Some("Neck")})"#).unwrap();
    let changed = map_joints(&source, &target, template.skin.as_ref(), &overrides).unwrap();
    let head = source.find("Head").unwrap();
    let spine2 = source.find("Spine2").unwrap();
    assert_eq!(changed.template_of(head), None);
    assert_eq!(changed.template_of(spine2), target.find("Neck"));
    // Less the head's pair and the two the new pair replaces (Spine2's and the Neck's).
    assert_eq!(changed.pairs.len(), automatic.pairs.len() - 2);
    let unknown = JointMapOverrides::parse(r#"(pairs: {"Tail": Some("Neck")})"#).unwrap();
    assert!(matches!(
        map_joints(&source, &target, template.skin.as_ref(), &unknown),
        Err(MappingError::UnknownJoint { .. })
    ));
    assert!(JointMapOverrides::parse("(pairs: [1, 2])").is_err());
}

/// The project's walk, mapped and retargeted onto the mannequin.
pub(crate) struct Walk {
    pub motion: Motion,
    pub template: TemplateModel,
    pub map: JointMap,
    pub moved: Retargeted,
}

pub(crate) fn walk_on_the_mannequin() -> Walk {
    let motion = Motion::load(&asset_dir().join(paths::WALK), &MotionOptions::default()).unwrap();
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let (map, moved) = map_and_retarget(&motion, &template);
    Walk {
        motion,
        template,
        map,
        moved,
    }
}

/// The project's walk was made on the mannequin's own skeleton: retargeted onto it, every
/// mapped joint goes exactly where the motion puts it, frame by frame.
#[test]
fn a_motion_retargeted_onto_its_own_skeleton_is_unchanged() {
    let Walk {
        motion,
        template,
        map,
        moved,
    } = walk_on_the_mannequin();
    let skeleton = template.skeleton.as_ref().unwrap();
    assert!(moved.facing.angle_between(bevy::math::Quat::IDENTITY) < 1e-3);
    let rest = RestPose::of(skeleton);
    let mut worst = 0.0f32;
    for f in 0..moved.frame_count() {
        let source = motion.world_pose(f);
        let (_, target) = moved.world_pose(&rest, f);
        for pair in &map.pairs {
            worst = worst.max(source[pair.motion].1.distance(target[pair.template]));
        }
    }
    assert!(
        worst < 2e-3,
        "a joint is {worst} m from where the walk puts it"
    );
}

/// A live stream fed the walk's frames poses the joints as the walk's clip does: the same
/// rotations, and the hips where the clip puts them but for the clip's ground correction.
#[test]
fn a_motion_stream_poses_the_joints_as_the_clip_does() {
    use bevy::prelude::*;
    use bevy_picture_character::motion::stream::{MotionStream, MotionStreamPlugin};
    let Walk {
        motion,
        template,
        map,
        moved,
    } = walk_on_the_mannequin();
    let skeleton = template.skeleton.as_ref().unwrap();

    let mut app = App::new();
    app.add_plugins((MinimalPlugins, MotionStreamPlugin));
    let world = app.world_mut();
    let character = world
        .spawn(MotionStream::new(&motion.joints, skeleton, &map).unwrap())
        .id();
    let entities = spawn_joints(world, skeleton, character);
    let frame = 10;
    world
        .get_mut::<MotionStream>(character)
        .unwrap()
        .push(motion.frame(frame).to_vec());
    app.update();

    assert_posed_as_the_clip(app.world(), &entities, skeleton, &moved, (frame, frame));
}

/// The joint `entities` of `skeleton`, streamed from `first` (the stream's first frame) to
/// `frame`, posed as the clip `moved` poses them in `frame`: the same rotations; the hips
/// gone as far from where they started as the clip's went from its `first` frame (a stream
/// starts where the character stands), at the clip's height (both stand the walk's planted
/// foot on the ground, within a centimetre).
pub(crate) fn assert_posed_as_the_clip(
    world: &bevy::prelude::World,
    entities: &[bevy::prelude::Entity],
    skeleton: &bevy_picture_character::core::template::Skeleton,
    moved: &Retargeted,
    (first, frame): (usize, usize),
) {
    use bevy::prelude::*;
    for (j, &entity) in entities.iter().enumerate() {
        let rotation = world.get::<Transform>(entity).unwrap().rotation;
        let expected = moved.local_rotations(frame)[j];
        // The same rotation up to rounding (q and −q are one rotation).
        assert!(
            rotation.dot(expected).abs() > 1.0 - 1e-6,
            "{}: {rotation} against {expected}",
            skeleton.joints[j].name
        );
    }
    let hips = world
        .get::<Transform>(entities[moved.hips])
        .unwrap()
        .translation;
    let parent = skeleton.joints[moved.hips]
        .parent
        .map_or(Mat4::IDENTITY, |p| skeleton.joints[p].rest.inverse());
    let rest = skeleton.joints[moved.hips].rest.w_axis.truncate();
    let started = (moved.hips_position(first) - rest).with_y(0.0);
    let clip_hips = parent.transform_point3(moved.hips_position(frame) - started);
    assert!(
        (hips.x - clip_hips.x).abs() < 1e-4
            && (hips.z - clip_hips.z).abs() < 1e-4
            && (hips.y - clip_hips.y).abs() < 0.01,
        "{hips} against {clip_hips}"
    );
}
