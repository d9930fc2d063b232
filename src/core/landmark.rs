//! Semantic landmarks (§4.1): places on an outline found from the body's joints, by the same
//! rules on the template's silhouette loop and on the picture's contour loop, so that a
//! landmark names the same body place on both and a correspondence file works for any
//! template.
//!
//! * The head top, a hand or a foot: the outline point that reaches farthest past the joint
//!   along its bone (neck from the hips, hand from the elbow, foot from the knee), near the
//!   bone's line.
//! * An armpit: the most concave outline point near the shoulder (one that turns inward),
//!   between the hand and the foot of that side; the crotch: the outline point nearest the
//!   hips between the feet.
//! * A neck side: the most concave outline point near the shoulder, between the hand and the
//!   head top (the way round that does not pass the armpit, or the foot where there is
//!   none) — where the neck meets the shoulder, or where a drawn notch (under a pigtail,
//!   beside a raised arm) reaches in. Without it the template's short run from shoulder to
//!   jaw is spread evenly over a long drawn one, and the head's inside spans the notch. On
//!   the project's pigtailed test drawing the neck side left fewer triangles folded and
//!   raised a low-poly template's IoU (see docs/findings.md).
//! * Across a limb: at an elbow or knee and at the middle of each limb bone, the two outline
//!   points where the line across the limb meets its two sides (§4.1's correspondences on
//!   both sides of a limb keep it from sliding along the outline).

use super::annotation::BodyPoints;
use super::body::humanoid::{BodyJoint, Side};
use super::contour::point_at_arc;
use bevy::math::Vec2;

/// A body place with a name a correspondence file can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Landmark {
    HeadTop,
    Hand(Side),
    Foot(Side),
    Armpit(Side),
    NeckSide(Side),
    Crotch,
}

impl Landmark {
    pub const ALL: [Landmark; 10] = [
        Landmark::HeadTop,
        Landmark::Hand(Side::Left),
        Landmark::Hand(Side::Right),
        Landmark::Foot(Side::Left),
        Landmark::Foot(Side::Right),
        Landmark::Armpit(Side::Left),
        Landmark::Armpit(Side::Right),
        Landmark::NeckSide(Side::Left),
        Landmark::NeckSide(Side::Right),
        Landmark::Crotch,
    ];

    /// The name a correspondence file uses (`head_top`, `left_hand`, …).
    pub fn name(self) -> &'static str {
        match self {
            Landmark::HeadTop => "head_top",
            Landmark::Hand(Side::Left) => "left_hand",
            Landmark::Hand(Side::Right) => "right_hand",
            Landmark::Foot(Side::Left) => "left_foot",
            Landmark::Foot(Side::Right) => "right_foot",
            Landmark::Armpit(Side::Left) => "left_armpit",
            Landmark::Armpit(Side::Right) => "right_armpit",
            Landmark::NeckSide(Side::Left) => "left_neck_side",
            Landmark::NeckSide(Side::Right) => "right_neck_side",
            Landmark::Crotch => "crotch",
        }
    }

    pub fn from_name(name: &str) -> Option<Landmark> {
        Landmark::ALL.into_iter().find(|l| l.name() == name)
    }
}

/// Which limb a station across it is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Limb {
    Arm(Side),
    Leg(Side),
}

/// Where along a limb a line across it is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Station {
    UpperMiddle,
    /// The elbow or knee.
    Bend,
    LowerMiddle,
}

/// A place on an outline the fit can pair between template and picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum OutlinePlace {
    Landmark(Landmark),
    /// One side of a limb: `outer` is the side away from the body's midline (for an arm, the
    /// side toward the head; for a leg, the outside of the leg).
    Across {
        limb: Limb,
        station: Station,
        outer: bool,
    },
}

impl OutlinePlace {
    /// What a person calls this place: a landmark's file name (`left_hand`), or the limb,
    /// where along it and which side (`left arm, elbow, outer`).
    pub fn label(self) -> String {
        match self {
            OutlinePlace::Landmark(landmark) => landmark.name().into(),
            OutlinePlace::Across {
                limb,
                station,
                outer,
            } => {
                let (side, limb, bend) = match limb {
                    Limb::Arm(side) => (side, "arm", "elbow"),
                    Limb::Leg(side) => (side, "leg", "knee"),
                };
                let side = match side {
                    Side::Left => "left",
                    Side::Right => "right",
                };
                let station = match station {
                    Station::UpperMiddle => "upper",
                    Station::Bend => bend,
                    Station::LowerMiddle => "lower",
                };
                let edge = if outer { "outer" } else { "inner" };
                format!("{side} {limb}, {station}, {edge}")
            }
        }
    }
}

