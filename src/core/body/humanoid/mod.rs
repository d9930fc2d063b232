//! Which joint of a skeleton is which body part. Joint names differ between tools — Mixamo's
//! `mixamorig:LeftForeArm`, Unreal's `lowerarm_l`, Blender's `lowerarm.l`, Poser's `lForeArm`,
//! the Khronos models' `arm_joint_L_2` — so names are split into words, each word says a
//! side or a body part, and where a name says only "arm" or "leg" the joint takes its part
//! from its place along the limb's chain.
//!
//! Where the names say nothing (`joint1`, `Bone.004`), the parts are read from the
//! skeleton's shape instead (the `shape` module).
//!
//! The landmarks of §4.1 (a hand, a foot, the head top) and the pose adjustment of §3 are
//! found from this; motion retargeting maps joints with it too.

mod limb;
mod shape;

pub use limb::Limb;

use crate::core::template::{Skeleton, SkinWeights};
use bevy::reflect::Reflect;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use thiserror::Error;

/// The character's own left or right (a template faces +Z, so its left is +X).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Reflect,
)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// The other side.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
}

/// A body part's joint: where the bone of that part starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum BodyJoint {
    Hips,
    /// The lowest joint of the spine above the hips.
    Spine,
    /// The highest joint of the spine, below the neck.
    Chest,
    Neck,
    Head,
    /// The clavicle (Mixamo calls it the shoulder).
    Clavicle(Side),
    /// The shoulder joint, where the upper arm starts.
    UpperArm(Side),
    /// The elbow.
    LowerArm(Side),
    /// The wrist.
    Hand(Side),
    /// The hip joint.
    UpperLeg(Side),
    /// The knee.
    LowerLeg(Side),
    /// The ankle.
    Foot(Side),
    Toes(Side),
}

impl BodyJoint {
    /// The same joint of the other side (a joint of the middle is its own mirror image).
    pub fn mirrored(self) -> BodyJoint {
        use BodyJoint::*;
        match self {
            Clavicle(side) => Clavicle(side.other()),
            UpperArm(side) => UpperArm(side.other()),
            LowerArm(side) => LowerArm(side.other()),
            Hand(side) => Hand(side.other()),
            UpperLeg(side) => UpperLeg(side.other()),
            LowerLeg(side) => LowerLeg(side.other()),
            Foot(side) => Foot(side.other()),
            Toes(side) => Toes(side.other()),
            Hips | Spine | Chest | Neck | Head => self,
        }
    }

    /// The three joints down each limb of `side`: shoulder, elbow and wrist; hip, knee and
    /// ankle.
    pub fn limbs(side: Side) -> [[BodyJoint; 3]; 2] {
        [
            [
                BodyJoint::UpperArm(side),
                BodyJoint::LowerArm(side),
                BodyJoint::Hand(side),
            ],
            [
                BodyJoint::UpperLeg(side),
                BodyJoint::LowerLeg(side),
                BodyJoint::Foot(side),
            ],
        ]
    }

    /// The limbs' joints of both sides, left first.
    pub fn limb_joints() -> Vec<BodyJoint> {
        Side::BOTH
            .into_iter()
            .flat_map(|side| BodyJoint::limbs(side).into_iter().flatten())
            .collect()
    }

    /// The joints a fit needs, in the order a report lists them.
    pub const REQUIRED: [BodyJoint; 17] = [
        BodyJoint::Hips,
        BodyJoint::Neck,
        BodyJoint::Head,
        BodyJoint::UpperArm(Side::Left),
        BodyJoint::LowerArm(Side::Left),
        BodyJoint::Hand(Side::Left),
        BodyJoint::UpperArm(Side::Right),
        BodyJoint::LowerArm(Side::Right),
        BodyJoint::Hand(Side::Right),
        BodyJoint::UpperLeg(Side::Left),
        BodyJoint::LowerLeg(Side::Left),
        BodyJoint::Foot(Side::Left),
        BodyJoint::UpperLeg(Side::Right),
        BodyJoint::LowerLeg(Side::Right),
        BodyJoint::Foot(Side::Right),
        BodyJoint::Spine,
        BodyJoint::Chest,
    ];
}

