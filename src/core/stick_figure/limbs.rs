//! Which end of the medial tree is the head, which the hands and the feet, and where the
//! joints lie along the tree between them.
//!
//! Round a figure's outline its ends come in one order whatever its pose: head, a hand, the
//! feet of both legs, the other hand. Of the tree's ends, the five that stick out most and
//! fit that order with the feet below are taken; the sides follow from the feet (a figure
//! seen from the front has its right foot on the picture's left, as AnimatedDrawings
//! annotates). The joints between are placed by the tree: the hips where the legs' paths
//! meet, the chest where the arms' paths meet the spine, the neck at the middle of the head
//! beyond the narrowest point of the spine above the chest (where AnimatedDrawings puts its
//! `neck`), shoulders and hip joints where each limb leaves the body, and elbows and knees
//! where a limb is drawn bent, or else by the template's proportions along it.

use super::grid::Grid;
use super::medial::{MedialTree, Tip};
use super::{LimbProportions, StickFigureError};
use crate::core::body::humanoid::{BodyJoint, Side};
use bevy::math::Vec2;
use std::collections::BTreeMap;

/// At most this many of the ends that stick out most are tried as head, hands and feet.
const CANDIDATES: usize = 9;

/// A limb leaves the body this fraction of the body's half width from where its path meets
/// the rest: the joint's ball lies inside the body's outline.
const LEAVING: f32 = 0.8;

/// A limb whose middle lies this fraction of its length off the line from its root to its
/// end is drawn bent, there.
const BENT: f32 = 0.15;

/// How sure a middle joint placed by the template's proportions is, a straight limb showing
/// nothing of where it bends; and a limb's root, placed where it leaves the body.
const UNSEEN: f32 = 0.6;
const LEAVING_SEEN: f32 = 0.8;

/// Legs whose paths from where they meet are shorter than this fraction of the spine above
/// them are feet parting at the bottom of legs drawn as one.
const SHORT_LEGS: f32 = 0.4;

/// A limb whose half width grows past this many times its own has reached the body.
const THICKENING: f32 = 1.4;

/// The five ends found, as tree nodes.
pub(super) struct Ends {
    head: Tip,
    /// Right, then left.
    hands: [Tip; 2],
    /// Right, then left: the same end twice where the legs are drawn as one.
    feet: [Tip; 2],
    /// How much better this reading of the ends is than the next best (score units, a
    /// fraction of the figure's size): how sure it is which end is which.
    margin: f32,
}

/// A joint on the grid (cells) and how sure of it the estimate is, 0 to 1.
pub(super) type PlacedJoints = BTreeMap<BodyJoint, (Vec2, f32)>;

/// The head, hands and feet among the tree's `tips`, for a figure `size` cells across.
pub(super) fn classify(
    grid: &Grid,
    tree: &MedialTree,
    mut tips: Vec<Tip>,
    size: f32,
) -> Result<Ends, StickFigureError> {
    if tips.len() < 4 {
        return Err(StickFigureError::TooFewEnds { found: tips.len() });
    }
    tips.sort_by(|a, b| b.protrusion.total_cmp(&a.protrusion));
    tips.truncate(CANDIDATES);
    let position = |tip: &Tip| grid.position(tree.cell[tip.node]);
    let inside: Vec<usize> = (0..grid.inside.len()).filter(|&c| grid.inside[c]).collect();
    let centre = inside.iter().map(|&c| grid.position(c)).sum::<Vec2>() / inside.len() as f32;
    let angle = |tip: &Tip| {
        let d = position(tip) - centre;
        d.y.atan2(d.x)
    };
    // Each end sticks out; the head is above the feet, no hand below them, and the feet
    // are about level (which a hand or a tuft of hair taken for a foot is not).
    let score = |round: [&Tip; 5]| {
        let [head, hand_a, foot_a, foot_b, hand_b] = round;
        let y = |tip: &Tip| position(tip).y / size;
        // Legs drawn together count their one end once.
        let sticking_out: f32 = round
            .iter()
            .enumerate()
            .filter(|&(i, t)| i != 3 || t.node != foot_a.node)
            .map(|(_, t)| (t.protrusion / size).min(0.3))
            .sum();
        let lowest_foot = y(foot_a).min(y(foot_b));
        let hands_below_feet =
            (y(hand_a) - lowest_foot).max(0.0) + (y(hand_b) - lowest_foot).max(0.0);
        let head_above_feet = (y(foot_a) + y(foot_b)) / 2.0 - y(head);
        let feet_unlevel = (y(foot_a) - y(foot_b)).abs();
        sticking_out + 0.5 * head_above_feet - 2.0 * hands_below_feet - feet_unlevel
    };
    // Five ends read as two feet apart, four as legs drawn together, their one end both feet.
    let mut readings: Vec<(f32, [Tip; 5])> = Vec::new();
    for ends in (4..=tips.len().min(5)).rev() {
        for chosen in combinations(tips.len(), ends) {
            let mut round: Vec<Tip> = chosen.iter().map(|&i| tips[i]).collect();
            round.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
            for start in 0..ends {
                let at = |i: usize| round[(start + i) % ends];
                let turned: [Tip; 5] = if ends == 5 {
                    std::array::from_fn(at)
                } else {
                    [at(0), at(1), at(2), at(2), at(3)]
                };
                readings.push((score(turned.each_ref()), turned));
            }
        }
    }
    readings.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (best, [head, hand_a, foot_a, foot_b, hand_b]) = readings[0];
    let margin = readings.get(1).map_or(1.0, |(next, _)| best - next);
    // The right foot is on the picture's left; the hand beside it round the outline is the
    // right hand. Legs drawn together have one end for both feet: then the right hand is
    // the one on the picture's left.
    let right_first = if foot_a.node == foot_b.node {
        position(&hand_a).x <= position(&hand_b).x
    } else {
        position(&foot_a).x <= position(&foot_b).x
    };
    let (feet, hands) = if right_first {
        ([foot_a, foot_b], [hand_a, hand_b])
    } else {
        ([foot_b, foot_a], [hand_b, hand_a])
    };
    Ok(Ends {
        head,
        hands,
        feet,
        margin,
    })
}