/// The body joints the rules need, with the names they use.
struct Body<'a>(&'a BodyPoints);

impl Body<'_> {
    fn at(&self, joint: BodyJoint) -> Option<Vec2> {
        self.0.get(&joint).copied()
    }
}

/// A closed outline and what is measured along it.
struct Outline<'a> {
    points: &'a [Vec2],
    arc: Vec<f32>,
    perimeter: f32,
    /// +1 or −1: the sign a convex turn has.
    convex_sign: f32,
}

impl<'a> Outline<'a> {
    fn new(points: &'a [Vec2]) -> Self {
        let mut arc = Vec::with_capacity(points.len());
        let mut s = 0.0;
        let mut area = 0.0;
        for i in 0..points.len() {
            arc.push(s);
            let (a, b) = (points[i], points[(i + 1) % points.len()]);
            s += a.distance(b);
            area += a.perp_dot(b);
        }
        Outline {
            points,
            arc,
            perimeter: s,
            convex_sign: if area >= 0.0 { 1.0 } else { -1.0 },
        }
    }

    /// The point at arc length `s` (wrapping).
    fn at_arc(&self, s: f32) -> Vec2 {
        point_at_arc(self.points, &self.arc, self.perimeter, s)
    }

    /// How concave the outline is at point `i`, seen over `reach` of arc either side: the
    /// sine of the turn, positive where the outline turns inward.
    fn concavity(&self, i: usize, reach: f32) -> f32 {
        let before = self.at_arc(self.arc[i] - reach);
        let after = self.at_arc(self.arc[i] + reach);
        let p = self.points[i];
        let (a, b) = (p - before, after - p);
        let turn = a.perp_dot(b) / (a.length() * b.length()).max(1e-9);
        -turn * self.convex_sign
    }

