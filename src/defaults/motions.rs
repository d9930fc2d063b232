//! The generated motions, in BVH on the mannequin's skeleton: a walk cycle whose stance foot
//! stays planted on the ground, and a wave of the right hand.
//!
//! Poses are built as local joint rotations (quaternions), then written as BVH by
//! [`crate::motion::bvh_writer`].

use super::mannequin::skeleton::{self, JOINTS, index::*};
use crate::motion::bvh::{JointPose, MotionJoint};
use crate::motion::bvh_writer::bvh_text;
use bevy::math::{Mat4, Quat, Vec3};
use std::f32::consts::{PI, TAU};

/// Frames per second of the generated motions.
const FPS: f32 = 30.0;

/// One frame: the root's position (metres) and each joint's local rotation.
struct Pose {
    root: Vec3,
    rotations: [Quat; JOINTS.len()],
}

impl Pose {
    fn rest() -> Self {
        Pose {
            root: JOINTS[HIPS].position,
            rotations: [Quat::IDENTITY; JOINTS.len()],
        }
    }

    /// Each joint's model-space transform in this pose.
    fn globals(&self) -> Vec<Mat4> {
        let mut globals: Vec<Mat4> = Vec::with_capacity(JOINTS.len());
        for (j, joint) in JOINTS.iter().enumerate() {
            let (parent, offset) = match joint.parent {
                Some(parent) => (globals[parent], skeleton::local_offset(j)),
                None => (Mat4::IDENTITY, self.root),
            };
            globals.push(parent * Mat4::from_rotation_translation(self.rotations[j], offset));
        }
        globals
    }
}

/// Points on the sole of each foot in the rest pose, with the bone that carries them.
fn sole_points() -> [(usize, Vec3); 6] {
    let sole = |foot: usize, toe: usize| {
        let x = JOINTS[foot].position.x;
        [
            (foot, Vec3::new(x, 0.0, -0.065)),
            (foot, Vec3::new(x, 0.0, JOINTS[toe].position.z)),
            (toe, Vec3::new(x, 0.0, 0.2)),
        ]
    };
    let [a, b, c] = sole(LEFT_FOOT, LEFT_TOE_BASE);
    let [d, e, f] = sole(RIGHT_FOOT, RIGHT_TOE_BASE);
    [a, b, c, d, e, f]
}

/// Where the rest-pose point `rest` carried by `bone` is in `pose`.
fn posed_point(globals: &[Mat4], bone: usize, rest: Vec3) -> Vec3 {
    let rest_bone = Mat4::from_translation(JOINTS[bone].position);
    (globals[bone] * rest_bone.inverse()).transform_point3(rest)
}

/// Arms hanging from the T-pose: `down` radians about Z, then `forward` swing about X.
fn hanging_arm(side: f32, down: f32, forward: f32) -> Quat {
    Quat::from_rotation_x(forward) * Quat::from_rotation_z(-side * down)
}

/// A smooth periodic pulse: 1 at phase `x = 0` (mod 2π), falling to 0 at `±half_width`.
fn pulse(x: f32, half_width: f32) -> f32 {
    let x = (x + PI).rem_euclid(TAU) - PI;
    if x.abs() >= half_width {
        return 0.0;
    }
    let c = 0.5 + 0.5 * (PI * x / half_width).cos();
    c * c
}

