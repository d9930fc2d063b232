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

/// Whether a clip carries the character along the capture's path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RootMotion {
    /// The hips travel as captured.
    #[default]
    Travel,
    /// The motion plays on the spot ([`JointCurves::in_place`]).
    InPlace,
}

/// The whole way from a motion to a clip for `template`: joints mapped (with `overrides`),
/// the motion retargeted, the clip built.
pub fn clip_for_template(
    motion: &Motion,
    template: &TemplateModel,
    overrides: &JointMapOverrides,
    root: RootMotion,
) -> Result<AnimationClip, ClipError> {
    let moved = retarget_onto(motion, template, overrides)?;
    let skeleton = template.skeleton.as_ref().ok_or(ClipError::Rigid)?;
    Ok(clip_of(&moved, skeleton, root))
}

/// The clip of a motion retargeted onto `skeleton`.
pub fn clip_of(moved: &Retargeted, skeleton: &Skeleton, root: RootMotion) -> AnimationClip {
    let curves = JointCurves::of(moved, skeleton);
    let curves = match root {
        RootMotion::Travel => curves,
        RootMotion::InPlace => curves.in_place(),
    };
    animation_clip(curves, skeleton)
}

/// `motion` retargeted onto `template`'s skeleton, its joints mapped (with `overrides`).
pub fn retarget_onto(
    motion: &Motion,
    template: &TemplateModel,
    overrides: &JointMapOverrides,
) -> Result<Retargeted, ClipError> {
    let skeleton = template.skeleton.as_ref().ok_or(ClipError::Rigid)?;
    let map = map_joints(
        &motion.skeleton(),
        skeleton,
        template.skin.as_ref(),
        overrides,
    )?;
    Ok(retarget(motion, skeleton, &map)?)
}

/// A rotation that changes less than this over the whole motion is left unanimated.
const STILL: f32 = 1e-5;

/// The animation target id of the joint called `name`.
pub fn joint_target(name: &str) -> AnimationTargetId {
    AnimationTargetId::from_name(&Name::new(name.to_owned()))
}

/// A retargeted motion's key frames, joint by joint: what a clip (or a glTF animation) of it
/// animates.
#[derive(Clone, Debug)]
pub struct JointCurves {
    /// Each key's time (seconds): one a frame, and at least two (a single frame is held for
    /// one frame time).
    pub times: Vec<f32>,
    /// The joints that turn, each with its rotation (relative to its parent joint) at every
    /// key; joints that stay still are left out.
    pub rotations: Vec<(usize, Vec<Quat>)>,
    /// The hips joint and its translation in its parent joint's frame at every key.
    pub hips: (usize, Vec<Vec3>),
}

impl JointCurves {
    /// The curves of `moved` on `skeleton` (the skeleton it was retargeted to).
    pub fn of(moved: &Retargeted, skeleton: &Skeleton) -> JointCurves {
        let frames = moved.frame_count();
        let times = (0..frames.max(2))
            .map(|k| k as f32 * moved.frame_time)
            .collect();
        let rotations = (0..skeleton.joints.len())
            .filter_map(|j| {
                let rotations: Vec<Quat> = sampled(frames, |f| moved.local_rotations(f)[j]);
                let first = rotations[0];
                let still = rotations.iter().all(|q| q.angle_between(first) < STILL);
                (!still || j == moved.hips).then_some((j, rotations))
            })
            .collect();
        // The hips' parent joint stays at rest, so its rest frame is the one to express them in.
        let to_parent = skeleton.joints[moved.hips]
            .parent
            .map_or(Mat4::IDENTITY, |p| skeleton.joints[p].rest.inverse());
        let translations = sampled(frames, |f| {
            to_parent.transform_point3(moved.hips_position(f))
        });
        JointCurves {
            times,
            rotations,
            hips: (moved.hips, translations),
        }
    }

    /// The last key's time: the motion's length.
    pub fn duration(&self) -> f32 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The motion played on the spot: the hips' steady travel over the ground from the first
    /// key to the last taken away (their sway, bounce and rise kept), so that a walk loops
    /// where the character stands instead of leaving it.
    pub fn in_place(mut self) -> JointCurves {
        let translations = &mut self.hips.1;
        let (Some(&first), Some(&last)) = (translations.first(), translations.last()) else {
            return self;
        };
        // Only the travel over the ground: a motion that ends higher or lower than it began
        // (sitting down, climbing) keeps its rise.
        let travel = (last - first).with_y(0.0);
        let steps = (translations.len() - 1).max(1) as f32;
        for (k, t) in translations.iter_mut().enumerate() {
            *t -= travel * (k as f32 / steps);
        }
        self
    }
}

/// The clip that plays `curves` on `skeleton`'s joints (the skeleton they were made for).
pub fn animation_clip(curves: JointCurves, skeleton: &Skeleton) -> AnimationClip {
    let span = Interval::new(0.0, curves.duration()).expect("a positive span");
    let mut clip = AnimationClip::default();
    for (j, rotations) in curves.rotations {
        clip.add_curve_to_target(
            joint_target(&skeleton.joints[j].name),
            AnimatableCurve::new(
                animated_field!(Transform::rotation),
                SampleAutoCurve::new(span, rotations).expect("two samples or more"),
            ),
        );
    }
    let (hips, translations) = curves.hips;
    clip.add_curve_to_target(
        joint_target(&skeleton.joints[hips].name),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_place_takes_away_the_travel_and_keeps_the_sway() {
        // Hips walking 1 m along z over four keys while swaying side to side.
        let hips: Vec<Vec3> = (0..5)
            .map(|k| Vec3::new(if k % 2 == 0 { 0.05 } else { -0.05 }, 1.0, k as f32 * 0.25))
            .collect();
        let curves = JointCurves {
            times: (0..5).map(|k| k as f32 * 0.1).collect(),
            rotations: Vec::new(),
            hips: (0, hips.clone()),
        };
        let still = curves.in_place().hips.1;
        assert!(still[4].abs_diff_eq(still[0], 1e-6), "{still:?}");
        for (moved, kept) in hips.iter().zip(&still) {
            assert_eq!(moved.x, kept.x, "the sway stays");
            assert_eq!(moved.y, kept.y);
        }
        assert!(still.iter().all(|p| p.z.abs() < 1e-6));
    }
}
