//! Body parts read from a skeleton's shape, for skeletons whose joint names say nothing
//! (`joint1`, `Bone.004`): the hips are the joint two legs hang from with the spine above
//! it, the chest the joint up the spine where the arms and neck part, and along each limb
//! the two long bones (upper arm and forearm, thigh and shin) are the two consecutive bones
//! longest together; left from right by which side of the body they lie on (+X is the
//! character's left). Joints at their parent's place (zero-length helpers,
//! as CMU's `LHipJoint`) are passed over.

use super::{BodyJoint, Side};
use crate::core::template::Skeleton;
use bevy::math::Vec3;
use std::collections::HashMap;

/// A limb's chain longer than this fraction of the body's height is no helper.
const SIGNIFICANT: f32 = 0.01;

/// How far (fraction of the height) a leg must reach below the hips and the spine above.
const REACH: f32 = 0.25;

struct Shape<'a> {
    skeleton: &'a Skeleton,
    positions: Vec<Vec3>,
    children: Vec<Vec<usize>>,
    /// The lowest and highest point of each joint's subtree.
    span: Vec<(f32, f32)>,
    height: f32,
}

impl<'a> Shape<'a> {
    fn new(skeleton: &'a Skeleton) -> Self {
        let positions = skeleton.rest_positions();
        let n = positions.len();
        let mut children = vec![Vec::new(); n];
        for (j, joint) in skeleton.joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                children[p].push(j);
            }
        }
        let mut span: Vec<(f32, f32)> = positions.iter().map(|p| (p.y, p.y)).collect();
        // Parents come before children in a skin's joint order, but not always: settle by
        // depth, deepest first.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&j| std::cmp::Reverse(skeleton.depth(j)));
        for &j in &order {
            if let Some(p) = skeleton.joints[j].parent {
                span[p] = (span[p].0.min(span[j].0), span[p].1.max(span[j].1));
            }
        }
        let (lo, hi) = positions
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.y), hi.max(p.y))
            });
        Shape {
            skeleton,
            positions,
            children,
            span,
            height: (hi - lo).max(f32::MIN_POSITIVE),
        }
    }

    /// The chain from `start` on, each step to the child whose subtree reaches farthest by
    /// `reach`, ending at a joint that branches into `stop_at` or more.
    fn chain(&self, start: usize, reach: impl Fn(usize) -> f32, stop_at: usize) -> Vec<usize> {
        let mut chain = vec![start];
        let mut j = start;
        while self.children[j].len() < stop_at
            && let Some(&next) = self.children[j]
                .iter()
                .max_by(|&&a, &&b| reach(a).total_cmp(&reach(b)))
        {
            chain.push(next);
            j = next;
        }
        // A joint at its parent's place (a zero-length helper) says nothing of the limb.
        chain.retain(|&j| {
            let parent = self.skeleton.joints[j].parent.unwrap_or(j);
            self.positions[j].distance(self.positions[parent]) > SIGNIFICANT * self.height
        });
        chain
    }

    /// Where along a limb's chain its two long bones are (upper arm and forearm, thigh and
    /// shin): the first of the two consecutive bones longest together. A clavicle before
    /// them, a wrist or toe after them, are short.
    fn longest_pair(&self, chain: &[usize]) -> Option<usize> {
        let bone = |k: usize| self.positions[chain[k]].distance(self.positions[chain[k + 1]]);
        (0..chain.len().saturating_sub(2))
            .max_by(|&a, &b| (bone(a) + bone(a + 1)).total_cmp(&(bone(b) + bone(b + 1))))
    }

    /// The mean sideways place of a subtree (+X is the character's left).
    fn side_of(&self, j: usize) -> f32 {
        let mut sum = 0.0;
        let mut count = 0.0;
        let mut stack = vec![j];
        while let Some(k) = stack.pop() {
            sum += self.positions[k].x;
            count += 1.0;
            stack.extend(&self.children[k]);
        }
        sum / count
    }

    /// The left and right of two subtrees.
    fn sides(&self, a: usize, b: usize) -> [(Side, usize); 2] {
        if self.side_of(a) >= self.side_of(b) {
            [(Side::Left, a), (Side::Right, b)]
        } else {
            [(Side::Left, b), (Side::Right, a)]
        }
    }
}

