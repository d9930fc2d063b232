//! How deep each part of the fitted character is made: the depth scale of each bone, which
//! the thickness stage ([`super::thickness::adjust_thickness`]) applies to the depth of the
//! vertices about their bones.
//!
//! The paper's rule (§4.4) scales a bone's depth by how much wider the drawing is than the
//! template there. That is right for an arm or a leg, which is round whatever its width, and
//! wrong for what a drawing shows from another side: a foot drawn side-on, as children draw
//! shoes, is long across the picture, not deep, and becomes a ski; a head widened by its
//! hair becomes a long loaf. So by default ([`DepthRule::ByPart`]) the depth follows what
//! each part is:
//!
//! * a segment of an arm or a leg is round: as deep as the fit made it wide, in the
//!   template's own proportion of depth to width (bounded to [1/[`ROUND`], [`ROUND`]]);
//! * a hand is as deep as its arm makes it (the template's hand in proportion to its
//!   forearm), however wide it is drawn; a foot keeps the template's proportions at the
//!   character's size, at most [`FOOT`] times deeper however wide it is drawn;
//! * the trunk follows its fitted width as the paper's rule does, within [`TRUNK`] of the
//!   character's size (a chubby body is a rounder one); the head the lesser of its fitted
//!   width and height, within [`HEAD`] (a head drawn big is a big round head, but one
//!   widened by its hair or ears is not a deeper one);
//!
//! and a bone's scale differs from its parent's by at most [`NEIGHBOUR`]; along a bone with
//! one child the scale goes smoothly from the bone's own to its child's, so that no step
//! shows at a joint (where a bone branches, the skin weights blend the scales across it).
//! Where a part and its neighbour cannot both have their way (a thick leg ending in a foot
//! that may not be a ski), the limb gives: it may be flattened to [`LIMB_FLATTEST`] or
//! deepened to [`LIMB_DEEPEST`] of its width. The character's size is its fitted height
//! over the posed template's, in the fitting view.

use super::thickness::BoneSegment;
use crate::core::body::{Body, humanoid::BodyJoint};
use crate::core::template::{Skeleton, SkinWeights};
use bevy::math::{Vec2, Vec3};

/// How the fit makes the character's depth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DepthRule {
    /// By what each part is (see the module's documentation).
    #[default]
    ByPart,
    /// The paper's §4.4: each bone's depth scaled by its width in the picture over the
    /// template's (the weighted mean distance from the silhouette to the bone).
    WidthRatio,
}

impl DepthRule {
    pub const ALL: [DepthRule; 2] = [DepthRule::ByPart, DepthRule::WidthRatio];

    pub fn name(self) -> &'static str {
        match self {
            DepthRule::ByPart => "by-part",
            DepthRule::WidthRatio => "width-ratio",
        }
    }
}

/// What a bone's part is, for its depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PartKind {
    /// An upper or lower arm or leg.
    LimbSegment,
    /// A hand, with its fingers.
    Hand,
    /// A foot, with its toes.
    Foot,
    /// The neck and the head.
    Head,
    /// The trunk (hips, spine, chest, clavicles), and any joint of no recognised part.
    Trunk,
}

impl PartKind {
    /// Each joint's kind of part, from the body's parts (a finger is its hand's).
    pub fn of_joints(body: &Body, skeleton: &Skeleton) -> Vec<PartKind> {
        body.humanoid()
            .joint_parts(skeleton)
            .into_iter()
            .map(|part| match part {
                Some(
                    BodyJoint::UpperArm(_)
                    | BodyJoint::LowerArm(_)
                    | BodyJoint::UpperLeg(_)
                    | BodyJoint::LowerLeg(_),
                ) => PartKind::LimbSegment,
                Some(BodyJoint::Hand(_)) => PartKind::Hand,
                Some(BodyJoint::Foot(_) | BodyJoint::Toes(_)) => PartKind::Foot,
                Some(BodyJoint::Neck | BodyJoint::Head) => PartKind::Head,
                _ => PartKind::Trunk,
            })
            .collect()
    }
}

/// The bounds of a limb segment's depth over its width: the template's own proportion is
/// kept within [1/ROUND, ROUND], and the fit may flatten or deepen the segment as far as
/// [`LIMB_FLATTEST`] and [`LIMB_DEEPEST`] to meet its neighbours.
pub const ROUND: f32 = 1.25;
pub const LIMB_FLATTEST: f32 = 0.7;
pub const LIMB_DEEPEST: f32 = 1.4;
/// How much deeper than the template's, at the character's size, a foot may be made
/// however wide it is drawn (the template's foot is a real foot's length, about 0.15 of
/// its height); it may be down to half as deep, to meet a thin leg.
pub const FOOT: f32 = 1.1;
/// How far the head's and the trunk's depth scales may stand from the character's size,
/// either way.
pub const HEAD: f32 = 2.0;
pub const TRUNK: f32 = 2.0;
/// The most a bone's depth scale may differ from its parent's, as a factor. The scale
/// changes smoothly along a bone with one child, from its own to its child's (see
/// [`DepthMeasures::scales`]), so this bounds how fast a limb may taper.
pub const NEIGHBOUR: f32 = 2.0;

