//! Pose adjustment (§3): before anything else is fitted, the template's limbs and spine are
//! turned in the view plane so that its projected bones point along the picture's (arms
//! raised, legs apart), and the mesh follows by linear blend skinning. The fit then only has
//! to change shape, not pose, which is what the scale-free skin fit is good at.
//!
//! Each turned bone gets an absolute rotation about the view axis (template +Z); a joint that
//! is not turned keeps its parent's, so a hand goes with its forearm.

use super::annotation::BodyPoints;
use super::body::humanoid::{BodyJoint, Humanoid, Side};
use super::template::TemplateModel;
use bevy::math::{Mat4, Quat, Vec2, Vec3};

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

/// The template re-posed so that its bones point as `targets` (picture pixels) do. Bones
/// whose ends are not both in `targets`, or that are too short in the view to have a
/// direction, stay as they are. The spine turns from the hips to the neck.
pub fn adjust_pose(
    model: &TemplateModel,
    humanoid: &Humanoid,
    targets: &BodyPoints,
) -> TemplateModel {
    let (Some(skeleton), Some(skin)) = (&model.skeleton, &model.skin) else {
        return model.clone();
    };
    let rest = skeleton.rest_positions();
    let n = rest.len();
    let mut turn: Vec<Option<f32>> = vec![None; n];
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

    // Joints in an order where each parent comes before its children.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&j| skeleton.depth(j));
    let mut rotation = vec![Quat::IDENTITY; n];
    let mut placed = rest.clone();
    for &j in &order {
        let parent = skeleton.joints[j].parent;
        if let Some(p) = parent {
            placed[j] = placed[p] + rotation[p] * (rest[j] - rest[p]);
        }
        rotation[j] = match (turn[j], parent) {
            (Some(angle), _) => Quat::from_rotation_z(angle),
            (None, Some(p)) => rotation[p],
            (None, None) => Quat::IDENTITY,
        };
    }
    // Each joint's move from rest to pose, as one skinning matrix.
    let moves: Vec<Mat4> = (0..n)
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
