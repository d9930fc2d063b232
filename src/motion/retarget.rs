//! Retargeting a motion onto another skeleton: rotations transferred relative to each
//! skeleton's rest pose, the root's travel scaled by the ratio of leg lengths, and the feet
//! kept on the ground.
//!
//! * Facing: the two skeletons may stand facing different ways (a capture facing −Z, a
//!   template facing +Z). The turn G that takes the motion's body frame (its left, from the
//!   right thigh to the left; its up, from the hips to the neck) to the template's is
//!   applied to every world-space rotation and offset of the motion.
//! * Rest poses: a capture's rest is usually a T-pose and a template's often an A-pose. So
//!   each mapped bone gets a rest alignment A, the shortest turn from the template's rest
//!   bone direction to the motion's (toward its mapped child: shoulder to elbow, knee to
//!   ankle …). In frame f the template joint's world rotation is W_t = G·W_m·G⁻¹·A·R_t, with
//!   W_m the motion joint's world rotation (a BVH rest has none) and R_t the template
//!   joint's rest rotation: at the motion's rest, every template bone points where the
//!   motion's does. Where the motion has joints the map leaves out along a bone, the
//!   template bone is then turned the shortest way onto the motion's current bone. Hands,
//!   head and toes, with no mapped child, keep the alignment of the bone before them;
//!   template joints the map leaves out follow their parents rigidly.
//! * Travel: the hips move by the motion's hip travel (turned by G) times the ratio of the
//!   template's leg length to the motion's; then the whole motion is lifted or lowered so its
//!   lowest foot over all frames stands at the template's rest foot height, as the motion's
//!   lowest foot stood on its ground.

use super::bvh::Motion;
use super::mapping::JointMap;
use crate::core::body::humanoid::{BodyJoint, Side};
use crate::core::template::Skeleton;
use bevy::math::{Mat3, Quat, Vec3};
use thiserror::Error;

/// Why a motion could not be retargeted.
#[derive(Debug, Error, PartialEq)]
pub enum RetargetError {
    #[error(
        "the joint map pairs no {0}: retargeting needs the hips, the neck and both thighs, knees and ankles mapped"
    )]
    Unmapped(&'static str),
    #[error("the motion has no frames")]
    NoFrames,
}

/// A motion on the template's skeleton: every template joint's rotation (relative to its
/// parent joint) and the hips' position, frame by frame.
#[derive(Clone, Debug)]
pub struct Retargeted {
    pub frame_time: f32,
    /// The turn G from the motion's body frame to the template's.
    pub facing: Quat,
    /// The template's hips joint, the one whose position moves.
    pub hips: usize,
    joint_count: usize,
    /// Frame-major: frame f's rotations are `local[f·joints .. (f+1)·joints]`.
    local: Vec<Quat>,
    /// The hips' model-space position in each frame.
    hips_positions: Vec<Vec3>,
}

impl Retargeted {
    pub fn frame_count(&self) -> usize {
        self.hips_positions.len()
    }

    /// Each template joint's rotation relative to its parent joint in frame `f` (the root's
    /// relative to the model).
    pub fn local_rotations(&self, f: usize) -> &[Quat] {
        &self.local[f * self.joint_count..(f + 1) * self.joint_count]
    }

    /// The hips' model-space position in frame `f`.
    pub fn hips_position(&self, f: usize) -> Vec3 {
        self.hips_positions[f]
    }
}

/// A skeleton's rest pose as rotations and positions in model space, and each joint's
/// offset from its parent in the parent's frame.
#[derive(Clone, Debug)]
pub struct RestPose {
    pub rotations: Vec<Quat>,
    pub positions: Vec<Vec3>,
    offsets: Vec<Vec3>,
    parents: Vec<Option<usize>>,
    /// Joints in an order that puts each parent before its children (a skin's joint order
    /// need not).
    order: Vec<usize>,
}

