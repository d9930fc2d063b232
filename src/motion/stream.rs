//! Motion capture at run time: a [`MotionStream`] on a character is fed the frames of a live
//! source (a capture suit, a network feed) as they come, in the source skeleton's joint
//! order; each frame the newest is retargeted ([`StreamRetargeting`]) and poses the
//! character's joints — the same joints, by name, that its clips drive. A source may
//! retarget its frames itself, on its own thread, and hand the stream poses.
//!
//! A clip is known whole, so its feet are stood on the ground by its lowest foot over all
//! its frames; a stream's are by the lowest its feet have gone so far (the first frame's, at
//! first), so that a jump leaves the ground. And the performer may stand anywhere in the
//! capture's space: the character starts where it stands, and travels as the performer does
//! from where the first frame found them.
//!
//! The stream poses the joints after the clips have (in `PostUpdate`, after Bevy's
//! animation), so a live performer takes a character over from whatever it plays. A stream
//! that stops leaves the character in its last pose for [`MotionStream::hold`], then eases
//! it back over [`MotionStream::ease`] into its clip, which played on beneath all along
//! (and the joints no clip moves into their rest).

use super::bvh::{JointPose, MotionJoint, rest_positions, skeleton_of, world_pose};
use super::live::add_feeds;
use super::mapping::{JointMap, JointMapOverrides, MappingError, map_joints};
use super::record::{MotionRecording, finish_recordings_on_exit, write_recording};
use super::retarget::{RestPose, RetargetError, Retargeter};
use crate::core::template::{Skeleton, SkinWeights};
use bevy::app::AnimationSystems;
use bevy::prelude::*;
use bevy::transform::TransformSystems;
use std::time::Duration;
use thiserror::Error;

/// Frames of a source skeleton made poses of a template: retargeted ([`Retargeter`]), stood
/// on the stream's ground and started where the character stands. A [`MotionStream`] holds
/// one for the frames handed to it; a live source may hold its own, to retarget on its
/// reading thread, off the frame.
#[derive(Clone)]
pub struct StreamRetargeting {
    source: Vec<MotionJoint>,
    retargeter: Retargeter,
    /// The lowest the feet have gone, above the template's rest foot height: its ground.
    lowest_foot: f32,
    /// The travel over the ground the first frame found the performer at.
    start: Option<Vec3>,
}

/// One frame made a pose of the template: each template joint's rotation relative to its
/// parent, and the hips' model-space position.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamPose {
    pub local: Vec<Quat>,
    pub hips_at: Vec3,
}

impl StreamRetargeting {
    /// Frames on the `source` skeleton made poses of `template` through `map`.
    pub fn new(
        source: &[MotionJoint],
        template: &Skeleton,
        map: &JointMap,
    ) -> Result<Self, RetargetError> {
        Ok(StreamRetargeting {
            source: source.to_vec(),
            retargeter: Retargeter::new(&rest_positions(source), template, map)?,
            lowest_foot: f32::INFINITY,
            start: None,
        })
    }

    /// `frame` (each source joint's local pose, in the source's order) as the template's
    /// pose.
    pub fn pose(&mut self, frame: &[JointPose]) -> StreamPose {
        let retargeter = &self.retargeter;
        let mut pose = retargeter.pose(&world_pose(&self.source, frame));
        let lowest_foot = self.lowest_foot.min(retargeter.lowest_foot(&pose));
        let travel = retargeter.travel(&pose).with_y(0.0);
        let start = *self.start.get_or_insert(travel);
        self.lowest_foot = lowest_foot;
        pose.hips_at -= start + Vec3::Y * lowest_foot;
        StreamPose {
            local: retargeter.local_rotations(&pose),
            hips_at: pose.hips_at,
        }
    }

    /// Carries on from `old`'s ground and start (a performer's new avatar, on the same
    /// template).
    pub fn continue_from(&mut self, old: &StreamRetargeting) {
        self.lowest_foot = old.lowest_foot;
        self.start = old.start;
    }
}

