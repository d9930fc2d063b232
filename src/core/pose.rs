//! Pose adjustment (§3): before anything else is fitted, the template's limbs and spine are
//! turned in the view plane so that its projected bones point along the picture's (arms
//! raised, legs apart), and the mesh follows by linear blend skinning. The fit then only has
//! to change shape, not pose, which is what the scale-free skin fit is good at.
//!
//! Each turned bone gets an absolute rotation about the view axis (template +Z); a joint that
//! is not turned keeps its parent's, so a hand goes with its forearm.
//!
//! A person can turn the joints too ([`PoseTurns`], the editor's pose adjustment): those
//! turns are added after the picture's, and everything that hangs from a turned joint
//! turns with it.

use super::annotation::BodyPoints;
use super::body::humanoid::{BodyJoint, Humanoid, Side};
use super::template::{SkinWeights, TemplateModel};
use bevy::math::{Mat4, Quat, Vec2, Vec3};
use bevy::reflect::{Reflect, std_traits::ReflectDefault};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Turns of the template's joints given by hand, in degrees about the view axis,
/// counter-clockwise as the picture shows them: each joint's bone, and all that hangs from
/// it, turned by so much after the pose the picture's joints give (or the rest pose). Joints
/// the template's body does not have are passed over.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Reflect)]
#[reflect(opaque)]
#[reflect(Debug, Default, PartialEq)]
#[serde(transparent)]
pub struct PoseTurns(pub BTreeMap<BodyJoint, f32>);

impl PoseTurns {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `joint`'s turn (degrees): none is 0.
    pub fn get(&self, joint: BodyJoint) -> f32 {
        self.0.get(&joint).copied().unwrap_or(0.0)
    }

    /// These turns with `joint`'s set to `degrees` (taken away where it is 0).
    pub fn with(&self, joint: BodyJoint, degrees: f32) -> PoseTurns {
        let mut turns = self.clone();
        if degrees == 0.0 {
            turns.0.remove(&joint);
        } else {
            turns.0.insert(joint, degrees);
        }
        turns
    }
}

/// The bones that are turned: the joint that turns, and the joint its bone points to.
fn turned_bones(humanoid: &Humanoid) -> Vec<(BodyJoint, BodyJoint)> {
    let mut bones = Vec::new();
    // The spine turns at its lowest joint, unless that joint is the hips themselves (the legs
    // hang from it and would turn with it).
    if humanoid.get(BodyJoint::Spine) != humanoid.get(BodyJoint::Hips) {
        bones.push((BodyJoint::Spine, BodyJoint::Neck));
    }
    for side in Side::BOTH {
        bones.extend([
            (BodyJoint::UpperArm(side), BodyJoint::LowerArm(side)),
            (BodyJoint::LowerArm(side), BodyJoint::Hand(side)),
            (BodyJoint::UpperLeg(side), BodyJoint::LowerLeg(side)),
            (BodyJoint::LowerLeg(side), BodyJoint::Foot(side)),
        ]);
    }
    bones
}

/// Picture direction (y down) to template direction (y up).
fn template_direction(picture: Vec2) -> Vec2 {
    Vec2::new(picture.x, -picture.y)
}

/// The template re-posed so that its bones point as `targets` (picture pixels) do, then
/// turned by `turns`. Bones whose ends are not both in `targets`, or that are too short in
/// the view to have a direction, stay as they are. The spine turns from the hips to the
/// neck.
pub fn adjust_pose(
    model: &TemplateModel,
    humanoid: &Humanoid,
    targets: Option<&BodyPoints>,
    turns: &PoseTurns,
) -> TemplateModel {
    let (Some(skeleton), Some(skin)) = (&model.skeleton, &model.skin) else {
        return model.clone();
    };
    let rest = skeleton.rest_positions();
    let n = rest.len();
    let turn = match targets {
        Some(targets) => picture_turns(humanoid, &rest, targets),
        None => vec![None; n],
    };
    let mut by_hand = vec![0.0; n];
    for (&joint, &degrees) in &turns.0 {
        if let Some(j) = humanoid.get(joint) {
            by_hand[j] += degrees.to_radians();
        }
    }

    // Joints in an order where each parent comes before its children.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&j| skeleton.depth(j));
    // The picture's rotation of each joint, and the turns by hand above it and at it.
    let mut from_picture = vec![Quat::IDENTITY; n];
    let mut hand = vec![0.0f32; n];
    let mut rotation = vec![Quat::IDENTITY; n];
    let mut placed = rest.clone();
    for &j in &order {
        let parent = skeleton.joints[j].parent;
        if let Some(p) = parent {
            placed[j] = placed[p] + rotation[p] * (rest[j] - rest[p]);
        }
        from_picture[j] = match (turn[j], parent) {
            (Some(angle), _) => Quat::from_rotation_z(angle),
            (None, Some(p)) => from_picture[p],
            (None, None) => Quat::IDENTITY,
        };
        hand[j] = by_hand[j] + parent.map_or(0.0, |p| hand[p]);
        rotation[j] = Quat::from_rotation_z(hand[j]) * from_picture[j];
    }
    skin_to(model, skin, &rest, &placed, &rotation)
}

/// Each joint's absolute turn about the view axis that points its bone as `targets` do;
/// `None` for the joints not turned.
fn picture_turns(humanoid: &Humanoid, rest: &[Vec3], targets: &BodyPoints) -> Vec<Option<f32>> {
    let mut turn: Vec<Option<f32>> = vec![None; rest.len()];
    for (from, to) in turned_bones(humanoid) {
        let (Some(a), Some(b)) = (humanoid.get(from), humanoid.get(to)) else {
            continue;
        };
        // The spine's picture direction runs from the hips, wherever its first joint is.
        let picture_from = if from == BodyJoint::Spine {
            BodyJoint::Hips
        } else {
            from
        };
        let (Some(&pa), Some(&pb)) = (targets.get(&picture_from), targets.get(&to)) else {
            continue;
        };
        let wanted = template_direction(pb - pa);
        let (start, end) = if from == BodyJoint::Spine {
            (rest[humanoid.joint(BodyJoint::Hips)], rest[b])
        } else {
            (rest[a], rest[b])
        };
        let now = (end - start).truncate();
        if now.length() < 1e-4 || wanted.length() < 1e-3 {
            continue;
        }
        turn[a] = Some(now.angle_to(wanted));
    }
    turn
}

/// `model` with each joint moved from `rest` to `placed`, turned by `rotation`, and its mesh
/// following by linear blend skinning.
fn skin_to(
    model: &TemplateModel,
    skin: &SkinWeights,
    rest: &[Vec3],
    placed: &[Vec3],
    rotation: &[Quat],
) -> TemplateModel {
    // Each joint's move from rest to pose, as one skinning matrix.
    let moves: Vec<Mat4> = (0..rest.len())
        .map(|j| {
            Mat4::from_translation(placed[j])
                * Mat4::from_quat(rotation[j])
                * Mat4::from_translation(-rest[j])
        })
        .collect();

    let mut posed = model.clone();
    for (v, p) in posed.mesh.positions.iter_mut().enumerate() {
        let mut moved = Vec3::ZERO;
        for (&j, &w) in skin.joints[v].iter().zip(&skin.weights[v]) {
            if w > 0.0 {
                moved += moves[j as usize].transform_point3(*p) * w;
            }
        }
        *p = moved;
    }
    let posed_skeleton = posed.skeleton.as_mut().expect("cloned from a skeleton");
    for (joint, m) in posed_skeleton.joints.iter_mut().zip(&moves) {
        joint.rest = *m * joint.rest;
    }
    posed
}