/// Two walk cycles of one second each, moving forward along +Z.
fn walk() -> Vec<Pose> {
    let cycle = 1.0;
    let frames = (2.0 * cycle * FPS) as usize;
    let mut poses: Vec<Pose> = Vec::with_capacity(frames);
    let mut forward = 0.0;
    let mut previous_globals: Option<Vec<Mat4>> = None;
    for frame in 0..frames {
        let phase = TAU * frame as f32 / FPS / cycle;
        let mut pose = Pose::rest();
        for (side, up_leg, leg, foot, arm, fore_arm, shift) in [
            (
                1.0,
                LEFT_UP_LEG,
                LEFT_LEG,
                LEFT_FOOT,
                LEFT_ARM,
                LEFT_FORE_ARM,
                0.0,
            ),
            (
                -1.0,
                RIGHT_UP_LEG,
                RIGHT_LEG,
                RIGHT_FOOT,
                RIGHT_ARM,
                RIGHT_FORE_ARM,
                PI,
            ),
        ] {
            let p = phase + shift;
            // The thigh swings forward (negative X) from p = -π/2 to its furthest at p = π/2,
            // where the heel strikes. The knee bends in the swing, to clear the ground, and a
            // little after the heel strike, to take the weight.
            let thigh = -(0.38 * p.sin() + 0.06);
            let knee = 0.04 + 0.8 * pulse(p + 0.3, 2.0) + 0.1 * pulse(p - 2.3, 0.7);
            pose.rotations[up_leg] = Quat::from_rotation_x(thigh);
            pose.rotations[leg] = Quat::from_rotation_x(knee);
            pose.rotations[foot] = Quat::from_rotation_x(-(thigh + knee) * 0.85);
            // Each arm swings with the opposite leg.
            pose.rotations[arm] = hanging_arm(side, 1.22, 0.32 * p.sin());
            pose.rotations[fore_arm] =
                Quat::from_rotation_y(-side * (0.25 + 0.15 * pulse(p - PI / 2.0, 1.5)));
        }
        pose.rotations[HIPS] = Quat::from_rotation_y(0.09 * phase.sin());
        pose.rotations[SPINE2] = Quat::from_rotation_y(-0.14 * phase.sin());
        pose.rotations[SPINE] = Quat::from_rotation_x(0.05);

        // With the root at the origin, find the lowest sole point: that foot stands. The body
        // then rises so the point touches y = 0, and moves forward by what that point moved
        // back since the last frame, so the stance foot does not slide.
        pose.root = Vec3::new(0.012 * phase.cos(), 0.0, 0.0);
        let globals = pose.globals();
        let (bone, rest, lowest) = sole_points()
            .into_iter()
            .map(|(bone, rest)| (bone, rest, posed_point(&globals, bone, rest)))
            .min_by(|a, b| a.2.y.total_cmp(&b.2.y))
            .expect("each foot has sole points");
        if let Some(previous) = &previous_globals {
            forward += posed_point(previous, bone, rest).z - lowest.z;
        }
        previous_globals = Some(globals);
        pose.root.y = -lowest.y;
        pose.root.z = forward;
        poses.push(pose);
    }
    poses
}

/// Three seconds: the right hand rises, waves five times and comes down.
fn wave() -> Vec<Pose> {
    let duration = 3.0;
    let frames = (duration * FPS) as usize;
    (0..frames)
        .map(|frame| {
            let t = frame as f32 / FPS;
            // 0 at rest, 1 with the arm up; eased in over 0.6 s and out over the last 0.6 s.
            let raise = smoothstep(0.0, 0.6, t) * (1.0 - smoothstep(duration - 0.6, duration, t));
            let waving = (TAU * 1.6 * (t - 0.6)).sin() * smoothstep(0.5, 0.9, t) * raise;
            let mut pose = Pose::rest();
            pose.rotations[LEFT_ARM] = hanging_arm(1.0, 1.3, -0.05);
            pose.rotations[LEFT_FORE_ARM] = Quat::from_rotation_y(-0.2);
            let rest_arm = hanging_arm(-1.0, 1.3, -0.05);
            let raised_arm = Quat::from_rotation_y(-0.35) * Quat::from_rotation_z(-0.45);
            pose.rotations[RIGHT_ARM] = rest_arm.slerp(raised_arm, raise);
            pose.rotations[RIGHT_FORE_ARM] = Quat::from_rotation_y(0.2)
                .slerp(Quat::from_rotation_z(-1.15 + 0.38 * waving), raise);
            pose.rotations[RIGHT_HAND] = Quat::from_rotation_z(0.25 * waving);
            pose.rotations[HEAD] =
                Quat::from_rotation_z(-0.08 * raise) * Quat::from_rotation_x(0.04 * raise);
            pose.rotations[SPINE1] = Quat::from_rotation_z(0.03 * raise);
            // Breathing and a little sway, feet where they stood.
            pose.root.y += 0.003 * (TAU * 0.4 * t).sin();
            pose.root.x += 0.01 * raise;
            pose
        })
        .collect()
}