/// A live source of frames for the character below this entity.
#[derive(Component)]
pub struct MotionStream {
    retargeting: StreamRetargeting,
    /// The template's joint names, in its order.
    names: Vec<String>,
    /// From model space to the hips' parent joint's frame (at rest).
    to_hips_parent: Mat4,
    newest: Option<Incoming>,
    /// The last frame's pose of the character, and when it came.
    held: Option<HeldPose>,
    /// How much of the held pose the joints take this frame; `None` where they are left to
    /// the clip.
    weight: Option<f32>,
    /// Whether the character's joints were found and linked to the stream ([`StreamJoint`]).
    linked: bool,
    /// Each template joint's rest rotation relative to its parent, and the hips' rest
    /// translation: what the character eases back to where no clip moves a joint.
    rest: (Vec<Quat>, Vec3),
    /// How long the last pose is held after the stream stops.
    pub hold: Duration,
    /// How long the character then takes to ease back into its clip.
    pub ease: Duration,
}

/// The newest of what a stream was handed.
enum Incoming {
    /// A frame of the source skeleton, to retarget.
    Frame(Vec<JointPose>),
    /// A frame retargeted already.
    Posed(StreamPose),
}

/// The pose the last frame gave, kept for the frames after it.
#[derive(Clone)]
struct HeldPose {
    /// Each template joint's rotation relative to its parent.
    local: Vec<Quat>,
    /// The hips' translation in their parent's frame.
    hips: Vec3,
    came: Duration,
    /// Whether the character has eased all the way back from it.
    released: bool,
}

impl MotionStream {
    /// A stream whose frames come on the `source` skeleton, to drive `template`'s joints
    /// through `map`.
    pub fn new(
        source: &[MotionJoint],
        template: &Skeleton,
        map: &JointMap,
    ) -> Result<Self, RetargetError> {
        Ok(MotionStream::of(
            StreamRetargeting::new(source, template, map)?,
            template,
        ))
    }

    /// A stream driving `template`'s joints with `retargeting`'s poses (`retargeting` being
    /// made for `template`, as [`StreamTarget`]'s are).
    pub(crate) fn of(retargeting: StreamRetargeting, template: &Skeleton) -> Self {
        let hips = &template.joints[retargeting.retargeter.hips()];
        let to_hips_parent = hips
            .parent
            .map_or(Mat4::IDENTITY, |p| template.joints[p].rest.inverse());
        let rest_local = (template.joints.iter())
            .map(|joint| {
                let parent = joint
                    .parent
                    .map_or(Mat4::IDENTITY, |p| template.joints[p].rest);
                let (_, rotation, _) =
                    (parent.inverse() * joint.rest).to_scale_rotation_translation();
                rotation.normalize()
            })
            .collect();
        let rest_hips = to_hips_parent.transform_point3(hips.rest.w_axis.truncate());
        MotionStream {
            retargeting,
            to_hips_parent,
            rest: (rest_local, rest_hips),
            names: template.joints.iter().map(|j| j.name.clone()).collect(),
            newest: None,
            held: None,
            weight: None,
            linked: false,
            hold: Duration::from_secs(1),
            ease: Duration::from_millis(500),
        }
    }

    /// Hands the stream a frame: each source joint's local pose, in the source's joint
    /// order. Frames that arrive faster than updates replace one another: the newest wins.
    pub fn push(&mut self, frame: Vec<JointPose>) {
        let joints = self.retargeting.source.len();
        if frame.len() == joints {
            self.newest = Some(Incoming::Frame(frame));
        } else {
            warn!(
                "a motion stream frame has {} joints; its skeleton has {joints}: dropped",
                frame.len()
            );
        }
    }

    /// Hands the stream a frame retargeted already (by a [`StreamRetargeting`] onto the
    /// same template, on another thread): the newest wins.
    pub fn push_posed(&mut self, pose: StreamPose) {
        if pose.local.len() == self.names.len() {
            self.newest = Some(Incoming::Posed(pose));
        } else {
            warn!(
                "a posed motion stream frame has {} joints; the template has {}: dropped",
                pose.local.len(),
                self.names.len()
            );
        }
    }

    /// Carries on from `old`, a stream of another skeleton driving the same character (a
    /// performer's new avatar): its settings, its held pose and its joints, and the ground
    /// and start of the frames it retargeted itself (a source that hands it poses keeps
    /// those on its own side).
    pub fn continue_from(&mut self, old: &MotionStream) {
        self.hold = old.hold;
        self.ease = old.ease;
        self.retargeting.continue_from(&old.retargeting);
        if self.names == old.names {
            self.held = old.held.clone();
            self.linked = old.linked;
        }
    }

