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
//!
//! A four-legged body's legs are aimed instead ([`LimbPose::Aimed`]): each limb bone turned
//! to point from where its joint is at the picture's next joint, the picture laid over the
//! template by the scale and shift that best match all their joints. A drawing's near and
//! far legs hang side by side from one body, where the template's, seen from the side,
//! hang from the same place: pointed the same way they would overlap, and the fit would
//! take two drawn legs for one.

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

/// How the limbs' bones follow the picture's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimbPose {
    /// Each bone parallel to the picture's (§3): a humanoid's.
    Parallel,
    /// Each bone aimed at the picture's next joint: a four-legged body's.
    Aimed,
}

/// The spine's bone, where it is turned: at its lowest joint, unless that joint is the hips
/// themselves (the legs hang from it and would turn with it).
fn spine_bone(humanoid: &Humanoid) -> Option<(BodyJoint, BodyJoint)> {
    (humanoid.get(BodyJoint::Spine) != humanoid.get(BodyJoint::Hips))
        .then_some((BodyJoint::Spine, BodyJoint::Neck))
}

/// The limbs' bones: the joint that turns, and the joint its bone points to.
fn limb_bones() -> impl Iterator<Item = (BodyJoint, BodyJoint)> {
    Side::BOTH.into_iter().flat_map(|side| {
        BodyJoint::limbs(side)
            .into_iter()
            .flat_map(|[root, middle, end]| [(root, middle), (middle, end)])
    })
}

/// Picture direction (y down) to template direction (y up).
fn template_direction(picture: Vec2) -> Vec2 {
    Vec2::new(picture.x, -picture.y)
}

/// The template re-posed so that its bones point as `targets` (picture pixels) do, its
/// limbs' bones parallel to the picture's or aimed at its joints as `limbs` says, then
/// turned by `turns`. Bones whose ends are not both in `targets`, or that are too short in
/// the view to have a direction, stay as they are. The spine turns from the hips to the
/// neck.
pub fn adjust_pose(
    model: &TemplateModel,
    humanoid: &Humanoid,
    targets: Option<&BodyPoints>,
    turns: &PoseTurns,
    limbs: LimbPose,
) -> TemplateModel {
    let (Some(skeleton), Some(skin)) = (&model.skeleton, &model.skin) else {
        return model.clone();
    };
    let rest = skeleton.rest_positions();
    let n = rest.len();
    let (turn, aim) = match targets {
        Some(targets) => match limbs {
            LimbPose::Parallel => (picture_turns(humanoid, &rest, targets, true), vec![None; n]),
            LimbPose::Aimed => (
                picture_turns(humanoid, &rest, targets, false),
                aims(humanoid, &rest, targets),
            ),
        },
        None => (vec![None; n], vec![None; n]),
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
        let aimed = aim[j].and_then(|(end, at)| {
            let now = (rest[end] - rest[j]).truncate();
            let wanted = at - placed[j].truncate();
            (now.length() >= 1e-4 && wanted.length() >= 1e-4).then(|| now.angle_to(wanted))
        });
        from_picture[j] = match (turn[j].or(aimed), parent) {
            (Some(angle), _) => Quat::from_rotation_z(angle),
            (None, Some(p)) => from_picture[p],
            (None, None) => Quat::IDENTITY,
        };
        hand[j] = by_hand[j] + parent.map_or(0.0, |p| hand[p]);
        rotation[j] = Quat::from_rotation_z(hand[j]) * from_picture[j];
    }
    skin_to(model, skin, &rest, &placed, &rotation)
}

/// Each joint's absolute turn about the view axis that points its bone as `targets` do
/// (the spine's, and the limbs' too where `with_limbs`); `None` for the joints not turned.
fn picture_turns(
    humanoid: &Humanoid,
    rest: &[Vec3],
    targets: &BodyPoints,
    with_limbs: bool,
) -> Vec<Option<f32>> {
    let mut turn: Vec<Option<f32>> = vec![None; rest.len()];
    let limbs = limb_bones().filter(|_| with_limbs);
    for (from, to) in spine_bone(humanoid).into_iter().chain(limbs) {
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

/// For each limb joint that turns, the joint its bone points to and where that joint is in
/// the picture, laid over the template's view plane by the scale and shift that best match
/// all the joints `targets` and the template share (least squares).
fn aims(humanoid: &Humanoid, rest: &[Vec3], targets: &BodyPoints) -> Vec<Option<(usize, Vec2)>> {
    let mut aim = vec![None; rest.len()];
    let shared: Vec<(Vec2, Vec2)> = targets
        .iter()
        .filter_map(|(&joint, &p)| {
            Some((template_direction(p), rest[humanoid.get(joint)?].truncate()))
        })
        .collect();
    if shared.len() < 2 {
        return aim;
    }
    let count = shared.len() as f32;
    let picture_mean = shared.iter().map(|(q, _)| *q).sum::<Vec2>() / count;
    let template_mean = shared.iter().map(|(_, r)| *r).sum::<Vec2>() / count;
    let (mut across, mut spread) = (0.0, 0.0);
    for (q, r) in &shared {
        across += (*q - picture_mean).dot(*r - template_mean);
        spread += (*q - picture_mean).length_squared();
    }
    if spread <= 0.0 {
        return aim;
    }
    let scale = across / spread;
    let laid_over = |p: Vec2| template_mean + (template_direction(p) - picture_mean) * scale;
    for (from, to) in limb_bones() {
        if let (Some(a), Some(b), Some(&at)) =
            (humanoid.get(from), humanoid.get(to), targets.get(&to))
        {
            aim[a] = Some((b, laid_over(at)));
        }
    }
    aim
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