/// What one joint's name says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum NameSays {
    Part(BodyJoint),
    /// An arm or leg joint whose name does not say which segment.
    Limb(LimbKind, Side),
    SpineChain,
    NeckChain,
    /// A helper (IK target, twist, end leaf, finger, attachment slot) or nothing known.
    Nothing,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LimbKind {
    Arm,
    Leg,
}

impl LimbKind {
    fn slots(self, side: Side) -> [BodyJoint; 4] {
        match self {
            LimbKind::Arm => [
                BodyJoint::Clavicle(side),
                BodyJoint::UpperArm(side),
                BodyJoint::LowerArm(side),
                BodyJoint::Hand(side),
            ],
            LimbKind::Leg => [
                BodyJoint::UpperLeg(side),
                BodyJoint::LowerLeg(side),
                BodyJoint::Foot(side),
                BodyJoint::Toes(side),
            ],
        }
    }
}

/// The words of a joint name, lower case: split at separators, at lower-to-upper case steps
/// and between letters and digits, after any namespace prefix (`mixamorig:`).
fn words(name: &str) -> Vec<String> {
    let name = name.rsplit(':').next().unwrap_or(name);
    let mut words = Vec::new();
    let mut word = String::new();
    let mut previous: Option<char> = None;
    for c in name.chars() {
        let boundary = match previous {
            None => false,
            Some(p) => {
                !c.is_alphanumeric()
                    || (p.is_lowercase() && c.is_uppercase())
                    || (p.is_alphabetic() != c.is_alphabetic())
            }
        };
        if boundary && !word.is_empty() {
            words.push(std::mem::take(&mut word).to_lowercase());
        }
        if c.is_alphanumeric() {
            word.push(c);
        }
        previous = Some(c);
    }
    if !word.is_empty() {
        words.push(word.to_lowercase());
    }
    if words.len() > 1 && BONE_PREFIXES.contains(&words[0].as_str()) {
        words.remove(0);
    }
    words
}

/// Words some rigs put before every joint's name, which say nothing of its part (the
/// Khronos Fox's `b_Hip_01`).
const BONE_PREFIXES: [&str; 2] = ["b", "bn"];

/// Words that mark a joint no body part is read from.
const HELPER_WORDS: [&str; 17] = [
    "ik", "control", "pole", "target", "twist", "roll", "slot", "handslot", "leaf", "end", "nub",
    "index", "middle", "ring", "pinky", "thumb", "finger",
];

fn read_name(name: &str) -> NameSays {
    let words = words(name);
    let has = |w: &str| words.iter().any(|x| x == w);
    if HELPER_WORDS.iter().any(|w| has(w)) || has("top") {
        return NameSays::Nothing;
    }
    let side = if has("left") || has("l") {
        Some(Side::Left)
    } else if has("right") || has("r") {
        Some(Side::Right)
    } else {
        None
    };
    let joined: String = words
        .iter()
        .filter(|w| !matches!(w.as_str(), "left" | "right" | "l" | "r"))
        .map(String::as_str)
        .collect();
    let part = |f: fn(Side) -> BodyJoint| side.map(|s| NameSays::Part(f(s)));
    // Body part words, tried on the name with side and numbering words removed.
    let stem: String = joined.trim_end_matches(|c: char| c.is_ascii_digit()).into();
    let says = match stem.as_str() {
        "hips" | "pelvis" | "hip" if side.is_none() => Some(NameSays::Part(BodyJoint::Hips)),
        "head" => Some(NameSays::Part(BodyJoint::Head)),
        _ => None,
    };
    if let Some(says) = says {
        return says;
    }
    let stem = stem.trim_start_matches("skeleton");
    let contains = |w: &str| stem.contains(w);
    let limb = if contains("clavicle") || contains("collar") || stem == "shoulder" {
        part(BodyJoint::Clavicle)
    } else if contains("forearm") || contains("lowerarm") || contains("elbow") {
        part(BodyJoint::LowerArm)
    } else if contains("upperarm") || contains("uparm") || contains("shldr") {
        part(BodyJoint::UpperArm)
    } else if contains("wrist") || stem == "hand" {
        part(BodyJoint::Hand)
    } else if contains("upleg") || contains("upperleg") || contains("thigh") || stem == "hip" {
        part(BodyJoint::UpperLeg)
    } else if contains("lowerleg") || contains("calf") || contains("shin") || contains("knee") {
        part(BodyJoint::LowerLeg)
    } else if contains("foot") || contains("ankle") {
        part(BodyJoint::Foot)
    } else if contains("toe") || contains("ball") {
        part(BodyJoint::Toes)
    } else if contains("arm") {
        side.map(|s| NameSays::Limb(LimbKind::Arm, s))
    } else if contains("leg") {
        side.map(|s| NameSays::Limb(LimbKind::Leg, s))
    } else {
        None
    };
    if let Some(limb) = limb {
        return limb;
    }
    if side.is_some() {
        return NameSays::Nothing;
    }
    if contains("spine") || contains("chest") || contains("torso") || contains("abdomen") {
        NameSays::SpineChain
    } else if contains("neck") {
        NameSays::NeckChain
    } else {
        NameSays::Nothing
    }
}