/// Every joint placed along the tree between the `ends`.
pub(super) fn place(
    grid: &Grid,
    tree: &MedialTree,
    ends: &Ends,
    proportions: LimbProportions,
    significance: f32,
) -> PlacedJoints {
    let position = |node: usize| grid.position(tree.cell[node]);
    let points_of = |nodes: &[usize]| -> Vec<Vec2> { nodes.iter().map(|&n| position(n)).collect() };
    let head = ends.head.node;
    let [right_foot, left_foot] = ends.feet.map(|t| t.node);
    let legs_meet = tree.meeting(right_foot, left_foot, head);
    let spine = tree.path(legs_meet, head);
    let on_spine = |hand: usize| {
        let arm = tree.path(hand, head);
        let meets = arm
            .iter()
            .position(|n| spine.contains(n))
            .expect("an arm's path reaches the head");
        (
            arm[meets],
            spine.iter().position(|&n| n == arm[meets]).unwrap(),
        )
    };
    let arms_meet = ends.hands.map(|hand| on_spine(hand.node));
    let chest = (arms_meet[0].1 + arms_meet[1].1) / 2;
    let neck = head_middle(tree, &spine[chest..]);

    let sure_of_ends = 1.0 - (-ends.margin / 0.05).exp();
    let sure_of = |tip: &Tip| sure_of_ends * (tip.protrusion / (3.0 * significance)).min(1.0);
    let mut joints = PlacedJoints::new();
    // Legs drawn as one show one end, or two feet that part only at its bottom: the legs'
    // paths are then short beside the spine above them.
    let leg_length = |foot: usize| polyline_length(&points_of(&tree.path(legs_meet, foot)));
    let above = polyline_length(&points_of(&spine[..=chest]));
    let legs_together = right_foot == left_foot
        || (leg_length(right_foot) + leg_length(left_foot)) / 2.0 < SHORT_LEGS * above;
    if legs_together {
        let column: Vec<usize> = spine[..=chest].iter().rev().copied().collect();
        let feet = (right_foot != left_foot).then(|| [right_foot, left_foot].map(position));
        legs_drawn_as_one(grid, tree, &column, feet, proportions.leg, &mut joints);
        for joint in Side::BOTH
            .into_iter()
            .flat_map(|side| BodyJoint::limbs(side)[1])
        {
            joints.get_mut(&joint).expect("placed").1 = sure_of(&ends.feet[0]) * UNSEEN;
        }
    }
    for (index, side) in [Side::Right, Side::Left].into_iter().enumerate() {
        // An arm leaves the side of a body already as wide as the arm's path shows, a leg
        // thickens into the body's bottom.
        let arm = (
            arms_meet[index].0,
            ends.hands[index],
            proportions.arm,
            false,
        );
        let leg = (legs_meet, ends.feet[index], proportions.leg, true);
        let limbs = std::iter::once(arm).chain((!legs_together).then_some(leg));
        for ((meets, tip, upper, by_thickening), limb_joints) in limbs.zip(BodyJoint::limbs(side)) {
            let path = LimbPath {
                meets,
                tip: tip.node,
                upper,
                by_thickening,
            };
            place_limb(grid, tree, path, limb_joints, sure_of(&tip), &mut joints);
        }
    }
    // AnimatedDrawings' hip and torso are the middles of the hip joints and of the
    // shoulders.
    let middle = |a: BodyJoint, b: BodyJoint| (joints[&a].0 + joints[&b].0) / 2.0;
    let hips = middle(
        BodyJoint::UpperLeg(Side::Right),
        BodyJoint::UpperLeg(Side::Left),
    );
    let chest = middle(
        BodyJoint::UpperArm(Side::Right),
        BodyJoint::UpperArm(Side::Left),
    );
    joints.insert(BodyJoint::Hips, (hips, sure_of_ends));
    joints.insert(BodyJoint::Chest, (chest, sure_of_ends));
    joints.insert(BodyJoint::Neck, (position(neck), sure_of_ends));
    joints
}

