//! Motion capture at run time: a [`MotionStream`] on a character is fed the frames of a live
//! source (a capture suit, a network feed) as they come, in the source skeleton's joint
//! order; each update the newest frame is retargeted ([`Retargeter`]) and poses the
//! character's joints — the same joints, by name, that its clips drive.
//!
//! A clip is known whole, so its feet are stood on the ground by its lowest foot over all
//! its frames; a stream's are by the lowest its feet have gone so far (the first frame's, at
//! first), so that a jump leaves the ground. And the performer may stand anywhere in the
//! capture's space: the character starts where it stands, and travels as the performer does
//! from where the first frame found them.

use super::bvh::{JointPose, Motion, MotionJoint, world_pose};
use super::live::feed_live_streams;
use super::mapping::JointMap;
use super::retarget::{RetargetError, Retargeter};
use crate::core::template::Skeleton;
use bevy::prelude::*;

/// A live source of frames for the character below this entity.
#[derive(Component)]
pub struct MotionStream {
    source: Vec<MotionJoint>,
    retargeter: Retargeter,
    /// The template's joint names, in its order.
    names: Vec<String>,
    /// From model space to the hips' parent joint's frame (at rest).
    to_hips_parent: Mat4,
    newest: Option<Vec<JointPose>>,
    /// The lowest the feet have gone, above the template's rest foot height: its ground.
    lowest_foot: f32,
    /// The travel over the ground the first frame found the performer at.
    start: Option<Vec3>,
}

impl MotionStream {
    /// A stream whose frames come on `source`'s skeleton (its poses are not used), to drive
    /// `template`'s joints through `map`.
    pub fn new(
        source: &Motion,
        template: &Skeleton,
        map: &JointMap,
    ) -> Result<Self, RetargetError> {
        let retargeter = Retargeter::new(&source.rest_positions(), template, map)?;
        let hips = &template.joints[retargeter.hips()];
        Ok(MotionStream {
            source: source.joints.clone(),
            to_hips_parent: hips
                .parent
                .map_or(Mat4::IDENTITY, |p| template.joints[p].rest.inverse()),
            names: template.joints.iter().map(|j| j.name.clone()).collect(),
            retargeter,
            newest: None,
            lowest_foot: f32::INFINITY,
            start: None,
        })
    }

    /// Hands the stream a frame: each source joint's local pose, in the source's joint
    /// order. Frames that arrive faster than updates replace one another: the newest wins.
    pub fn push(&mut self, frame: Vec<JointPose>) {
        if frame.len() == self.source.len() {
            self.newest = Some(frame);
        } else {
            warn!(
                "a motion stream frame has {} joints; its skeleton has {}: dropped",
                frame.len(),
                self.source.len()
            );
        }
    }
}

/// Registers the systems that feed streams from live sources ([`super::live`]) and pose
/// streamed characters.
#[derive(Default)]
pub struct MotionStreamPlugin;

impl Plugin for MotionStreamPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Update, (feed_live_streams, drive_streams).chain());
    }
}

/// Poses every streamed character from its newest frame.
fn drive_streams(
    mut streams: Query<(Entity, &mut MotionStream)>,
    children: Query<&Children>,
    names: Query<&Name>,
    mut transforms: Query<&mut Transform>,
) {
    for (character, mut stream) in &mut streams {
        let Some(frame) = stream.newest.take() else {
            continue;
        };
        let mut pose = stream.retargeter.pose(&world_pose(&stream.source, &frame));
        let lowest_foot = stream.lowest_foot.min(stream.retargeter.lowest_foot(&pose));
        let travel = stream.retargeter.travel(&pose).with_y(0.0);
        let start = *stream.start.get_or_insert(travel);
        stream.lowest_foot = lowest_foot;
        pose.hips_at -= start + Vec3::Y * lowest_foot;
        let local = stream.retargeter.local_rotations(&pose);
        let hips = stream.retargeter.hips();
        for joint in children.iter_descendants(character) {
            let Ok(name) = names.get(joint) else {
                continue;
            };
            let Some(j) = stream.names.iter().position(|n| n == name.as_str()) else {
                continue;
            };
            if let Ok(mut transform) = transforms.get_mut(joint) {
                transform.rotation = local[j];
                if j == hips {
                    transform.translation = stream.to_hips_parent.transform_point3(pose.hips_at);
                }
            }
        }
    }
}
