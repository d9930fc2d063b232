//! The mannequin's skeleton: joint names, hierarchy and rest positions (T-pose, metres, Y up,
//! facing +Z, so the character's left is +X).
//!
//! The names are those of the common Mixamo-style rigs without a prefix, so that motion capture
//! in that dialect maps onto the mannequin by name.

use bevy::math::Vec3;

/// One joint of the mannequin in its rest pose.
#[derive(Clone, Copy, Debug)]
pub struct MannequinJoint {
    pub name: &'static str,
    /// Index into [`JOINTS`]; parents come first.
    pub parent: Option<usize>,
    /// Position in model space (metres).
    pub position: Vec3,
}

const fn joint(
    name: &'static str,
    parent: Option<usize>,
    x: f32,
    y: f32,
    z: f32,
) -> MannequinJoint {
    MannequinJoint {
        name,
        parent,
        position: Vec3::new(x, y, z),
    }
}

/// Index of each joint in [`JOINTS`], by name, for the body plan and the motions.
pub mod index {
    pub const HIPS: usize = 0;
    pub const SPINE: usize = 1;
    pub const SPINE1: usize = 2;
    pub const SPINE2: usize = 3;
    pub const NECK: usize = 4;
    pub const HEAD: usize = 5;
    pub const LEFT_SHOULDER: usize = 6;
    pub const LEFT_ARM: usize = 7;
    pub const LEFT_FORE_ARM: usize = 8;
    pub const LEFT_HAND: usize = 9;
    pub const RIGHT_SHOULDER: usize = 10;
    pub const RIGHT_ARM: usize = 11;
    pub const RIGHT_FORE_ARM: usize = 12;
    pub const RIGHT_HAND: usize = 13;
    pub const LEFT_UP_LEG: usize = 14;
    pub const LEFT_LEG: usize = 15;
    pub const LEFT_FOOT: usize = 16;
    pub const LEFT_TOE_BASE: usize = 17;
    pub const RIGHT_UP_LEG: usize = 18;
    pub const RIGHT_LEG: usize = 19;
    pub const RIGHT_FOOT: usize = 20;
    pub const RIGHT_TOE_BASE: usize = 21;
}

use index::*;

/// The 22 joints, parents before children. Proportions of an adult 1.76 m tall.
pub const JOINTS: [MannequinJoint; 22] = [
    joint("Hips", None, 0.0, 0.96, 0.0),
    joint("Spine", Some(HIPS), 0.0, 1.06, -0.005),
    joint("Spine1", Some(SPINE), 0.0, 1.18, -0.01),
    joint("Spine2", Some(SPINE1), 0.0, 1.31, -0.01),
    joint("Neck", Some(SPINE2), 0.0, 1.49, -0.015),
    joint("Head", Some(NECK), 0.0, 1.585, 0.0),
    joint("LeftShoulder", Some(SPINE2), 0.035, 1.44, -0.01),
    joint("LeftArm", Some(LEFT_SHOULDER), 0.185, 1.435, -0.015),
    joint("LeftForeArm", Some(LEFT_ARM), 0.465, 1.435, -0.02),
    joint("LeftHand", Some(LEFT_FORE_ARM), 0.715, 1.435, -0.01),
    joint("RightShoulder", Some(SPINE2), -0.035, 1.44, -0.01),
    joint("RightArm", Some(RIGHT_SHOULDER), -0.185, 1.435, -0.015),
    joint("RightForeArm", Some(RIGHT_ARM), -0.465, 1.435, -0.02),
    joint("RightHand", Some(RIGHT_FORE_ARM), -0.715, 1.435, -0.01),
    joint("LeftUpLeg", Some(HIPS), 0.095, 0.91, 0.0),
    joint("LeftLeg", Some(LEFT_UP_LEG), 0.11, 0.5, 0.01),
    joint("LeftFoot", Some(LEFT_LEG), 0.12, 0.085, -0.02),
    joint("LeftToeBase", Some(LEFT_FOOT), 0.125, 0.025, 0.115),
    joint("RightUpLeg", Some(HIPS), -0.095, 0.91, 0.0),
    joint("RightLeg", Some(RIGHT_UP_LEG), -0.11, 0.5, 0.01),
    joint("RightFoot", Some(RIGHT_LEG), -0.12, 0.085, -0.02),
    joint("RightToeBase", Some(RIGHT_FOOT), -0.125, 0.025, 0.115),
];

/// Where each leaf joint's bone ends (BVH's "End Site"), as an offset from that joint.
pub fn end_site(joint: usize) -> Option<Vec3> {
    match joint {
        HEAD => Some(Vec3::new(0.0, 0.175, 0.01)),
        LEFT_HAND => Some(Vec3::new(0.17, 0.0, 0.0)),
        RIGHT_HAND => Some(Vec3::new(-0.17, 0.0, 0.0)),
        LEFT_TOE_BASE | RIGHT_TOE_BASE => Some(Vec3::new(0.0, 0.0, 0.085)),
        _ => None,
    }
}

/// The joint's position relative to its parent (its rest translation).
pub fn local_offset(joint: usize) -> Vec3 {
    let this = JOINTS[joint];
    match this.parent {
        Some(parent) => this.position - JOINTS[parent].position,
        None => this.position,
    }
}

/// The joints whose parent is `joint`.
pub fn children(joint: usize) -> impl Iterator<Item = usize> {
    (0..JOINTS.len()).filter(move |&j| JOINTS[j].parent == Some(joint))
}
