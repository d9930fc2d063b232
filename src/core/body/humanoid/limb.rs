//! The body's limbs: which of the head, the arms, the legs or the torso they hang from each
//! joint and each vertex belongs to. A fit uses it to keep one limb off another's outline.

use super::{BodyJoint, Humanoid, Side};
use crate::core::template::{Skeleton, SkinWeights};
use bevy::reflect::Reflect;
use serde::{Deserialize, Serialize};

/// The torso and the limbs that hang from it.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Reflect,
)]
pub enum Limb {
    Torso,
    Head,
    Arm(Side),
    Leg(Side),
}

impl Limb {
    /// Whether the two meet: every limb meets the torso, and no limb another.
    pub fn meets(self, other: Limb) -> bool {
        self == other || self == Limb::Torso || other == Limb::Torso
    }

    /// The limb as a person names it ("left arm").
    pub fn describe(self) -> &'static str {
        match self {
            Limb::Torso => "torso",
            Limb::Head => "head",
            Limb::Arm(Side::Left) => "left arm",
            Limb::Arm(Side::Right) => "right arm",
            Limb::Leg(Side::Left) => "left leg",
            Limb::Leg(Side::Right) => "right leg",
        }
    }
}

impl BodyJoint {
    /// The limb this part's bone is in (the clavicles are the torso's).
    pub fn limb(self) -> Limb {
        match self {
            BodyJoint::Hips | BodyJoint::Spine | BodyJoint::Chest | BodyJoint::Clavicle(_) => {
                Limb::Torso
            }
            BodyJoint::Neck | BodyJoint::Head => Limb::Head,
            BodyJoint::UpperArm(side) | BodyJoint::LowerArm(side) | BodyJoint::Hand(side) => {
                Limb::Arm(side)
            }
            BodyJoint::UpperLeg(side)
            | BodyJoint::LowerLeg(side)
            | BodyJoint::Foot(side)
            | BodyJoint::Toes(side) => Limb::Leg(side),
        }
    }
}

impl Humanoid {
    /// Each joint's part: the nearest recognised part at or above it (a finger is its
    /// hand's), none above the hips or off the body's recognised parts.
    pub fn joint_parts(&self, skeleton: &Skeleton) -> Vec<Option<BodyJoint>> {
        let mut part_of: Vec<Option<BodyJoint>> = vec![None; skeleton.joints.len()];
        for (part, j) in self.parts() {
            part_of[j] = Some(part);
        }
        (0..skeleton.joints.len())
            .map(|j| {
                let mut at = Some(j);
                while let Some(k) = at {
                    if let Some(part) = part_of[k] {
                        return Some(part);
                    }
                    at = skeleton.joints[k].parent;
                }
                None
            })
            .collect()
    }

    /// Each joint's limb: that of its part (see [`Humanoid::joint_parts`]), the torso's
    /// where it has none.
    pub fn joint_limbs(&self, skeleton: &Skeleton) -> Vec<Limb> {
        self.joint_parts(skeleton)
            .into_iter()
            .map(|part| part.map_or(Limb::Torso, BodyJoint::limb))
            .collect()
    }

    /// Each vertex's limb: that of the joint it is weighted to most.
    pub fn vertex_limbs(&self, skeleton: &Skeleton, skin: &SkinWeights) -> Vec<Limb> {
        let limbs = self.joint_limbs(skeleton);
        skin.dominant_joints()
            .map(|joint| limbs.get(joint as usize).copied().unwrap_or(Limb::Torso))
            .collect()
    }
}
