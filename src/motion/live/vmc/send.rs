//! Frames of a motion sent as VMC, as a tracker sends its performer: each joint that is a
//! humanoid bone, by its Unity name, local to its parent, in Unity's axes; the avatar's root
//! where the motion's origin is; the clock and the loaded flag. For trying a VMC receiver
//! with a BVH file, and for testing one.

use super::unity::{mirrored_position, mirrored_rotation};
use crate::core::body::humanoid::{BodyJoint, Humanoid, HumanoidError, Side};
use crate::motion::bvh::{JointPose, MotionJoint, rest_positions, skeleton_of, world_pose};
use bevy::math::{Quat, Vec3};
use rosc::{OscBundle, OscMessage, OscPacket, OscTime, OscType};

/// Which of a motion's joints are which humanoid bones, to send its frames as VMC.
pub struct VmcEncoder {
    /// Each joint's Unity bone name, where it is one.
    names: Vec<Option<&'static str>>,
    sent: Vec<SentBone>,
}

/// A bone sent: its joint, its Unity name, and the nearest joint sent above it with its rest
/// offset from that joint (none for the root of what is sent).
struct SentBone {
    joint: usize,
    name: &'static str,
    parent: Option<(usize, Vec3)>,
}

impl VmcEncoder {
    /// Names `joints`' humanoid bones, as the retargeting recognises them (of a spine of
    /// more than three joints, its lowest and its highest two are sent).
    pub fn new(joints: &[MotionJoint]) -> Result<Self, HumanoidError> {
        let skeleton = skeleton_of(joints);
        let humanoid = Humanoid::classify(&skeleton, None)?;
        let mut names = vec![None; joints.len()];
        for (part, joint) in humanoid.parts() {
            names[joint] = unity_name(part);
        }
        // The spine's joints from the hips to the neck are Unity's Spine, Chest and
        // UpperChest, however the motion's parts divide them.
        let neck = humanoid.joint(BodyJoint::Neck);
        let hips = humanoid.joint(BodyJoint::Hips);
        let mut spine: Vec<usize> = Vec::new();
        let mut joint = joints[neck].parent;
        while let Some(j) = joint.filter(|&j| j != hips) {
            spine.push(j);
            joint = joints[j].parent;
        }
        // A neck that does not hang from the hips has no spine to name.
        if joint.is_none() {
            spine.clear();
        }
        spine.reverse();
        for &j in &spine {
            names[j] = None;
        }
        let spine_names: &[&str] = match spine.len() {
            0 => &[],
            1 => &["Spine"],
            2 => &["Spine", "Chest"],
            _ => &["Spine", "Chest", "UpperChest"],
        };
        let picked = match spine.len() {
            0..=3 => spine.clone(),
            n => vec![spine[0], spine[n - 2], spine[n - 1]],
        };
        for (&j, &name) in picked.iter().zip(spine_names) {
            names[j] = Some(name);
        }
        let rest = rest_positions(joints);
        // The nearest of joint `j`'s ancestors that is sent.
        let sent_parent = |j: usize| {
            let mut parent = joints[j].parent;
            while let Some(p) = parent {
                if names[p].is_some() {
                    return Some(p);
                }
                parent = joints[p].parent;
            }
            None
        };
        let sent = (names.iter().enumerate())
            .filter_map(|(j, name)| {
                Some(SentBone {
                    joint: j,
                    name: (*name)?,
                    parent: sent_parent(j).map(|p| (p, rest[j] - rest[p])),
                })
            })
            .collect();
        Ok(VmcEncoder { names, sent })
    }

    /// The joints that are no humanoid bone, and so are not sent (a twist bone, a finger,
    /// a fourth spine joint): their turns are lost to a receiver.
    pub fn left_out<'a>(&self, joints: &'a [MotionJoint]) -> Vec<&'a str> {
        (joints.iter().zip(&self.names))
            .filter(|(_, name)| name.is_none())
            .map(|(joint, _)| joint.name.as_str())
            .collect()
    }

    /// One frame as a VMC bundle: `frame` holds each of `joints`' local pose (as a
    /// [`crate::motion::bvh::Motion`]'s frames do) and `time` is the sender's clock. A bone
    /// is sent local to the nearest bone sent above it: where joints between are left out,
    /// its offset is the rest's from that bone, and its rotation the turn between the two
    /// (the left-out joints' own turns bend it no more).
    pub fn packet(&self, joints: &[MotionJoint], frame: &[JointPose], time: f32) -> Vec<u8> {
        let world = world_pose(joints, frame);
        let mut content = vec![
            message("/VMC/Ext/OK", vec![OscType::Int(1)]),
            message("/VMC/Ext/T", vec![OscType::Float(time)]),
            pose_message("/VMC/Ext/Root/Pos", "root", Vec3::ZERO, Quat::IDENTITY),
        ];
        for bone in &self.sent {
            let j = bone.joint;
            let (position, rotation) = match bone.parent {
                Some((p, offset)) => (offset, world[p].0.inverse() * world[j].0),
                None => (world[j].1, world[j].0),
            };
            content.push(pose_message(
                "/VMC/Ext/Bone/Pos",
                bone.name,
                position,
                rotation,
            ));
        }
        let bundle = OscPacket::Bundle(OscBundle {
            timetag: OscTime::from((0, 1)),
            content,
        });
        rosc::encoder::encode(&bundle).expect("a bundle of plain messages encodes")
    }
}

/// An OSC message.
pub(super) fn message(addr: &str, args: Vec<OscType>) -> OscPacket {
    OscPacket::Message(OscMessage {
        addr: addr.into(),
        args,
    })
}

/// A bone's (or the root's) pose message, in Unity's axes.
fn pose_message(addr: &str, name: &str, position: Vec3, rotation: Quat) -> OscPacket {
    let p = mirrored_position(position);
    let q = mirrored_rotation(rotation);
    let mut args = vec![OscType::String(name.into())];
    args.extend([p.x, p.y, p.z, q.x, q.y, q.z, q.w].map(OscType::Float));
    message(addr, args)
}

/// Unity's name of a body part's bone; the spine's are named by their place on it.
fn unity_name(part: BodyJoint) -> Option<&'static str> {
    let sided = |side: Side, left: &'static str, right: &'static str| match side {
        Side::Left => left,
        Side::Right => right,
    };
    Some(match part {
        BodyJoint::Hips => "Hips",
        BodyJoint::Neck => "Neck",
        BodyJoint::Head => "Head",
        BodyJoint::Spine | BodyJoint::Chest => return None,
        BodyJoint::Clavicle(s) => sided(s, "LeftShoulder", "RightShoulder"),
        BodyJoint::UpperArm(s) => sided(s, "LeftUpperArm", "RightUpperArm"),
        BodyJoint::LowerArm(s) => sided(s, "LeftLowerArm", "RightLowerArm"),
        BodyJoint::Hand(s) => sided(s, "LeftHand", "RightHand"),
        BodyJoint::UpperLeg(s) => sided(s, "LeftUpperLeg", "RightUpperLeg"),
        BodyJoint::LowerLeg(s) => sided(s, "LeftLowerLeg", "RightLowerLeg"),
        BodyJoint::Foot(s) => sided(s, "LeftFoot", "RightFoot"),
        BodyJoint::Toes(s) => sided(s, "LeftToes", "RightToes"),
    })
}