/// A limb's path along the medial tree, from the node where it `meets` the rest of the
/// body to its `tip`, and how its joints are placed along it: the middle one `upper` of the
/// way from its root where it is not drawn bent, the root where the limb leaves a body as
/// wide as the path shows where it meets the rest (an arm at a body's side) or, if
/// `by_thickening` (a leg into the body's bottom), where it thickens into the body, if that
/// is nearer its end: a blobby body thickens only deep inside, and how deep moves as the
/// drawing turns (char1 turned by 10° moved its mean joint error by 2% of its height).
pub(super) struct LimbPath {
    pub meets: usize,
    pub tip: usize,
    pub upper: f32,
    pub by_thickening: bool,
}

/// The root, middle and end joints (`limb_joints`) of the limb along `path`, each as sure
/// as the limb is (`sure`) and as it is seen.
pub(super) fn place_limb(
    grid: &Grid,
    tree: &MedialTree,
    path: LimbPath,
    [root, middle, end]: [BodyJoint; 3],
    sure: f32,
    joints: &mut PlacedJoints,
) {
    let position = |node: usize| grid.position(tree.cell[node]);
    let nodes = tree.path(path.meets, path.tip);
    let points: Vec<Vec2> = nodes.iter().map(|&n| position(n)).collect();
    let radii: Vec<f32> = nodes.iter().map(|&n| tree.radius[n]).collect();
    let leaves = leaving(&points, tree.radius[path.meets] * LEAVING);
    let leaves_body = path
        .by_thickening
        .then(|| thickening(&points, &radii))
        .flatten()
        .map_or(leaves, |thickens| thickens.max(leaves));
    let length = polyline_length(&points);
    let root_at = point_along(&points, leaves_body);
    let end_at = position(path.tip);
    let by_proportion = point_along(&points, leaves_body + (length - leaves_body) * path.upper);
    // A limb drawn bent shows its middle joint; a straight one is bent where the template
    // is, less surely.
    let (middle_at, seen) =
        bend(&points, leaves_body, root_at, end_at).map_or((by_proportion, UNSEEN), |at| (at, 1.0));
    joints.insert(root, (root_at, sure * LEAVING_SEEN));
    joints.insert(middle, (middle_at, sure * seen));
    joints.insert(end, (end_at, sure));
}

/// The joints of legs drawn as one, along `column` (the spine's nodes from the chest down to
/// the legs' end): the hips where the column thickens into the body, the knees by the
/// template's proportion `upper`, the feet at its end (or at the `feet` that part from it),
/// each side's half the column's half width to its side (the right on the picture's left,
/// the figure facing out of it).
fn legs_drawn_as_one(
    grid: &Grid,
    tree: &MedialTree,
    column: &[usize],
    feet: Option<[Vec2; 2]>,
    upper: f32,
    joints: &mut PlacedJoints,
) {
    let points: Vec<Vec2> = column
        .iter()
        .map(|&n| grid.position(tree.cell[n]))
        .collect();
    let radii: Vec<f32> = column.iter().map(|&n| tree.radius[n]).collect();
    let length = polyline_length(&points);
    let hips = thickening(&points, &radii).unwrap_or(length * 0.5);
    let end = *points.last().expect("a column has nodes");
    let down = (end - point_along(&points, hips))
        .try_normalize()
        .unwrap_or(Vec2::Y);
    // Toward the picture's left, for a column going down it.
    let right = Vec2::new(-down.y, down.x);
    let half_width = |arc: f32| {
        let nearest = (0..points.len())
            .min_by(|&a, &b| {
                let along = |i: usize| (polyline_length(&points[..=i]) - arc).abs();
                along(a).total_cmp(&along(b))
            })
            .expect("a column has nodes");
        radii[nearest] * 0.5
    };
    for (arc, joint) in [(hips, 0), (hips + (length - hips) * upper, 1), (length, 2)] {
        let at = point_along(&points, arc);
        let apart = right * half_width(arc);
        let [on_right, on_left] = match feet {
            Some(feet) if joint == 2 => feet,
            _ => [at + apart, at - apart],
        };
        joints.insert(BodyJoint::limbs(Side::Right)[1][joint], (on_right, 0.0));
        joints.insert(BodyJoint::limbs(Side::Left)[1][joint], (on_left, 0.0));
    }
}