/// What the shape of `skeleton` says of its body parts; empty where it is not a humanoid's.
pub(super) fn parts_by_shape(skeleton: &Skeleton) -> HashMap<BodyJoint, usize> {
    let shape = Shape::new(skeleton);
    let mut parts = HashMap::new();
    let reach = REACH * shape.height;
    // The hips: two children reaching well below, one well above.
    let hips = (0..skeleton.joints.len()).find_map(|j| {
        let y = shape.positions[j].y;
        let mut down: Vec<usize> = shape.children[j]
            .iter()
            .copied()
            .filter(|&c| shape.span[c].0 < y - reach)
            .collect();
        let up = shape.children[j]
            .iter()
            .copied()
            .filter(|c| !down.contains(c))
            .max_by(|&a, &b| shape.span[a].1.total_cmp(&shape.span[b].1))
            .filter(|&c| shape.span[c].1 > y + reach)?;
        down.sort_by(|&a, &b| shape.span[a].0.total_cmp(&shape.span[b].0));
        (down.len() >= 2).then(|| (j, [down[0], down[1]], up))
    });
    let Some((hips, [leg_a, leg_b], spine_start)) = hips else {
        return parts;
    };
    parts.insert(BodyJoint::Hips, hips);
    for (side, start) in shape.sides(leg_a, leg_b) {
        let chain = shape.chain(start, |c| -shape.span[c].0, 2);
        if let Some(k) = shape.longest_pair(&chain) {
            parts.insert(BodyJoint::UpperLeg(side), chain[k]);
            parts.insert(BodyJoint::LowerLeg(side), chain[k + 1]);
            parts.insert(BodyJoint::Foot(side), chain[k + 2]);
            if let Some(&toes) = chain.get(k + 3) {
                parts.insert(BodyJoint::Toes(side), toes);
            }
        }
    }
    // Up the spine to where it branches three ways (two arms and the neck).
    let spine = shape.chain(spine_start, |c| shape.span[c].1, 3);
    let (Some(&first), Some(&chest)) = (spine.first(), spine.last()) else {
        return parts;
    };
    parts.insert(BodyJoint::Spine, first);
    parts.insert(BodyJoint::Chest, chest);
    let mut branches = shape.children[chest].clone();
    branches.sort_by(|&a, &b| shape.span[b].1.total_cmp(&shape.span[a].1));
    let [neck_start, arms @ ..] = branches.as_slice() else {
        return parts;
    };
    let neck = shape.chain(*neck_start, |c| shape.span[c].1, 2);
    if let (Some(&first), Some(&last)) = (neck.first(), neck.last()) {
        parts.insert(BodyJoint::Neck, first);
        parts.insert(BodyJoint::Head, last);
    }
    // The arms: the two branches reaching farthest sideways.
    let sideways = |j: usize| (shape.side_of(j) - shape.positions[chest].x).abs();
    let mut arms = arms.to_vec();
    arms.sort_by(|&a, &b| sideways(b).total_cmp(&sideways(a)));
    if let [a, b, ..] = arms[..] {
        for (side, start) in shape.sides(a, b) {
            let out = |c: usize| (shape.side_of(c) - shape.positions[chest].x).abs();
            // Up to where the chain branches into fingers.
            let chain = shape.chain(start, out, 2);
            if let Some(k) = shape.longest_pair(&chain) {
                if k > 0 {
                    parts.insert(BodyJoint::Clavicle(side), chain[k - 1]);
                }
                parts.insert(BodyJoint::UpperArm(side), chain[k]);
                parts.insert(BodyJoint::LowerArm(side), chain[k + 1]);
                parts.insert(BodyJoint::Hand(side), chain[k + 2]);
            }
        }
    }
    parts
}