impl RestPose {
    pub fn of(skeleton: &Skeleton) -> RestPose {
        let (rotations, positions): (Vec<Quat>, Vec<Vec3>) = skeleton
            .joints
            .iter()
            .map(|j| {
                let (_, rotation, translation) = j.rest.to_scale_rotation_translation();
                (rotation.normalize(), translation)
            })
            .unzip();
        let parents: Vec<Option<usize>> = skeleton.joints.iter().map(|j| j.parent).collect();
        let offsets = (0..parents.len())
            .map(|j| match parents[j] {
                Some(p) => rotations[p].inverse() * (positions[j] - positions[p]),
                None => positions[j],
            })
            .collect();
        let mut order: Vec<usize> = (0..parents.len()).collect();
        order.sort_by_key(|&j| skeleton.depth(j));
        RestPose {
            rotations,
            positions,
            offsets,
            parents,
            order,
        }
    }

    /// Joint `j`'s parent.
    pub fn parent(&self, j: usize) -> Option<usize> {
        self.parents[j]
    }

    /// Model-space rotations for rotations `local` relative to each joint's parent.
    pub fn world_rotations(&self, local: &[Quat]) -> Vec<Quat> {
        let mut world = local.to_vec();
        for &j in &self.order {
            if let Some(p) = self.parents[j] {
                world[j] = world[p] * local[j];
            }
        }
        world
    }

    /// Model-space positions for world rotations `world` with the hips at `hips_at`:
    /// forward kinematics over the rest offsets; joints above the hips keep their rest
    /// places.
    pub fn positions_for(&self, world: &[Quat], hips: usize, hips_at: Vec3) -> Vec<Vec3> {
        let mut positions = self.positions.clone();
        for &j in &self.order {
            positions[j] = match self.parents[j] {
                _ if j == hips => hips_at,
                Some(p) => positions[p] + world[p] * self.offsets[j],
                None => self.positions[j],
            };
        }
        positions
    }
}

/// The next part down a chain, whose joint a bone points to.
fn child_part(part: BodyJoint) -> Option<BodyJoint> {
    Some(match part {
        BodyJoint::Spine => BodyJoint::Chest,
        BodyJoint::Chest => BodyJoint::Neck,
        BodyJoint::Neck => BodyJoint::Head,
        BodyJoint::Clavicle(s) => BodyJoint::UpperArm(s),
        BodyJoint::UpperArm(s) => BodyJoint::LowerArm(s),
        BodyJoint::LowerArm(s) => BodyJoint::Hand(s),
        BodyJoint::UpperLeg(s) => BodyJoint::LowerLeg(s),
        BodyJoint::LowerLeg(s) => BodyJoint::Foot(s),
        BodyJoint::Foot(s) => BodyJoint::Toes(s),
        _ => return None,
    })
}

/// The part before, whose alignment a chain's last part keeps.
fn parent_part(part: BodyJoint) -> Option<BodyJoint> {
    Some(match part {
        BodyJoint::Head => BodyJoint::Neck,
        BodyJoint::Hand(s) => BodyJoint::LowerArm(s),
        BodyJoint::Toes(s) => BodyJoint::Foot(s),
        _ => return None,
    })
}

/// A body frame: columns left, up, forward (orthonormal).
fn body_frame(left: Vec3, up: Vec3) -> Mat3 {
    let up = up.normalize_or(Vec3::Y);
    let left = (left - up * left.dot(up)).normalize_or(Vec3::X);
    Mat3::from_cols(left, up, left.cross(up))
}

/// How a template joint follows its motion joint.
#[derive(Clone, Copy, Debug)]
struct Drive {
    motion: usize,
    /// The rest alignment A.
    alignment: Quat,
    /// The motion joint at the far end of the bone and the template's rest bone (model
    /// space), where the part has a mapped child.
    aim: Option<(usize, Vec3)>,
}

impl Drive {
    /// The template joint's world rotation, G·W_m·G⁻¹·A·R_t, then turned the shortest way
    /// so its bone points exactly along the motion's bone: where the motion has joints the
    /// map leaves out between the two (CMU's `Neck1`), their turns bend the bone too.
    fn world_rotation(&self, source: &[(Quat, Vec3)], facing: Quat, rest: Quat) -> Quat {
        let turn = facing * source[self.motion].0 * facing.inverse() * self.alignment;
        let world = turn * rest;
        let Some((far, bone)) = self.aim else {
            return world;
        };
        let now = facing * (source[far].1 - source[self.motion].1);
        match ((turn * bone).try_normalize(), now.try_normalize()) {
            (Some(predicted), Some(now)) => Quat::from_rotation_arc(predicted, now) * world,
            _ => world,
        }
    }
}