/// Why a skeleton could not be read as a humanoid.
#[derive(Debug, Error, PartialEq)]
pub enum HumanoidError {
    #[error(
        "the skeleton has no joint for the {0}: none of its joint names says so (joints are recognised by names such as Mixamo's, Unreal's, Blender's or Poser's) and its shape is not a standing humanoid's (two legs below the hips, a spine with two arms and a neck); rename the joint, or give a fit vertex correspondences and a motion a joint map"
    )]
    Missing(&'static str),
}

/// Each body part's joint, by index in the skeleton.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Humanoid {
    joints: HashMap<BodyJoint, usize>,
}

impl Humanoid {
    /// Reads the skeleton's joint names. Joints no vertex is weighted to (IK helpers) are
    /// passed over when `skin` is given.
    pub fn classify(
        skeleton: &Skeleton,
        skin: Option<&SkinWeights>,
    ) -> Result<Humanoid, HumanoidError> {
        let weighted = weighted_joints(skeleton, skin);
        let mut joints = HashMap::new();
        let mut generic: HashMap<(Side, bool), Vec<usize>> = HashMap::new();
        let mut spine = Vec::new();
        let mut neck = Vec::new();
        let mut by_depth: Vec<usize> = (0..skeleton.joints.len())
            .filter(|&j| weighted[j])
            .collect();
        by_depth.sort_by_key(|&j| (skeleton.depth(j), j));
        for &j in &by_depth {
            match read_name(&skeleton.joints[j].name) {
                // Where a collar comes before it, the "shoulder" is the upper arm
                // (`RightCollar`, `RightShoulder`, `RightElbow`).
                NameSays::Part(BodyJoint::Clavicle(side))
                    if joints.contains_key(&BodyJoint::Clavicle(side)) =>
                {
                    joints.entry(BodyJoint::UpperArm(side)).or_insert(j);
                }
                NameSays::Part(part) => {
                    joints.entry(part).or_insert(j);
                }
                NameSays::Limb(kind, side) => generic
                    .entry((side, kind == LimbKind::Arm))
                    .or_default()
                    .push(j),
                NameSays::SpineChain => spine.push(j),
                NameSays::NeckChain => neck.push(j),
                NameSays::Nothing => {}
            }
        }
        for ((side, arm), chain) in generic {
            let kind = if arm { LimbKind::Arm } else { LimbKind::Leg };
            fill_limb(&mut joints, kind.slots(side), &chain, kind == LimbKind::Arm);
        }
        if let (Some(&first), Some(&last)) = (spine.first(), spine.last()) {
            joints.entry(BodyJoint::Spine).or_insert(first);
            joints.entry(BodyJoint::Chest).or_insert(last);
        }
        // A neck chain with no head joint named: its last joint holds the head. A skeleton
        // with no neck at all (KayKit's) has its head joint where the neck starts.
        if let Some(&first) = neck.first() {
            joints.entry(BodyJoint::Neck).or_insert(first);
            if neck.len() >= 2 {
                joints
                    .entry(BodyJoint::Head)
                    .or_insert(*neck.last().unwrap());
            }
        }
        if let Some(&head) = joints.get(&BodyJoint::Head) {
            joints.entry(BodyJoint::Neck).or_insert(head);
        }
        // The hips: where both legs hang from, when no joint is called so.
        if !joints.contains_key(&BodyJoint::Hips)
            && let (Some(&l), Some(&r)) = (
                joints.get(&BodyJoint::UpperLeg(Side::Left)),
                joints.get(&BodyJoint::UpperLeg(Side::Right)),
            )
            && let Some(common) = common_ancestor(skeleton, l, r)
        {
            joints.insert(BodyJoint::Hips, common);
        }
        // Without named spine joints the spine is the chain from the hips to the neck.
        if let (Some(&hips), Some(&neck)) =
            (joints.get(&BodyJoint::Hips), joints.get(&BodyJoint::Neck))
        {
            let chain = chain_between(skeleton, hips, neck);
            if let (Some(&first), Some(&last)) = (chain.first(), chain.last()) {
                joints.entry(BodyJoint::Spine).or_insert(first);
                joints.entry(BodyJoint::Chest).or_insert(last);
            }
        }
        let missing = |joints: &HashMap<BodyJoint, usize>| {
            BodyJoint::REQUIRED
                .into_iter()
                .find(|part| !joints.contains_key(part))
        };
        if let Some(part) = missing(&joints) {
            // The names fall short: the skeleton's shape may still say it all.
            let by_shape = shape::parts_by_shape(skeleton);
            if missing(&by_shape).is_some() {
                return Err(HumanoidError::Missing(part.describe()));
            }
            joints = by_shape;
        }
        Ok(Humanoid { joints })
    }

