//! A live stream recorded to a BVH file on the character's own skeleton, which the tool and
//! the plugin then read like any other motion. Put a [`MotionRecording`] beside a
//! character's [`MotionStream`]: every frame the stream poses is kept, with the time it
//! came; when the recording is removed (or its entity despawned, or the app exits) the
//! frames are resampled at [`MotionRecording::frames_per_second`] and written, atomically,
//! to its path.
//!
//! The file's skeleton is the template's from its hips down: each joint's offset is its
//! rest offset in model space, and its rotation the turn from its rest, so that the file
//! retargeted onto the same template poses it as the stream did. Where the file cannot be
//! written, the performance is not lost: it goes to the system's temporary folder, and the
//! log says where.

use super::bvh::{JointPose, MotionJoint};
use super::bvh_writer::bvh_text;
use super::retarget::RestPose;
use super::stream::MotionStream;
use crate::core::atomic_file::{Existing, write_atomically};
use bevy::prelude::*;
use std::path::PathBuf;
use std::time::Duration;

/// At most an hour at 60 frames a second is kept (about 150 MB for a 25-joint skeleton);
/// frames after that are not recorded.
pub const MAX_RECORDED_FRAMES: usize = 60 * 60 * 60;

/// Records the stream beside it to `path` (see the module's docs).
#[derive(Component, Debug)]
pub struct MotionRecording {
    pub path: PathBuf,
    /// The written file's frame rate (1 to 1000): the stream's frames, which come when they
    /// come, are resampled at it.
    pub frames_per_second: f32,
    /// The file's skeleton, taken from the stream with its first frame, so that the
    /// recording can be written whatever becomes of the stream.
    skeleton: Option<RecordedSkeleton>,
    /// Each frame kept: when it came, and the file's pose for it.
    frames: Vec<(Duration, Vec<JointPose>)>,
    /// Whether it has held [`MAX_RECORDED_FRAMES`] (and said so).
    full: bool,
}

/// The template's skeleton from its hips down, as the file's joints.
#[derive(Debug)]
struct RecordedSkeleton {
    joints: Vec<MotionJoint>,
    /// Each file joint's template joint.
    template_joints: Vec<usize>,
    /// Each template joint's rest rotation (model space), and the rest pose's hierarchy.
    rest: RestPose,
}

impl RecordedSkeleton {
    fn of(stream: &MotionStream) -> Self {
        let (rest, names) = stream.template();
        // The template's joints from the hips down, parents first.
        let mut template_joints = vec![stream.hips()];
        let mut next = 0;
        while let Some(&joint) = template_joints.get(next) {
            template_joints.extend((0..names.len()).filter(|&c| rest.parent(c) == Some(joint)));
            next += 1;
        }
        let joints = (template_joints.iter().enumerate())
            .map(|(i, &j)| {
                let parent = (rest.parent(j))
                    .and_then(|p| template_joints.iter().position(|&k| k == p))
                    .filter(|_| i > 0);
                MotionJoint {
                    name: names[j].clone(),
                    parent,
                    // The hips' place is their position channels'.
                    offset: match parent {
                        Some(p) => rest.positions[j] - rest.positions[template_joints[p]],
                        None => Vec3::ZERO,
                    },
                    end_site: None,
                }
            })
            .collect();
        RecordedSkeleton {
            joints,
            template_joints,
            rest: rest.clone(),
        }
    }

    /// The file's pose for a template pose: each joint's turn from its rest, in model space,
    /// made local; the hips at `hips`.
    fn frame(&self, local: &[Quat], hips: Vec3) -> Vec<JointPose> {
        let world = self.rest.world_rotations(local);
        let from_rest = |file_joint: usize| {
            let j = self.template_joints[file_joint];
            world[j] * self.rest.rotations[j].inverse()
        };
        (self.joints.iter().enumerate())
            .map(|(i, joint)| match joint.parent {
                None => JointPose {
                    translation: hips,
                    rotation: from_rest(i).normalize(),
                },
                Some(p) => JointPose {
                    translation: joint.offset,
                    rotation: (from_rest(p).inverse() * from_rest(i)).normalize(),
                },
            })
            .collect()
    }
}