/// The pairs the retargeting itself needs, by part.
struct Mapped<'a> {
    map: &'a JointMap,
}

impl Mapped<'_> {
    /// The (motion, template) joints of `part`.
    fn get(&self, part: BodyJoint) -> Option<(usize, usize)> {
        self.map
            .pairs
            .iter()
            .find(|p| p.part == Some(part))
            .map(|p| (p.motion, p.template))
    }

    fn require(
        &self,
        part: BodyJoint,
        name: &'static str,
    ) -> Result<(usize, usize), RetargetError> {
        self.get(part).ok_or(RetargetError::Unmapped(name))
    }
}

/// Everything about two skeletons a pose needs to go from one to the other: prepared once,
/// then used for each frame of a clip or of a live stream.
#[derive(Clone)]
pub struct Retargeter {
    target: RestPose,
    /// The motion's rest joint positions.
    source_rest: Vec<Vec3>,
    facing: Quat,
    drivers: Vec<Option<Drive>>,
    /// The (motion, template) hips, and each leg's thigh, knee and ankle.
    hips: (usize, usize),
    legs: Vec<[(usize, usize); 3]>,
    /// The template's leg length over the motion's.
    scale: f32,
}

/// One retargeted pose: every template joint's world rotation and the hips' position.
pub struct RetargetedPose {
    pub world: Vec<Quat>,
    pub hips_at: Vec3,
}

impl Retargeter {
    /// Prepares retargeting from the motion skeleton whose rest joint positions are
    /// `source_rest` onto `template`, through `map`.
    pub fn new(
        source_rest: &[Vec3],
        template: &Skeleton,
        map: &JointMap,
    ) -> Result<Retargeter, RetargetError> {
        let mapped = Mapped { map };
        let hips = mapped.require(BodyJoint::Hips, "hips")?;
        let neck = mapped.require(BodyJoint::Neck, "neck")?;
        let mut legs = Vec::new();
        for side in Side::BOTH {
            legs.push([
                mapped.require(BodyJoint::UpperLeg(side), "thigh")?,
                mapped.require(BodyJoint::LowerLeg(side), "knee")?,
                mapped.require(BodyJoint::Foot(side), "ankle")?,
            ]);
        }
        let target = RestPose::of(template);
        let frame_of = |positions: &[Vec3], pick: fn((usize, usize)) -> usize| {
            let at = |pair: (usize, usize)| positions[pick(pair)];
            body_frame(at(legs[0][0]) - at(legs[1][0]), at(neck) - at(hips))
        };
        let source_frame = frame_of(source_rest, |p| p.0);
        let target_frame = frame_of(&target.positions, |p| p.1);
        let facing = Quat::from_mat3(&(target_frame * source_frame.transpose())).normalize();

        // A part's bone: its mapped child's motion joint and the template's rest bone.
        let bone = |part: BodyJoint| -> Option<(usize, Vec3)> {
            let (_, t) = mapped.get(part)?;
            let (mc, tc) = mapped.get(child_part(part)?)?;
            Some((mc, target.positions[tc] - target.positions[t]))
        };
        let align = |part: BodyJoint| -> Option<Quat> {
            let (m, _) = mapped.get(part)?;
            let (mc, target_bone) = bone(part)?;
            let source = facing * (source_rest[mc] - source_rest[m]);
            (source.length() > 0.0 && target_bone.length() > 0.0)
                .then(|| Quat::from_rotation_arc(target_bone.normalize(), source.normalize()))
        };
        let mut drivers: Vec<Option<Drive>> = vec![None; template.joints.len()];
        for pair in &map.pairs {
            drivers[pair.template] = Some(Drive {
                motion: pair.motion,
                alignment: pair
                    .part
                    .and_then(|part| align(part).or_else(|| parent_part(part).and_then(align)))
                    .unwrap_or(Quat::IDENTITY),
                aim: pair.part.and_then(bone),
            });
        }
        let leg_length = |positions: &[Vec3], pick: fn((usize, usize)) -> usize| {
            legs.iter()
                .map(|[a, b, c]| {
                    positions[pick(*a)].distance(positions[pick(*b)])
                        + positions[pick(*b)].distance(positions[pick(*c)])
                })
                .sum::<f32>()
        };
        let scale = leg_length(&target.positions, |p| p.1)
            / leg_length(source_rest, |p| p.0).max(f32::MIN_POSITIVE);
        Ok(Retargeter {
            target,
            source_rest: source_rest.to_vec(),
            facing,
            drivers,
            hips,
            legs,
            scale,
        })
    }