    /// Of the points `run` within `radius` of `centre`, the most concave (seen over `reach`),
    /// if any turns inward.
    fn most_concave(&self, run: &[usize], centre: Vec2, radius: f32, reach: f32) -> Option<usize> {
        run.iter()
            .copied()
            .filter(|&i| self.points[i].distance(centre) <= radius)
            .map(|i| (i, self.concavity(i, reach)))
            .filter(|&(_, concavity)| concavity > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// The indices going forward from `from` to `to`, or backward round the other way if the
    /// forward run passes `avoid`. Both ends included.
    fn run(&self, from: usize, to: usize, avoid: usize) -> Vec<usize> {
        let n = self.points.len();
        let forward = |a: usize, b: usize| -> Vec<usize> {
            let steps = (b + n - a) % n;
            (0..=steps).map(|k| (a + k) % n).collect()
        };
        let run = forward(from, to);
        if interior(&run).contains(&avoid) {
            let mut back = forward(to, from);
            back.reverse();
            back
        } else {
            run
        }
    }
}

/// A run without its two ends.
fn interior(run: &[usize]) -> &[usize] {
    run.get(1..run.len().saturating_sub(1)).unwrap_or(&[])
}

/// The outline point that reaches farthest past `joint` in the direction from `base`, among
/// the points `near` allows, leaning to points near the bone's line.
fn tip(
    outline: &Outline,
    base: Vec2,
    joint: Vec2,
    lean: f32,
    near: impl Fn(Vec2) -> bool,
) -> Option<usize> {
    let direction = (joint - base).try_normalize()?;
    let score = |p: Vec2| {
        let d = p - joint;
        d.dot(direction) - lean * d.perp_dot(direction).abs()
    };
    (0..outline.points.len())
        .filter(|&i| near(outline.points[i]))
        .max_by(|&a, &b| score(outline.points[a]).total_cmp(&score(outline.points[b])))
}

/// Of the points `run`, where the line through `centre` across `direction` meets it: the
/// nearest point to `centre` among those close to the line.
fn crossing(outline: &Outline, run: &[usize], centre: Vec2, direction: Vec2) -> Option<usize> {
    let direction = direction.try_normalize()?;
    let score = |i: usize| {
        let d = outline.points[i] - centre;
        d.dot(direction).abs() + 0.1 * d.length()
    };
    run.iter()
        .copied()
        .min_by(|&a, &b| score(a).total_cmp(&score(b)))
}

/// Finds every place it can on `points` (a closed outline in picture pixels) from the body's
/// joints (the same pixels). Places whose joints are missing, or that land on a place already
/// taken, are left out.
pub fn find_places(points: &[Vec2], body: &BodyPoints) -> Vec<(OutlinePlace, usize)> {
    let outline = Outline::new(points);
    let body = Body(body);
    let mut found: Vec<(OutlinePlace, usize)> = Vec::new();
    let (Some(hips), Some(neck)) = (body.at(BodyJoint::Hips), body.at(BodyJoint::Neck)) else {
        return found;
    };
    let height = hips.distance(neck) * 3.0;
    // The head top: nearer the neck than to either hand, so that a hand raised beside the
    // head is not taken for it.
    let hand_joints: Vec<Vec2> = Side::BOTH
        .iter()
        .filter_map(|&s| body.at(BodyJoint::Hand(s)))
        .collect();
    let by_the_head = |p: Vec2| {
        hand_joints
            .iter()
            .all(|h| p.distance(neck) < p.distance(*h))
    };
    let Some(head) = tip(&outline, hips, neck, 1.5, by_the_head) else {
        return found;
    };
    found.push((OutlinePlace::Landmark(Landmark::HeadTop), head));

    let mut hands = [None; 2];
    let mut feet = [None; 2];
    for (k, side) in Side::BOTH.into_iter().enumerate() {
        let limb_tip = |bend: BodyJoint, end: BodyJoint| {
            // A hand or foot reaches less than its forearm's or shin's length past its joint,
            // and straight on: off its line lie other parts (a leg below a hanging hand).
            let (b, e) = (body.at(bend)?, body.at(end)?);
            let reach = b.distance(e);
            tip(&outline, b, e, 1.5, |p| p.distance(e) <= reach)
        };
        hands[k] = limb_tip(BodyJoint::LowerArm(side), BodyJoint::Hand(side));
        feet[k] = limb_tip(BodyJoint::LowerLeg(side), BodyJoint::Foot(side));
        if let Some(h) = hands[k] {
            found.push((OutlinePlace::Landmark(Landmark::Hand(side)), h));
        }
        if let Some(f) = feet[k] {
            found.push((OutlinePlace::Landmark(Landmark::Foot(side)), f));
        }
    }

    // The armpit and the neck side: the most concave points near the shoulder on the runs
    // from the hand to the foot and from the hand to the head top.
    let mut armpits = [None; 2];
    for (k, side) in Side::BOTH.into_iter().enumerate() {
        let (Some(hand), Some(shoulder), Some(hip)) = (
            hands[k],
            body.at(BodyJoint::UpperArm(side)),
            body.at(BodyJoint::UpperLeg(side)),
        ) else {
            continue;
        };
        let near_shoulder = |run: &[usize]| {
            outline.most_concave(
                interior(run),
                shoulder,
                0.6 * shoulder.distance(hip),
                0.03 * height,
            )
        };
        if let Some(foot) = feet[k] {
            armpits[k] = near_shoulder(&outline.run(hand, foot, head));
        }
        // The run to the head top that does not pass the armpit (or the foot).
        let neck_side = armpits[k]
            .or(feet[k])
            .and_then(|avoid| near_shoulder(&outline.run(hand, head, avoid)));
        for (landmark, place) in [
            (Landmark::Armpit(side), armpits[k]),
            (Landmark::NeckSide(side), neck_side),
        ] {
            if let Some(i) = place {
                found.push((OutlinePlace::Landmark(landmark), i));
            }
        }
    }
    let crotch = match feet {
        [Some(left), Some(right)] => {
            let run = outline.run(left, right, head);
            run.iter().copied().min_by(|&a, &b| {
                outline.points[a]
                    .distance(hips)
                    .total_cmp(&outline.points[b].distance(hips))
            })
        }
        _ => None,
    };
    if let Some(c) = crotch {
        found.push((OutlinePlace::Landmark(Landmark::Crotch), c));
    }

    // Across the limbs: each side of a limb lies between two landmarks.
    for (k, side) in Side::BOTH.into_iter().enumerate() {
        let arm = [
            BodyJoint::UpperArm(side),
            BodyJoint::LowerArm(side),
            BodyJoint::Hand(side),
        ];
        let leg = [
            BodyJoint::UpperLeg(side),
            BodyJoint::LowerLeg(side),
            BodyJoint::Foot(side),
        ];
        let sides = [
            // An arm's outer side runs from its hand to the head top, its inner side from
            // the hand to the armpit; a leg's from the armpit, and from the crotch, to the foot.
            (Limb::Arm(side), arm, hands[k], head, armpits[k]),
            (
                Limb::Leg(side),
                leg,
                feet[k],
                armpits[k].unwrap_or(head),
                crotch,
            ),
        ];
        for (limb, joints, end, outer_end, inner_end) in sides {
            let (Some(end), Some(inner_end)) = (end, inner_end) else {
                continue;
            };
            let [Some(a), Some(b), Some(c)] = joints.map(|j| body.at(j)) else {
                continue;
            };
            let stations = [
                (Station::UpperMiddle, a.lerp(b, 0.5), b - a),
                (
                    Station::Bend,
                    b,
                    (b - a).normalize_or_zero() + (c - b).normalize_or_zero(),
                ),
                (Station::LowerMiddle, b.lerp(c, 0.5), c - b),
            ];
            let outer_run = outline.run(end, outer_end, inner_end);
            let inner_run = outline.run(end, inner_end, outer_end);
            for (station, centre, direction) in stations {
                for (outer, run) in [(true, &outer_run), (false, &inner_run)] {
                    if let Some(i) = crossing(&outline, interior(run), centre, direction) {
                        found.push((
                            OutlinePlace::Across {
                                limb,
                                station,
                                outer,
                            },
                            i,
                        ));
                    }
                }
            }
        }
    }
    // One place per outline point: the first found (landmarks before limb sides) keeps it.
    let mut taken = std::collections::HashSet::new();
    found.retain(|&(_, i)| taken.insert(i));
    found
}

/// Keeps the largest subset of `pairs` (template loop position, picture loop position) whose
/// picture positions run round in the template's order, so that no two cross. `pairs` must
/// be sorted by template position; picture positions are arc lengths on a loop of
/// `perimeter`.
pub fn uncrossed(pairs: &[(usize, f32)], perimeter: f32) -> Vec<usize> {
    if pairs.is_empty() {
        return Vec::new();
    }
    // Longest increasing run of picture offsets, trying each pair as the start of the loop.
    let mut best: Vec<usize> = Vec::new();
    for start in 0..pairs.len() {
        let offset = |k: usize| (pairs[k].1 - pairs[start].1).rem_euclid(perimeter);
        let order: Vec<usize> = (0..pairs.len())
            .map(|k| (start + k) % pairs.len())
            .collect();
        // O(n²) longest increasing subsequence: n is a few dozen.
        let mut length = vec![1usize; order.len()];
        let mut previous = vec![usize::MAX; order.len()];
        for i in 0..order.len() {
            for j in 0..i {
                if offset(order[j]) < offset(order[i]) && length[j] + 1 > length[i] {
                    length[i] = length[j] + 1;
                    previous[i] = j;
                }
            }
        }
        let mut end = (0..order.len()).max_by_key(|&i| length[i]).unwrap_or(0);
        if length[end] <= best.len() {
            continue;
        }
        let mut chosen = Vec::new();
        loop {
            chosen.push(order[end]);
            if previous[end] == usize::MAX {
                break;
            }
            end = previous[end];
        }
        chosen.sort_unstable();
        best = chosen;
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn landmark_names_round_trip() {
        for l in Landmark::ALL {
            assert_eq!(Landmark::from_name(l.name()), Some(l));
        }
        assert_eq!(Landmark::from_name("left_elbow"), None);
    }

    #[test]
    fn crossing_pairs_are_dropped_and_the_rest_kept() {
        // Picture positions along a 100 px loop: the third pair goes back.
        let pairs = [(0, 10.0), (5, 20.0), (9, 15.0), (12, 40.0), (20, 90.0)];
        let kept = uncrossed(&pairs, 100.0);
        assert_eq!(kept.len(), 4);
        assert!(!kept.contains(&2) || !kept.contains(&1));
    }
}