    /// The template's rest pose, and its joints' names.
    pub fn template(&self) -> (&RestPose, &[String]) {
        (self.retargeting.retargeter.rest(), &self.names)
    }

    /// The template's hips joint.
    pub fn hips(&self) -> usize {
        self.retargeting.retargeter.hips()
    }

    /// How much of the held pose is laid over the clip at `now`: all of it until
    /// [`Self::hold`] after the last frame, then less and less, smoothly, to none after
    /// [`Self::ease`] more.
    fn weight(&self, held: &HeldPose, now: Duration) -> f32 {
        let quiet = now.saturating_sub(held.came);
        let Some(easing) = quiet.checked_sub(self.hold) else {
            return 1.0;
        };
        let t = (easing.as_secs_f32() / self.ease.as_secs_f32().max(1e-6)).min(1.0);
        1.0 - t * t * (3.0 - 2.0 * t)
    }

    /// Takes the newest frame, if one came, and says how much of the held pose the joints
    /// take this frame.
    fn advance(&mut self, now: Duration, recording: Option<Mut<MotionRecording>>) {
        if let Some(incoming) = self.newest.take() {
            let StreamPose { local, hips_at } = match incoming {
                Incoming::Frame(frame) => self.retargeting.pose(&frame),
                Incoming::Posed(pose) => pose,
            };
            if let Some(mut recording) = recording {
                recording.add(now, &local, hips_at, self);
            }
            let hips = self.to_hips_parent.transform_point3(hips_at);
            self.held = Some(HeldPose {
                local,
                hips,
                came: now,
                released: false,
            });
        }
        let weight = self.held.as_ref().map(|held| self.weight(held, now));
        let Some(held) = &mut self.held else {
            return;
        };
        self.weight = match weight {
            // Eased all the way back: the joints are given their clip's pose or their rest
            // this once, and are left to the clip from then on.
            Some(weight) if weight <= 0.0 && held.released => None,
            weight => weight,
        };
        held.released = weight.is_some_and(|w| w <= 0.0);
    }

    /// Whether the character eases back into its clip at `now`: its joints are given their
    /// rest before the clip poses them, so that what the clip leaves alone eases back to
    /// it.
    fn easing(&self, now: Duration) -> bool {
        (self.held.as_ref()).is_some_and(|held| !held.released && self.weight(held, now) < 1.0)
    }

    /// Template joint `j`'s rest.
    fn unpose(&self, j: usize, transform: &mut Transform) {
        let (rest_local, rest_hips) = &self.rest;
        transform.rotation = rest_local[j];
        if j == self.hips() {
            transform.translation = *rest_hips;
        }
    }

    /// Poses template joint `j`'s `transform` with the held pose, as much of it as this
    /// frame's weight says, over what the clip (or the rest) made of it.
    fn pose(&self, j: usize, transform: &mut Transform) {
        let (Some(held), Some(weight)) = (&self.held, self.weight) else {
            return;
        };
        let is_hips = j == self.hips();
        if weight >= 1.0 {
            transform.rotation = held.local[j];
            if is_hips {
                transform.translation = held.hips;
            }
            return;
        }
        transform.rotation = transform.rotation.slerp(held.local[j], weight);
        if is_hips {
            transform.translation = transform.translation.lerp(held.hips, weight);
        }
    }
}

/// On a joint below a streamed character: which stream poses it, as which template joint.
#[derive(Component, Clone, Copy, Debug)]
pub struct StreamJoint {
    pub stream: Entity,
    pub joint: usize,
}

/// The character a stream is to drive, for sources whose skeleton is known only once they
/// send (VMC's performer): its skeleton, the skin that helps recognise its body parts, and
/// any pairs of the joint map to change.
#[derive(Clone, Debug)]
pub struct StreamTarget {
    pub skeleton: Skeleton,
    pub skin: Option<SkinWeights>,
    pub overrides: JointMapOverrides,
}