    /// The template's rest pose.
    pub fn rest(&self) -> &RestPose {
        &self.target
    }

    /// The template's hips joint.
    pub fn hips(&self) -> usize {
        self.hips.1
    }

    /// The template pose for one motion pose, `source` being each motion joint's world
    /// rotation and position. The hips travel as the motion's do, scaled; no ground is
    /// enforced (see [`retarget`] for that).
    pub fn pose(&self, source: &[(Quat, Vec3)]) -> RetargetedPose {
        let target = &self.target;
        let mut world = vec![Quat::IDENTITY; target.rotations.len()];
        for &j in &target.order {
            world[j] = match (self.drivers[j], target.parents[j]) {
                (Some(drive), _) => drive.world_rotation(source, self.facing, target.rotations[j]),
                // Unmapped joints keep their rest rotation relative to their parent.
                (None, Some(p)) => world[p] * target.rotations[p].inverse() * target.rotations[j],
                (None, None) => target.rotations[j],
            };
        }
        let (m, t) = self.hips;
        let travel = self.facing * (source[m].1 - self.source_rest[m]) * self.scale;
        RetargetedPose {
            world,
            hips_at: target.positions[t] + travel,
        }
    }

    /// Each template joint's rotation relative to its parent joint (the root's relative to
    /// the model) in `pose`.
    pub fn local_rotations(&self, pose: &RetargetedPose) -> Vec<Quat> {
        (0..pose.world.len())
            .map(|j| match self.target.parents[j] {
                Some(p) => (pose.world[p].inverse() * pose.world[j]).normalize(),
                None => pose.world[j],
            })
            .collect()
    }

    /// How far the pose's hips have travelled from the template's rest hips.
    pub fn travel(&self, pose: &RetargetedPose) -> Vec3 {
        pose.hips_at - self.target.positions[self.hips.1]
    }

    /// How far the pose's lowest foot is above the template's rest foot height.
    pub fn lowest_foot(&self, pose: &RetargetedPose) -> f32 {
        let placed = self
            .target
            .positions_for(&pose.world, self.hips.1, pose.hips_at);
        self.legs
            .iter()
            .map(|[_, _, (_, foot)]| placed[*foot].y - self.target.positions[*foot].y)
            .fold(f32::INFINITY, f32::min)
    }
}

/// Retargets `motion` onto `template` through `map`, every frame, with the whole motion
/// lifted or lowered so its lowest foot stands at the template's rest foot height.
pub fn retarget(
    motion: &Motion,
    template: &Skeleton,
    map: &JointMap,
) -> Result<Retargeted, RetargetError> {
    if motion.frame_count() == 0 {
        return Err(RetargetError::NoFrames);
    }
    let retargeter = Retargeter::new(&motion.rest_positions(), template, map)?;
    let frames = motion.frame_count();
    let mut local = Vec::with_capacity(frames * template.joints.len());
    let mut hips_positions = Vec::with_capacity(frames);
    let mut lowest_foot = f32::INFINITY;
    for f in 0..frames {
        let pose = retargeter.pose(&motion.world_pose(f));
        local.extend(retargeter.local_rotations(&pose));
        lowest_foot = lowest_foot.min(retargeter.lowest_foot(&pose));
        hips_positions.push(pose.hips_at);
    }
    for p in &mut hips_positions {
        p.y -= lowest_foot;
    }
    Ok(Retargeted {
        frame_time: motion.frame_time,
        facing: retargeter.facing,
        hips: retargeter.hips.1,
        joint_count: template.joints.len(),
        local,
        hips_positions,
    })
}

impl Retargeted {
    /// Every template joint's world rotation and position in frame `f`.
    pub fn world_pose(&self, rest: &RestPose, f: usize) -> (Vec<Quat>, Vec<Vec3>) {
        let locals = self.local_rotations(f);
        let mut world = locals.to_vec();
        for &j in &rest.order {
            if let Some(p) = rest.parents[j] {
                world[j] = world[p] * locals[j];
            }
        }
        let positions = rest.positions_for(&world, self.hips, self.hips_positions[f]);
        (world, positions)
    }
}
