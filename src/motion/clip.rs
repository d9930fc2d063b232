//! A retargeted motion as a Bevy [`AnimationClip`]: a rotation curve for every joint that
//! moves and a translation curve for the hips, on the joints' [`AnimationTargetId`]s, played
//! by Bevy's `AnimationPlayer` and skinned on the GPU.
//!
//! A joint's target id is made from its name alone ([`joint_target`]), so whatever spawns
//! the character's joint entities (the plugin, or a glTF scene of the same skeleton) gives
//! each the id of its name.

use super::bvh::Motion;
use super::mapping::{JointMapOverrides, MappingError, map_joints};
use super::retarget::{RetargetError, Retargeted, retarget};
use crate::core::template::{Skeleton, TemplateModel};
use bevy::animation::{AnimationTargetId, animated_field};
use bevy::prelude::*;
use thiserror::Error;

/// Why a motion could not be made a clip for a template.
#[derive(Debug, Error)]
pub enum ClipError {
    #[error("the template has no skeleton to animate: it is a rigid object")]
    Rigid,
    #[error("joint map: {0}")]
    Mapping(#[from] MappingError),
    #[error("retargeting: {0}")]
    Retarget(#[from] RetargetError),
}

/// The whole way from a motion to a clip for `template`: joints mapped (with `overrides`),
/// the motion retargeted, the clip built.
pub fn clip_for_template(
    motion: &Motion,
    template: &TemplateModel,
    overrides: &JointMapOverrides,
) -> Result<AnimationClip, ClipError> {
    let skeleton = template.skeleton.as_ref().ok_or(ClipError::Rigid)?;
    let map = map_joints(
        &motion.skeleton(),
        skeleton,
        template.skin.as_ref(),
        overrides,
    )?;
    let moved = retarget(motion, skeleton, &map)?;
    Ok(animation_clip(&moved, skeleton))
}

/// A rotation that changes less than this over the whole motion is left unanimated.
const STILL: f32 = 1e-5;

/// The animation target id of the joint called `name`.
pub fn joint_target(name: &str) -> AnimationTargetId {
    AnimationTargetId::from_name(&Name::new(name.to_owned()))
}

/// The clip of `moved` on `skeleton` (the skeleton it was retargeted to).
pub fn animation_clip(moved: &Retargeted, skeleton: &Skeleton) -> AnimationClip {
    let frames = moved.frame_count();
    let duration = moved.frame_time * frames.saturating_sub(1) as f32;
    // A clip needs a span: a single frame is held for one frame time.
    let span = Interval::new(0.0, duration.max(moved.frame_time)).expect("a positive span");
    let mut clip = AnimationClip::default();
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let rotations: Vec<Quat> = sampled(frames, |f| moved.local_rotations(f)[j]);
        let first = rotations[0];
        if rotations.iter().all(|q| q.angle_between(first) < STILL) && j != moved.hips {
            continue;
        }
        clip.add_curve_to_target(
            joint_target(&joint.name),
            AnimatableCurve::new(
                animated_field!(Transform::rotation),
                SampleAutoCurve::new(span, rotations).expect("two samples or more"),
            ),
        );
    }
    // The hips' translation, in its parent joint's frame (which stays at rest).
    let hips = &skeleton.joints[moved.hips];
    let to_parent = hips
        .parent
        .map_or(Mat4::IDENTITY, |p| skeleton.joints[p].rest.inverse());
    let translations = sampled(frames, |f| {
        to_parent.transform_point3(moved.hips_position(f))
    });
    clip.add_curve_to_target(
        joint_target(&hips.name),
        AnimatableCurve::new(
            animated_field!(Transform::translation),
            SampleAutoCurve::new(span, translations).expect("two samples or more"),
        ),
    );
    clip
}

/// One sample a frame, and at least two (a single frame is held).
fn sampled<T>(frames: usize, sample: impl Fn(usize) -> T) -> Vec<T> {
    (0..frames.max(2))
        .map(|f| sample(f.min(frames - 1)))
        .collect()
}