impl MotionRecording {
    /// A recording to `path`, at 30 frames a second.
    pub fn to(path: impl Into<PathBuf>) -> Self {
        MotionRecording {
            path: path.into(),
            frames_per_second: 30.0,
            skeleton: None,
            frames: Vec::new(),
            full: false,
        }
    }

    /// How many of the stream's frames it holds.
    pub fn frames(&self) -> usize {
        self.frames.len()
    }

    /// Keeps a frame `stream` posed at `at`: each template joint's rotation relative to its
    /// parent, and the hips' model-space position.
    pub(super) fn add(&mut self, at: Duration, local: &[Quat], hips: Vec3, stream: &MotionStream) {
        if self.frames.len() >= MAX_RECORDED_FRAMES {
            if !self.full {
                warn!(
                    "the recording to {} is full; later frames are not kept",
                    self.path.display()
                );
                self.full = true;
            }
            return;
        }
        let skeleton = self
            .skeleton
            .get_or_insert_with(|| RecordedSkeleton::of(stream));
        self.frames.push((at, skeleton.frame(local, hips)));
    }

    /// The recording as BVH text on the stream's template skeleton, and how many frames the
    /// text holds; `None` where it holds no frame.
    pub fn bvh(&self) -> Option<(String, usize)> {
        let skeleton = self.skeleton.as_ref()?;
        let (first, last) = (self.frames.first()?.0, self.frames.last()?.0);
        let step = 1.0 / self.frames_per_second.clamp(1.0, 1000.0);
        let length = (last - first).as_secs_f32();
        // A whole number of steps should not lose its last frame to rounding.
        let count = (length / step + 1e-3).floor() as usize + 1;
        let mut later = 0;
        let frames: Vec<Vec<JointPose>> = (0..count)
            .map(|f| {
                let at = first + Duration::from_secs_f32(f as f32 * step);
                // The frames either side of `at`, and how far between them it is.
                while later + 1 < self.frames.len() && self.frames[later].0 < at {
                    later += 1;
                }
                let (after_at, after) = &self.frames[later];
                let (before_at, before) = &self.frames[later.saturating_sub(1)];
                let span = after_at.saturating_sub(*before_at).as_secs_f32();
                let t = match span > 0.0 {
                    true => (at.saturating_sub(*before_at).as_secs_f32() / span).min(1.0),
                    false => 1.0,
                };
                (before.iter().zip(after))
                    .map(|(a, b)| JointPose {
                        translation: a.translation.lerp(b.translation, t),
                        rotation: a.rotation.slerp(b.rotation, t),
                    })
                    .collect()
            })
            .collect();
        Some((bvh_text(&skeleton.joints, step, &frames), count))
    }
}

/// Writes a recording as it is removed from its entity (or the entity despawned).
pub(super) fn write_recording(
    removed: On<Remove, MotionRecording>,
    recordings: Query<&MotionRecording>,
) {
    let Ok(recording) = recordings.get(removed.entity) else {
        return;
    };
    let path = &recording.path;
    let Some((text, frames)) = recording.bvh() else {
        info!(
            "the recording to {} holds no frame: nothing written",
            path.display()
        );
        return;
    };
    let Err(e) = write_atomically(path, text.as_bytes(), Existing::Replace) else {
        info!("recorded {frames} frames to {}", path.display());
        return;
    };
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis());
    let name = format!("picture-character-{stamp}-{}.bvh", removed.entity);
    let kept = std::env::temp_dir().join(name);
    match write_atomically(&kept, text.as_bytes(), Existing::Keep) {
        Ok(()) => error!(
            "could not write the recording to {}: {e}; it is kept in {}",
            path.display(),
            kept.display()
        ),
        Err(again) => error!(
            "could not write the recording to {} ({e}) nor to {} ({again})",
            path.display(),
            kept.display()
        ),
    }
}

/// As the app ends, its recordings are finished (written): a world that closes runs no
/// observer of its own.
pub(super) fn finish_recordings_on_exit(
    mut commands: Commands,
    mut exits: MessageReader<AppExit>,
    recordings: Query<Entity, With<MotionRecording>>,
) {
    if exits.read().next().is_some() {
        for entity in &recordings {
            commands.entity(entity).remove::<MotionRecording>();
        }
    }
}