/// The fewest vertices whose extent is measured.
pub const MIN_VERTICES: usize = 8;
/// The share of vertices left out at each end of an extent.
const TAIL: f32 = 0.05;

/// A set of points' extent in the fitting view (pixels): along a bone and across it in the
/// picture plane, and in depth, each from the 5th to the 95th percentile, so that a stray
/// vertex does not count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    pub along: f32,
    pub across: f32,
    pub depth: f32,
}

impl Extent {
    /// The extent of `points` along the direction `along` (in the picture plane), across
    /// it and in depth; none for fewer than [`MIN_VERTICES`] points or no direction.
    pub fn of(points: impl Iterator<Item = Vec3>, along: Vec2) -> Option<Extent> {
        let along = along.try_normalize()?;
        let (mut lengthwise, mut across, mut depth) = (Vec::new(), Vec::new(), Vec::new());
        for p in points {
            lengthwise.push(p.truncate().dot(along));
            across.push(p.truncate().dot(along.perp()));
            depth.push(p.z);
        }
        (across.len() >= MIN_VERTICES).then(|| Extent {
            along: spread(lengthwise),
            across: spread(across),
            depth: spread(depth),
        })
    }
}

/// The distance from the [`TAIL`] to the `1 − TAIL` quantile of `values`.
fn spread(mut values: Vec<f32>) -> f32 {
    let last = values.len() - 1;
    let (low, high) = (
        (TAIL * last as f32).round() as usize,
        ((1.0 - TAIL) * last as f32).round() as usize,
    );
    let high_value = *values.select_nth_unstable_by(high, f32::total_cmp).1;
    let low_value = *values[..=high]
        .select_nth_unstable_by(low, f32::total_cmp)
        .1;
    high_value - low_value
}

/// The vertices each bone dominates (is weighted to most).
#[derive(Clone, Debug)]
pub struct Dominated(Vec<Vec<u32>>);

impl Dominated {
    pub fn new(skin: &SkinWeights, bones: usize) -> Dominated {
        let mut by_bone = vec![Vec::new(); bones];
        for (v, joint) in skin.dominant_joints().enumerate() {
            if let Some(list) = by_bone.get_mut(joint as usize) {
                list.push(v as u32);
            }
        }
        Dominated(by_bone)
    }

    /// The vertices bone `bone` dominates.
    pub fn of(&self, bone: usize) -> &[u32] {
        &self.0[bone]
    }

    /// Each bone's extent over the vertices it dominates at `positions` (the fitting view),
    /// across the bone's direction: towards its children, or from its parent for a leaf.
    pub fn extents(
        &self,
        positions: &[Vec3],
        bones: &[BoneSegment],
        parents: &[Option<usize>],
    ) -> Vec<Option<Extent>> {
        (0..bones.len())
            .map(|k| {
                let bone = bones[k];
                let mut along = (bone.end - bone.start).truncate();
                if along.length_squared() < 1e-6
                    && let Some(parent) = parents[k]
                {
                    along = (bone.start - bones[parent].start).truncate();
                }
                Extent::of(self.of(k).iter().map(|&v| positions[v as usize]), along)
            })
            .collect()
    }
}

/// What the depth rule knows of the posed template before the fit, found once a session.
#[derive(Clone, Debug)]
pub struct DepthMeasures {
    rule: DepthRule,
    /// Each bone's kind; none where the template's body is not recognised (then the
    /// paper's rule is followed).
    kinds: Option<Vec<PartKind>>,
    dominated: Dominated,
    parents: Vec<Option<usize>>,
    /// Each bone's child, where it has one and no other (its scale tapers towards it).
    only_child: Vec<Option<usize>>,
    /// Each bone's extent on the posed template.
    template: Vec<Option<Extent>>,
    /// The posed template's height in the view (pixels).
    height: f32,
}