    /// The joint of `part`, if the skeleton has one.
    pub fn get(&self, part: BodyJoint) -> Option<usize> {
        self.joints.get(&part).copied()
    }

    /// The joint of a part every humanoid has (one of [`BodyJoint::REQUIRED`]).
    pub fn joint(&self, part: BodyJoint) -> usize {
        self.get(part)
            .unwrap_or_else(|| panic!("{part:?} is not among the required joints"))
    }

    /// Every recognised part and its joint, in part order.
    pub fn parts(&self) -> Vec<(BodyJoint, usize)> {
        let mut parts: Vec<_> = self.joints.iter().map(|(&p, &j)| (p, j)).collect();
        parts.sort();
        parts
    }
}

impl BodyJoint {
    /// Words for the part, as an error message or a menu names it.
    pub fn describe(self) -> &'static str {
        match self {
            BodyJoint::Hips => "hips",
            BodyJoint::Spine => "spine",
            BodyJoint::Chest => "chest",
            BodyJoint::Neck => "neck",
            BodyJoint::Head => "head",
            BodyJoint::Clavicle(Side::Left) => "left clavicle",
            BodyJoint::Clavicle(Side::Right) => "right clavicle",
            BodyJoint::UpperArm(Side::Left) => "left upper arm (shoulder joint)",
            BodyJoint::UpperArm(Side::Right) => "right upper arm (shoulder joint)",
            BodyJoint::LowerArm(Side::Left) => "left forearm (elbow)",
            BodyJoint::LowerArm(Side::Right) => "right forearm (elbow)",
            BodyJoint::Hand(Side::Left) => "left hand (wrist)",
            BodyJoint::Hand(Side::Right) => "right hand (wrist)",
            BodyJoint::UpperLeg(Side::Left) => "left thigh (hip joint)",
            BodyJoint::UpperLeg(Side::Right) => "right thigh (hip joint)",
            BodyJoint::LowerLeg(Side::Left) => "left shin (knee)",
            BodyJoint::LowerLeg(Side::Right) => "right shin (knee)",
            BodyJoint::Foot(Side::Left) => "left foot (ankle)",
            BodyJoint::Foot(Side::Right) => "right foot (ankle)",
            BodyJoint::Toes(Side::Left) => "left toes",
            BodyJoint::Toes(Side::Right) => "right toes",
        }
    }
}

/// Whether each joint, or one below it, has a vertex weighted to it.
fn weighted_joints(skeleton: &Skeleton, skin: Option<&SkinWeights>) -> Vec<bool> {
    let n = skeleton.joints.len();
    let Some(skin) = skin else {
        return vec![true; n];
    };
    let mut weighted = vec![false; n];
    for (joints, weights) in skin.joints.iter().zip(&skin.weights) {
        for (&j, &w) in joints.iter().zip(weights) {
            if w > 0.0 && (j as usize) < n {
                weighted[j as usize] = true;
            }
        }
    }
    for j in 0..n {
        if weighted[j] {
            let mut up = skeleton.joints[j].parent;
            while let Some(p) = up {
                weighted[p] = true;
                up = skeleton.joints[p].parent;
            }
        }
    }
    weighted
}

