//! A four-legged figure seen from its side (a pig, a dog, a horse): its four lowest ends are
//! its feet, and of its other ends the one whose branch is thickest near its end is its head
//! (a tail, an ear or a horn is thin where it ends; a head is round). The two feet on the
//! head's side are the front legs.
//!
//! The joints are named as a four-legged annotation names them
//! ([`crate::core::annotation`]): the front legs as a humanoid's arms. Of each pair the leg
//! ahead is the near one, the figure's right where it faces the picture's right (its left
//! where it faces left), as AnimatedDrawings annotates its pig. Each leg's joints are placed
//! as a figure's legs are (`limbs::place_limb`: its root where it leaves the body, its knee
//! where it is drawn bent or else by the template's proportions, its foot at its end); the
//! hips and the chest are the middles of the back and the front legs' roots, and the neck
//! the middle of the head.

use super::grid::Grid;
use super::limbs::{LimbPath, PlacedJoints, head_middle, place_limb};
use super::medial::{MedialTree, Tip};
use super::{LimbProportions, StickFigureError};
use crate::core::body::humanoid::{BodyJoint, Side};

/// How far from its end a branch's thickness is read, as a fraction of the figure's size:
/// about a head's width.
const END_REACH: f32 = 0.15;

/// The joints of the four-legged figure whose medial tree is `tree`, its legs bent where
/// `proportions` say (the front legs as the arms).
pub(super) fn place(
    grid: &Grid,
    tree: &MedialTree,
    tips: &[Tip],
    proportions: LimbProportions,
    significance: f32,
) -> Result<PlacedJoints, StickFigureError> {
    let size = grid.size();
    let position = |node: usize| grid.position(tree.cell[node]);
    let mut by_height: Vec<Tip> = tips.to_vec();
    // Lowest first (the picture's y runs down).
    by_height.sort_by(|a, b| position(b.node).y.total_cmp(&position(a.node).y));
    if by_height.len() < 5 {
        return Err(StickFigureError::TooFewEndsOnFour {
            found: by_height.len(),
        });
    }
    let (feet, others) = by_height.split_at(4);
    let thickness_near_end = |tip: &Tip| {
        let path = tree.path(tip.node, feet[0].node);
        let mut arc = 0.0;
        let mut thickest = 0.0f32;
        for pair in path.windows(2) {
            thickest = thickest.max(tree.radius[pair[0]]);
            arc += tree.step(pair[0], pair[1]);
            if arc > END_REACH * size {
                break;
            }
        }
        thickest
    };
    let head = *others
        .iter()
        .max_by(|a, b| thickness_near_end(a).total_cmp(&thickness_near_end(b)))
        .expect("five ends or more");
    let mut feet = feet.to_vec();
    feet.sort_by(|a, b| position(a.node).x.total_cmp(&position(b.node).x));
    let feet_middle = feet.iter().map(|t| position(t.node).x).sum::<f32>() / 4.0;
    let facing_right = position(head.node).x > feet_middle;
    // Front to back along the body: the two on the head's side are the front legs, and of
    // each pair the one ahead is the near one.
    if facing_right {
        feet.reverse();
    }
    let near = if facing_right {
        Side::Right
    } else {
        Side::Left
    };
    let legs = [
        (BodyJoint::limbs(near)[0], feet[0], proportions.arm),
        (BodyJoint::limbs(near.other())[0], feet[1], proportions.arm),
        (BodyJoint::limbs(near)[1], feet[2], proportions.leg),
        (BodyJoint::limbs(near.other())[1], feet[3], proportions.leg),
    ];
    let front_meet = tree.meeting(feet[0].node, feet[1].node, head.node);
    let back_meet = tree.meeting(feet[2].node, feet[3].node, head.node);

    let sure_of = |tip: &Tip| (tip.protrusion / (3.0 * significance)).min(1.0);
    let mut joints = PlacedJoints::new();
    for (index, (limb_joints, tip, upper)) in legs.into_iter().enumerate() {
        let path = LimbPath {
            meets: if index < 2 { front_meet } else { back_meet },
            tip: tip.node,
            upper,
            by_thickening: true,
        };
        place_limb(grid, tree, path, limb_joints, sure_of(&tip), &mut joints);
    }
    let middle = |limb: usize| {
        let root = |side: Side| joints[&BodyJoint::limbs(side)[limb][0]].0;
        (root(Side::Left) + root(Side::Right)) / 2.0
    };
    let (hips, chest) = (middle(1), middle(0));
    let spine = tree.path(back_meet, head.node);
    let from_chest = spine
        .iter()
        .position(|&n| n == front_meet)
        .unwrap_or(spine.len() / 2);
    let neck = head_middle(tree, &spine[from_chest..]);
    let sure = sure_of(&head);
    joints.insert(BodyJoint::Hips, (hips, sure));
    joints.insert(BodyJoint::Chest, (chest, sure));
    joints.insert(BodyJoint::Neck, (position(neck), sure));
    Ok(joints)
}