impl DepthMeasures {
    /// The measures of the posed template whose vertices are `projected` in the view and
    /// whose bones are `bones` there.
    pub fn new(
        rule: DepthRule,
        body: Option<&Body>,
        (skeleton, skin): (&Skeleton, &SkinWeights),
        projected: &[Vec3],
        bones: &[BoneSegment],
    ) -> DepthMeasures {
        let parents: Vec<Option<usize>> = skeleton.joints.iter().map(|j| j.parent).collect();
        let dominated = Dominated::new(skin, bones.len());
        let mut children = vec![Vec::new(); parents.len()];
        for (k, parent) in parents.iter().enumerate() {
            if let Some(p) = *parent {
                children[p].push(k);
            }
        }
        let only_child = children
            .iter()
            .map(|children| match children[..] {
                [child] => Some(child),
                _ => None,
            })
            .collect();
        DepthMeasures {
            only_child,
            rule,
            kinds: body.map(|body| PartKind::of_joints(body, skeleton)),
            template: dominated.extents(projected, bones, &parents),
            dominated,
            parents,
            height: height(projected.iter().map(|p| p.truncate())),
        }
    }

    /// Each bone's depth scale for the fit whose vertices lie at `fitted` (picture
    /// positions) and whose bones are `bones`; `width_ratios` are the paper's (§4.4). By
    /// part, the scale along a bone with one child goes from its own to its child's.
    pub fn scales(
        &self,
        fitted: &[Vec2],
        bones: &[BoneSegment],
        width_ratios: &[f32],
    ) -> Vec<BoneScale> {
        let Some(kinds) = self
            .kinds
            .as_ref()
            .filter(|_| self.rule == DepthRule::ByPart)
        else {
            return width_ratios.iter().map(|&s| BoneScale::even(s)).collect();
        };
        let size = height(fitted.iter().copied()) / self.height.max(1e-6);
        let flat: Vec<Vec3> = fitted.iter().map(|p| p.extend(0.0)).collect();
        let after = self.dominated.extents(&flat, bones, &self.parents);
        // A foot's toes are deepened with it, as one piece.
        let in_one_piece = |k: usize| {
            kinds[k] == PartKind::Foot && self.parents[k].is_some_and(|p| kinds[p] == kinds[k])
        };
        let allowed: Vec<Option<Allowed>> = (0..bones.len())
            .map(|k| {
                if in_one_piece(k) {
                    return None;
                }
                let (template, fitted) = (self.template[k]?, after[k]?);
                if template.across < 1e-3 || template.depth < 1e-3 {
                    return None;
                }
                let widened = fitted.across / template.across;
                Some(match kinds[k] {
                    PartKind::LimbSegment => {
                        // Scales that make the segment `d` times as deep as it is wide.
                        let deep = |d: f32| d * fitted.across / template.depth;
                        let round = (template.depth / template.across).clamp(1.0 / ROUND, ROUND);
                        Allowed {
                            preferred: deep(round),
                            least: deep(LIMB_FLATTEST),
                            most: deep(LIMB_DEEPEST),
                        }
                    }
                    // A hand is deepened with its arm, fingers and all.
                    PartKind::Hand => return None,
                    PartKind::Foot => Allowed::about(size, widened, (0.5, FOOT)),
                    // As deep as the lesser of its widening and its lengthening: a head
                    // drawn big is a big round head, one widened by its hair is not deeper.
                    PartKind::Head => {
                        let lengthened = fitted.along / template.along.max(1e-3);
                        Allowed::about(size, widened.min(lengthened), (1.0 / HEAD, HEAD))
                    }
                    PartKind::Trunk => Allowed::about(size, widened, (1.0 / TRUNK, TRUNK)),
                })
            })
            .collect();
        let scales = reconciled(&allowed, &self.parents, size);
        scales
            .iter()
            .zip(&self.only_child)
            .map(|(&start, only_child)| match *only_child {
                Some(child) => BoneScale {
                    start,
                    end: scales[child],
                },
                None => BoneScale::even(start),
            })
            .collect()
    }
}

/// A bone's depth scale at its start and at its end (its child's joint), and in between
/// by the position along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoneScale {
    pub start: f32,
    pub end: f32,
}

impl BoneScale {
    /// The same scale all along.
    pub fn even(scale: f32) -> BoneScale {
        BoneScale {
            start: scale,
            end: scale,
        }
    }

    /// The scale at `t` along the bone (0 at its start, 1 at its end).
    pub fn at(self, t: f32) -> f32 {
        self.start + (self.end - self.start) * t
    }
}

/// The depth scales a bone may take, and the one it would take alone.
#[derive(Clone, Copy, Debug)]
struct Allowed {
    preferred: f32,
    least: f32,
    most: f32,
}

impl Allowed {
    /// Scales within `bounds` of the character's `size`, preferring the part's own widening.
    fn about(size: f32, widened: f32, (low, high): (f32, f32)) -> Allowed {
        Allowed {
            preferred: widened.clamp(size * low, size * high),
            least: size * low,
            most: size * high,
        }
    }
}

