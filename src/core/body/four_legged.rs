//! A four-legged body (a fox, a dog, a pig) read through the humanoid's joints: its front
//! legs are the arms (a foreleg has a shoulder, an elbow and a wrist, as an arm has), its
//! back legs the legs, and its spine and neck a person's laid along its length instead of
//! upright. Rigs name them so (the Khronos Fox's `b_RightUpperArm_06` is its right
//! foreleg), and an AnimatedDrawings annotation of a four-legged drawing marks the same
//! joints (`right_hip_f`, `right_knee_f`, `right_foot_f`: [`crate::core::annotation`]).
//!
//! Such a character is drawn from its side, so before anything else the template is turned
//! side-on, its head toward the side of the picture the drawing's head is on; then it is
//! posed as a humanoid is (§3), in the plane of that view, and every later stage (the
//! landmarks' rules, the limbs' regions, the pose controls) is the humanoid's.

use super::humanoid::{BodyJoint, Humanoid, Side};
use crate::core::annotation::BodyPoints;
use crate::core::template::{Skeleton, TemplateModel};
use bevy::math::{Mat4, Quat, Vec3};
use std::f32::consts::FRAC_PI_2;

/// How near the ground a figure's hands must be, as a share of its legs' length, for it to
/// stand on them: a person's hang about a leg's length above it, or half of one where they
/// reach the knees.
const HANDS_ON_THE_GROUND: f32 = 0.4;

/// A four-legged body: the humanoid joints its skeleton's names (or shape) give, and the
/// way its head points at rest.
#[derive(Clone, Debug, PartialEq)]
pub struct FourLegged {
    pub joints: Humanoid,
    /// The horizontal direction from its hips to its neck at rest (unit length).
    forward: Vec3,
}

impl FourLegged {
    /// `joints` read as a four-legged body, where `skeleton` stands on four at rest.
    pub fn recognise(joints: &Humanoid, skeleton: &Skeleton) -> Option<FourLegged> {
        let rest = skeleton.rest_positions();
        let at = |joint: BodyJoint| joints.get(joint).map(|j| rest[j]);
        let hips_to_neck = at(BodyJoint::Neck)? - at(BodyJoint::Hips)?;
        let level = hips_to_neck.with_y(0.0);
        let height = |joint| Some(at(joint)?.y);
        stands_on_four(height, level.length(), hips_to_neck.y).then(|| FourLegged {
            joints: joints.clone(),
            forward: level.normalize(),
        })
    }

    /// `model` turned about the vertical so that its side faces the viewer, its head toward
    /// the picture's right, or its left where the picture's `joints` put the neck left of the
    /// hips.
    pub fn side_on(&self, model: &TemplateModel, joints: Option<&BodyPoints>) -> TemplateModel {
        let head_left = joints
            .and_then(|j| Some(j.get(&BodyJoint::Neck)?.x < j.get(&BodyJoint::Hips)?.x))
            .unwrap_or(false);
        // A turn about the vertical by θ takes a direction at angle atan2(x, z) to that plus θ.
        let toward = if head_left { -FRAC_PI_2 } else { FRAC_PI_2 };
        let now = self.forward.x.atan2(self.forward.z);
        turned(model, Quat::from_rotation_y(toward - now))
    }
}

/// `model` turned rigidly by `rotation` about its origin, its skeleton with it.
fn turned(model: &TemplateModel, rotation: Quat) -> TemplateModel {
    let mut turned = model.clone();
    for p in &mut turned.mesh.positions {
        *p = rotation * *p;
    }
    if let Some(skeleton) = turned.skeleton.as_mut() {
        let turn = Mat4::from_quat(rotation);
        for joint in &mut skeleton.joints {
            joint.rest = turn * joint.rest;
        }
    }
    turned
}

/// How many legs a picture's `joints` stand on, four or two: a template is posed only to
/// joints that stand as it does.
pub fn legs_drawn(joints: &BodyPoints) -> u8 {
    let at = |joint: BodyJoint| joints.get(&joint).copied();
    let Some(hips_to_neck) = at(BodyJoint::Neck)
        .zip(at(BodyJoint::Hips))
        .map(|(n, h)| n - h)
    else {
        return 2;
    };
    // Picture pixels run down: a height is the negative of y.
    let height = |joint| Some(-at(joint)?.y);
    legs(stands_on_four(height, hips_to_neck.x.abs(), hips_to_neck.y))
}

/// How many legs a body stands on, by whether it stands on four.
pub(super) fn legs(on_four: bool) -> u8 {
    if on_four { 4 } else { 2 }
}

/// Whether a figure whose joints are at `height` (up, any unit) stands on four: its hands
/// as low as its feet, and its spine, `along` the ground and `up` from the hips to the neck,
/// lying more than it stands.
fn stands_on_four(height: impl Fn(BodyJoint) -> Option<f32>, along: f32, up: f32) -> bool {
    let both = |joint: fn(Side) -> BodyJoint| -> Option<f32> {
        Some((height(joint(Side::Left))? + height(joint(Side::Right))?) * 0.5)
    };
    let (Some(hands), Some(feet), Some(hips)) = (
        both(BodyJoint::Hand),
        both(BodyJoint::Foot),
        both(BodyJoint::UpperLeg),
    ) else {
        return false;
    };
    let leg = hips - feet;
    leg > 0.0 && (hands - feet).abs() < HANDS_ON_THE_GROUND * leg && along > up.abs()
}