/// The middle of the head on the spine's stretch from the chest to the head's end: the
/// thickest node beyond a narrower one (the neck's waist), the pair of them chosen for the
/// greatest rise in thickness, so that a thin tuft or pigtail beyond the head, whose end the
/// stretch may reach, is no head. The stretch's first fifth, still in the chest, is left
/// out.
pub(super) fn head_middle(tree: &MedialTree, stretch: &[usize]) -> usize {
    let radius = |i: usize| tree.radius[stretch[i]];
    let mut waist = f32::INFINITY;
    let (mut best, mut rise) = (stretch.len() - 1, f32::NEG_INFINITY);
    for i in stretch.len() / 5..stretch.len() {
        waist = waist.min(radius(i));
        if radius(i) - waist > rise {
            (best, rise) = (i, radius(i) - waist);
        }
    }
    stretch[best]
}

/// Where a limb thickens into the body: the arc from the path's start (inside the body) to
/// the last point, walking in from the limb's end, before the limb grows past
/// [`THICKENING`] times its own half width (the median over the middle of the limb, so that
/// a big hand does not count). `None` where it never does.
fn thickening(points: &[Vec2], radii: &[f32]) -> Option<f32> {
    let arcs: Vec<f32> = std::iter::once(0.0)
        .chain(points.windows(2).scan(0.0, |arc, pair| {
            *arc += pair[0].distance(pair[1]);
            Some(*arc)
        }))
        .collect();
    let length = *arcs.last()?;
    let mut middle: Vec<f32> = (0..points.len())
        .filter(|&i| (0.4..=0.8).contains(&(arcs[i] / length.max(f32::EPSILON))))
        .map(|i| radii[i])
        .collect();
    if middle.is_empty() {
        return None;
    }
    middle.sort_by(f32::total_cmp);
    let own = middle[middle.len() / 2];
    (0..points.len())
        .rev()
        .filter(|&i| arcs[i] <= length * 0.7)
        .find(|&i| radii[i] > THICKENING * own)
        .map(|i| arcs[i])
}

/// Where the limb along `points` (its root an arc `from` along them) bends, if it visibly
/// does: the point farthest from the straight line between its root and its end, where
/// that is at least [`BENT`] of the limb's length off it, and not at either end.
fn bend(points: &[Vec2], from: f32, root: Vec2, end: Vec2) -> Option<Vec2> {
    let chord = end - root;
    let length = chord.length();
    if length <= f32::EPSILON {
        return None;
    }
    let mut arc = 0.0;
    let mut farthest: Option<(f32, Vec2)> = None;
    for pair in points.windows(2) {
        arc += pair[0].distance(pair[1]);
        if arc <= from {
            continue;
        }
        let p = pair[1];
        let along = (p - root).dot(chord) / (length * length);
        let off = chord.perp_dot(p - root).abs() / length;
        if (0.3..=0.7).contains(&along) && farthest.is_none_or(|(best, _)| off > best) {
            farthest = Some((off, p));
        }
    }
    farthest
        .filter(|&(off, _)| off >= BENT * length)
        .map(|(_, at)| at)
}

/// The arc along `points` to the first that lies `distance` or farther from the first: where
/// a limb whose path starts inside the body leaves a body that wide.
fn leaving(points: &[Vec2], distance: f32) -> f32 {
    let mut arc = 0.0;
    for pair in points.windows(2) {
        if pair[0].distance(points[0]) >= distance {
            break;
        }
        arc += pair[0].distance(pair[1]);
    }
    arc.min(polyline_length(points) * 0.4)
}

fn polyline_length(points: &[Vec2]) -> f32 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The point an arc `distance` along `points` from the first.
fn point_along(points: &[Vec2], distance: f32) -> Vec2 {
    let mut left = distance.max(0.0);
    for pair in points.windows(2) {
        let step = pair[0].distance(pair[1]);
        if left <= step && step > 0.0 {
            return pair[0].lerp(pair[1], left / step);
        }
        left -= step;
    }
    *points.last().expect("a path has a node")
}

/// Every choice of `k` of `0..n`, in increasing order.
fn combinations(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut all = Vec::new();
    let mut chosen: Vec<usize> = (0..k).collect();
    loop {
        all.push(chosen.clone());
        let Some(i) = (0..k).rev().find(|&i| chosen[i] < n - k + i) else {
            return all;
        };
        chosen[i] += 1;
        for j in i + 1..k {
            chosen[j] = chosen[j - 1] + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_are_every_choice_once() {
        let all = combinations(6, 5);
        assert_eq!(all.len(), 6);
        assert_eq!(all[0], vec![0, 1, 2, 3, 4]);
        assert_eq!(all[5], vec![1, 2, 3, 4, 5]);
        assert_eq!(combinations(9, 5).len(), 126);
    }
}