/// The height of `points` (pixels).
fn height(points: impl Iterator<Item = Vec2>) -> f32 {
    let (low, high) = points.fold((f32::MAX, f32::MIN), |(low, high), p| {
        (low.min(p.y), high.max(p.y))
    });
    (high - low).max(0.0)
}

/// Rounds of [`reconciled`]'s projections, at most.
const ROUNDS: usize = 64;

/// A scale for every bone: each measured bone's preferred one, moved until it differs from
/// its nearest measured ancestor's by at most [`NEIGHBOUR`] and stays within its own bounds
/// (alternating projections, in logarithms: each pair too far apart is moved towards each
/// other, halfway each, then each scale back within its bounds; where the bounds leave no
/// way to meet, a compromise). A bone left unmeasured (too few vertices of its own, a hand or
/// a toe) takes its nearest measured ancestor's scale, or `size` where it has none.
fn reconciled(allowed: &[Option<Allowed>], parents: &[Option<usize>], size: f32) -> Vec<f32> {
    let measured_ancestor = |k: usize| {
        let mut at = parents[k];
        while let Some(j) = at {
            if allowed[j].is_some() {
                return Some(j);
            }
            at = parents[j];
        }
        None
    };
    let links: Vec<(usize, usize)> = (0..allowed.len())
        .filter(|&k| allowed[k].is_some())
        .filter_map(|k| measured_ancestor(k).map(|j| (k, j)))
        .collect();
    let ln = |s: f32| s.max(1e-6).ln();
    let mut logs: Vec<f32> = allowed
        .iter()
        .map(|a| ln(a.map_or(size, |a| a.preferred)))
        .collect();
    let limit = NEIGHBOUR.ln();
    for _ in 0..ROUNDS {
        let mut moved = false;
        for &(child, parent) in &links {
            let step = logs[child] - logs[parent];
            if step.abs() > limit + 1e-4 {
                let half = 0.5 * (step.abs() - limit) * step.signum();
                logs[child] -= half;
                logs[parent] += half;
                moved = true;
            }
        }
        for (log, a) in logs.iter_mut().zip(allowed) {
            if let Some(a) = a {
                *log = log.clamp(ln(a.least), ln(a.most.max(a.least)));
            }
        }
        if !moved {
            break;
        }
    }
    (0..allowed.len())
        .map(|k| match (allowed[k], measured_ancestor(k)) {
            (Some(_), _) => logs[k].exp(),
            (None, Some(j)) => logs[j].exp(),
            (None, None) => size,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_extent_leaves_out_the_stray_points() {
        // A 10 × 4 block of points across a vertical bone, 0..20 deep, and one stray far off.
        let mut points: Vec<Vec3> = (0..40)
            .map(|i| Vec3::new((i % 10) as f32, (i / 10) as f32, (i % 10) as f32 * 2.0))
            .collect();
        points.push(Vec3::new(500.0, 0.0, 500.0));
        let extent = Extent::of(points.into_iter(), Vec2::Y).unwrap();
        assert!((8.0..=9.0).contains(&extent.across), "{extent:?}");
        assert!((2.0..=3.0).contains(&extent.along), "{extent:?}");
        assert!((16.0..=18.0).contains(&extent.depth), "{extent:?}");
        assert_eq!(Extent::of([Vec3::ZERO; 3].into_iter(), Vec2::Y), None);
    }

    #[test]
    fn neighbouring_scales_are_brought_within_a_step_and_unmeasured_bones_follow() {
        // A chain 0 → 1 → 2 → 3, bone 2 unmeasured: 1 and 3 are neighbours through it.
        // Bone 0 may not move; bone 3 would be three times as deep, but may be 1.3.
        let fixed = |s: f32| Allowed {
            preferred: s,
            least: s,
            most: s,
        };
        let free = |preferred: f32, least: f32| Allowed {
            preferred,
            least,
            most: 10.0,
        };
        let allowed = [
            Some(fixed(1.0)),
            Some(free(1.0, 0.1)),
            None,
            Some(free(3.0, 1.3)),
        ];
        let scales = reconciled(&allowed, &[None, Some(0), Some(1), Some(2)], 2.0);
        assert_eq!(scales[0], 1.0, "a fixed bone stays");
        for (child, parent) in [(1, 0), (3, 1)] {
            let step = scales[child] / scales[parent];
            assert!((1.0 / NEIGHBOUR / 1.001..=NEIGHBOUR * 1.001).contains(&step));
        }
        assert!(scales[3] >= 1.3 * 0.999, "within its bounds: {scales:?}");
        assert_eq!(
            scales[2], scales[1],
            "the unmeasured bone takes its ancestor's"
        );
        assert_eq!(reconciled(&[None], &[None], 2.0), vec![2.0]);
    }
}