/// Puts limb joints whose names do not say their segment into the slots left free, keeping
/// chain order: an arm's chain ends at the hand (a clavicle is the slot most often missing),
/// a leg's starts at the thigh.
fn fill_limb(
    joints: &mut HashMap<BodyJoint, usize>,
    slots: [BodyJoint; 4],
    chain: &[usize],
    from_the_end: bool,
) {
    let free: Vec<BodyJoint> = slots
        .into_iter()
        .filter(|s| !joints.contains_key(s))
        .collect();
    let count = chain.len().min(free.len());
    let chosen = if from_the_end {
        &free[free.len() - count..]
    } else {
        &free[..count]
    };
    for (&slot, &joint) in chosen.iter().zip(chain) {
        joints.insert(slot, joint);
    }
}

fn ancestors(skeleton: &Skeleton, mut j: usize) -> Vec<usize> {
    let mut chain = vec![j];
    while let Some(p) = skeleton.joints[j].parent {
        chain.push(p);
        j = p;
    }
    chain
}

fn common_ancestor(skeleton: &Skeleton, a: usize, b: usize) -> Option<usize> {
    let above_b = ancestors(skeleton, b);
    ancestors(skeleton, a)
        .into_iter()
        .skip(1)
        .find(|j| above_b[1..].contains(j))
}

/// The joints strictly between `low` and its descendant `high`, from `low` up.
fn chain_between(skeleton: &Skeleton, low: usize, high: usize) -> Vec<usize> {
    let up = ancestors(skeleton, high);
    match up.iter().position(|&j| j == low) {
        Some(k) => up[1..k].iter().rev().copied().collect(),
        None => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_split_into_words() {
        assert_eq!(words("mixamorig:LeftForeArm"), ["left", "fore", "arm"]);
        assert_eq!(words("upperarm.l"), ["upperarm", "l"]);
        assert_eq!(
            words("Skeleton_arm_joint_L__4_"),
            ["skeleton", "arm", "joint", "l", "4"]
        );
        assert_eq!(words("lShldr"), ["l", "shldr"]);
    }

    #[test]
    fn each_dialect_names_its_parts() {
        let cases = [
            (
                "mixamorig:LeftArm",
                NameSays::Limb(LimbKind::Arm, Side::Left),
            ),
            (
                "LeftShoulder",
                NameSays::Part(BodyJoint::Clavicle(Side::Left)),
            ),
            (
                "RightUpLeg",
                NameSays::Part(BodyJoint::UpperLeg(Side::Right)),
            ),
            ("RightLeg", NameSays::Limb(LimbKind::Leg, Side::Right)),
            (
                "lowerarm_l",
                NameSays::Part(BodyJoint::LowerArm(Side::Left)),
            ),
            ("calf_r", NameSays::Part(BodyJoint::LowerLeg(Side::Right))),
            // Rokoko.
            ("LeftThigh", NameSays::Part(BodyJoint::UpperLeg(Side::Left))),
            (
                "RightShin",
                NameSays::Part(BodyJoint::LowerLeg(Side::Right)),
            ),
            ("wrist.l", NameSays::Part(BodyJoint::Hand(Side::Left))),
            ("lShldr", NameSays::Part(BodyJoint::UpperArm(Side::Left))),
            ("rThigh", NameSays::Part(BodyJoint::UpperLeg(Side::Right))),
            ("leg_joint_L_5", NameSays::Limb(LimbKind::Leg, Side::Left)),
            ("pelvis", NameSays::Part(BodyJoint::Hips)),
            ("spine_02", NameSays::SpineChain),
            ("neck_joint_2", NameSays::NeckChain),
            ("kneeIK.l", NameSays::Nothing),
            ("index_01_l", NameSays::Nothing),
            ("HeadTop_End", NameSays::Nothing),
            // The Khronos Fox: a bone prefix, and numbers after each word.
            ("b_Hip_01", NameSays::Part(BodyJoint::Hips)),
            ("b_Head_05", NameSays::Part(BodyJoint::Head)),
            (
                "b_RightUpperArm_06",
                NameSays::Part(BodyJoint::UpperArm(Side::Right)),
            ),
            ("b_LeftLeg01_015", NameSays::Limb(LimbKind::Leg, Side::Left)),
        ];
        for (name, says) in cases {
            assert_eq!(read_name(name), says, "{name}");
        }
    }
}