/// Why a stream's skeleton cannot drive a character.
#[derive(Debug, Error)]
pub enum StreamError {
    #[error(transparent)]
    Mapping(#[from] MappingError),
    #[error(transparent)]
    Retarget(#[from] RetargetError),
}

impl StreamTarget {
    /// A stream of frames on `source`'s skeleton driving this character, through the
    /// joint map made as for motion files.
    pub fn stream(&self, source: &[MotionJoint]) -> Result<MotionStream, StreamError> {
        Ok(MotionStream::of(self.retargeting(source)?, &self.skeleton))
    }

    /// Frames on `source`'s skeleton made poses of this character, through the joint map
    /// made as for motion files.
    pub fn retargeting(&self, source: &[MotionJoint]) -> Result<StreamRetargeting, StreamError> {
        let map = map_joints(
            &skeleton_of(source),
            &self.skeleton,
            self.skin.as_ref(),
            &self.overrides,
        )?;
        Ok(StreamRetargeting::new(source, &self.skeleton, &map)?)
    }
}

/// Registers the systems that feed streams from live sources ([`super::live`]), pose
/// streamed characters and record them ([`super::record`]).
#[derive(Default)]
pub struct MotionStreamPlugin;

impl Plugin for MotionStreamPlugin {
    fn build(&self, app: &mut App) {
        add_feeds(app);
        app.add_systems(
            PostUpdate,
            (
                (link_stream_joints, unpose_easing_joints)
                    .chain()
                    .before(AnimationSystems),
                (advance_streams, pose_stream_joints)
                    .chain()
                    .after(AnimationSystems)
                    .before(TransformSystems::Propagate),
            ),
        )
        .add_systems(Last, finish_recordings_on_exit)
        .add_observer(write_recording);
    }
}

/// Links each new stream's template joints, found by name below its character, to it; and
/// a stream's again where named entities were spawned below its character (its model
/// spawned again, say).
fn link_stream_joints(
    mut commands: Commands,
    mut streams: Query<(Entity, &mut MotionStream)>,
    children: Query<&Children>,
    parents: Query<&ChildOf>,
    names: Query<&Name>,
    named: Query<Entity, Added<Name>>,
) {
    let respawned: Vec<Entity> = (named.iter())
        .flat_map(|entity| parents.iter_ancestors(entity))
        .filter(|&ancestor| streams.contains(ancestor))
        .collect();
    for (character, mut stream) in &mut streams {
        if stream.linked && !respawned.contains(&character) {
            continue;
        }
        let hips = stream.hips();
        for entity in children.iter_descendants(character) {
            let Ok(name) = names.get(entity) else {
                continue;
            };
            if let Some(joint) = stream.names.iter().position(|n| n == name.as_str()) {
                let link = StreamJoint {
                    stream: character,
                    joint,
                };
                commands.entity(entity).insert(link);
                // Linked once the hips are: those the stream moves the character by.
                stream.linked |= joint == hips;
            }
        }
    }
}

/// Gives the joints of every character easing back into its clip their rest, before the
/// clip poses them.
fn unpose_easing_joints(
    time: Res<Time<Real>>,
    streams: Query<&MotionStream>,
    mut joints: Query<(&StreamJoint, &mut Transform)>,
) {
    let now = time.elapsed();
    joints.par_iter_mut().for_each(|(link, mut transform)| {
        if let Ok(stream) = streams.get(link.stream)
            && stream.easing(now)
        {
            stream.unpose(link.joint, &mut transform);
        }
    });
}

/// Retargets every stream's newest frame, where one came, on the task pool's threads.
fn advance_streams(
    time: Res<Time<Real>>,
    mut streams: Query<(&mut MotionStream, Option<&mut MotionRecording>)>,
) {
    let now = time.elapsed();
    streams
        .par_iter_mut()
        .for_each(|(mut stream, recording)| stream.advance(now, recording));
}

/// Poses every streamed joint from its stream's held pose, on the task pool's threads (as
/// Bevy's animation poses its targets).
fn pose_stream_joints(
    streams: Query<&MotionStream>,
    mut joints: Query<(&StreamJoint, &mut Transform)>,
) {
    joints.par_iter_mut().for_each(|(link, mut transform)| {
        // Only what is posed is touched: a joint left to its clip is not marked changed.
        if let Ok(stream) = streams.get(link.stream)
            && stream.weight.is_some()
        {
            stream.pose(link.joint, &mut transform);
        }
    });
}