fn smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Writes `poses` as a BVH file on the mannequin's skeleton.
fn to_bvh(poses: &[Pose]) -> String {
    let joints: Vec<MotionJoint> = (JOINTS.iter().enumerate())
        .map(|(j, joint)| MotionJoint {
            name: joint.name.into(),
            parent: joint.parent,
            // The root's place is its position channels'.
            offset: match joint.parent {
                None => Vec3::ZERO,
                Some(_) => skeleton::local_offset(j),
            },
            end_site: skeleton::end_site(j),
        })
        .collect();
    let frames: Vec<Vec<JointPose>> = (poses.iter())
        .map(|pose| {
            (joints.iter().zip(pose.rotations))
                .map(|(joint, rotation)| JointPose {
                    translation: match joint.parent {
                        None => pose.root,
                        Some(_) => joint.offset,
                    },
                    rotation,
                })
                .collect()
        })
        .collect();
    bvh_text(&joints, 1.0 / FPS, &frames)
}

/// The walk and the wave, as BVH text.
pub fn motions() -> Vec<super::GeneratedFile> {
    vec![
        super::GeneratedFile::new("motions/walk.bvh".into(), to_bvh(&walk()).into_bytes()),
        super::GeneratedFile::new("motions/wave.bvh".into(), to_bvh(&wave()).into_bytes()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walk_keeps_a_foot_on_the_ground_without_sliding() {
        let poses = walk();
        let mut previous: Option<Vec<Mat4>> = None;
        for (frame, pose) in poses.iter().enumerate() {
            let globals = pose.globals();
            let soles =
                sole_points().map(|(bone, rest)| (bone, rest, posed_point(&globals, bone, rest)));
            let lowest = soles.iter().map(|s| s.2.y).fold(f32::INFINITY, f32::min);
            assert!(
                lowest.abs() < 1e-4,
                "frame {frame}: lowest sole point at {lowest}"
            );
            if let Some(previous) = &previous {
                let (bone, rest, now) =
                    *soles.iter().min_by(|a, b| a.2.y.total_cmp(&b.2.y)).unwrap();
                let before = posed_point(previous, bone, rest);
                assert!(
                    (now.z - before.z).abs() < 1e-4,
                    "frame {frame}: the stance foot slid {} m",
                    now.z - before.z
                );
            }
            previous = Some(globals);
        }
        // Always forward, at about a walking pace.
        assert!(
            poses.windows(2).all(|w| w[1].root.z >= w[0].root.z),
            "the body steps back"
        );
        let speed =
            (poses.last().unwrap().root.z - poses[0].root.z) / ((poses.len() - 1) as f32 / FPS);
        assert!((0.6..2.0).contains(&speed), "walks at {speed} m/s");
    }

    #[test]
    fn wave_raises_the_right_hand_above_the_head() {
        let poses = wave();
        let hand_height = |pose: &Pose| pose.globals()[RIGHT_HAND].w_axis.y;
        let head = JOINTS[HEAD].position.y;
        let highest = poses.iter().map(hand_height).fold(f32::MIN, f32::max);
        assert!(
            highest > head,
            "the hand reaches {highest} m, the head is at {head} m"
        );
        assert!(
            hand_height(&poses[0]) < 1.0,
            "the clip starts with the arm down"
        );
    }
}
