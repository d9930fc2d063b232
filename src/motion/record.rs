//! A live stream recorded to a BVH file on the character's own skeleton, which the tool and
//! the plugin then read like any other motion. Put a [`MotionRecording`] beside a
//! character's [`MotionStream`]: every frame the stream poses is kept, with the time it
//! came; when the recording is removed (or its entity despawned) the frames are resampled
//! at [`MotionRecording::frames_per_second`] and written, atomically, to its path.
//!
//! The file's skeleton is the template's from its hips down: each joint's offset is its
//! rest offset in model space, and its rotation the turn from its rest, so that the file
//! retargeted onto the same template poses it as the stream did. Where the file cannot be
//! written, the performance is not lost: it goes to the system's temporary folder, and the
//! log says where.

use super::bvh::{JointPose, MotionJoint};
use super::bvh_writer::bvh_text;
use super::stream::MotionStream;
use crate::core::atomic_file::{Existing, write_atomically};
use bevy::prelude::*;
use std::path::PathBuf;
use std::time::Duration;

/// At most an hour at 60 frames a second is kept (about 80 MB for a 25-joint skeleton);
/// frames after that are not recorded.
pub const MAX_RECORDED_FRAMES: usize = 60 * 60 * 60;

/// Records the stream beside it to `path` (see the module's docs).
#[derive(Component, Debug)]
pub struct MotionRecording {
    pub path: PathBuf,
    /// The written file's frame rate: the stream's frames, which come when they come, are
    /// resampled at it.
    pub frames_per_second: f32,
    samples: Vec<Sample>,
    /// Whether it has held [`MAX_RECORDED_FRAMES`] (and said so).
    full: bool,
}

/// One frame the stream posed: when, each template joint's rotation relative to its parent,
/// and the hips' model-space position.
#[derive(Debug)]
struct Sample {
    at: Duration,
    local: Vec<Quat>,
    hips: Vec3,
}

impl MotionRecording {
    /// A recording to `path`, at 30 frames a second.
    pub fn to(path: impl Into<PathBuf>) -> Self {
        MotionRecording {
            path: path.into(),
            frames_per_second: 30.0,
            samples: Vec::new(),
            full: false,
        }
    }

    /// How many of the stream's frames it holds.
    pub fn frames(&self) -> usize {
        self.samples.len()
    }

    pub(super) fn add(&mut self, at: Duration, local: &[Quat], hips: Vec3) {
        if self.samples.len() >= MAX_RECORDED_FRAMES {
            if !self.full {
                warn!(
                    "the recording to {} is full; later frames are not kept",
                    self.path.display()
                );
                self.full = true;
            }
            return;
        }
        self.samples.push(Sample {
            at,
            local: local.to_vec(),
            hips,
        });
    }

    /// The recording as BVH text on `stream`'s template skeleton; `None` where it holds no
    /// frame.
    pub fn bvh(&self, stream: &MotionStream) -> Option<String> {
        let (first, last) = (self.samples.first()?, self.samples.last()?);
        let (rest, names) = stream.template();
        let hips = stream.hips();
        // The template's joints from the hips down, parents first.
        let mut kept = vec![hips];
        let mut next = 0;
        while let Some(&joint) = kept.get(next) {
            kept.extend((0..names.len()).filter(|&c| rest.parent(c) == Some(joint)));
            next += 1;
        }
        let joints: Vec<MotionJoint> = (kept.iter().enumerate())
            .map(|(i, &j)| MotionJoint {
                name: names[j].clone(),
                parent: (i > 0).then(|| {
                    let parent = rest.parent(j).expect("a joint below the hips");
                    kept.iter().position(|&k| k == parent).expect("kept first")
                }),
                offset: match i {
                    0 => Vec3::ZERO,
                    _ => rest.positions[j] - rest.positions[rest.parent(j).unwrap_or(j)],
                },
                end_site: None,
            })
            .collect();
        // Each sample as the file's frame: turns from the rest, in model space, made local.
        let as_frame = |sample: &Sample| -> Vec<JointPose> {
            let world = rest.world_rotations(&sample.local);
            let from_rest = |j: usize| world[j] * rest.rotations[j].inverse();
            (kept.iter().zip(&joints))
                .map(|(&j, joint)| match joint.parent {
                    None => JointPose {
                        translation: sample.hips,
                        rotation: from_rest(j).normalize(),
                    },
                    Some(p) => JointPose {
                        translation: joint.offset,
                        rotation: (from_rest(kept[p]).inverse() * from_rest(j)).normalize(),
                    },
                })
                .collect()
        };
        let step = 1.0 / self.frames_per_second.max(1.0);
        let length = (last.at - first.at).as_secs_f32();
        // A whole number of steps should not lose its last frame to rounding.
        let count = (length / step + 1e-3).floor() as usize + 1;
        let mut later = 0;
        let frames: Vec<Vec<JointPose>> = (0..count)
            .map(|f| {
                let at = first.at + Duration::from_secs_f32(f as f32 * step);
                // The samples either side of `at`, and how far between them it is.
                while later + 1 < self.samples.len() && self.samples[later].at < at {
                    later += 1;
                }
                let after = &self.samples[later];
                let before = &self.samples[later.saturating_sub(1)];
                let span = (after.at.saturating_sub(before.at)).as_secs_f32();
                let t = match span > 0.0 {
                    true => ((at.saturating_sub(before.at)).as_secs_f32() / span).min(1.0),
                    false => 1.0,
                };
                let (a, b) = (as_frame(before), as_frame(after));
                (a.iter().zip(&b))
                    .map(|(a, b)| JointPose {
                        translation: a.translation.lerp(b.translation, t),
                        rotation: a.rotation.slerp(b.rotation, t),
                    })
                    .collect()
            })
            .collect();
        Some(bvh_text(&joints, step, &frames))
    }
}

/// Writes a recording as it is removed from its stream's entity (or the entity despawned).
pub(super) fn write_recording(
    removed: On<Remove, MotionRecording>,
    recordings: Query<(&MotionRecording, &MotionStream)>,
) {
    let Ok((recording, stream)) = recordings.get(removed.entity) else {
        return;
    };
    let Some(text) = recording.bvh(stream) else {
        info!(
            "the recording to {} holds no frame: nothing written",
            recording.path.display()
        );
        return;
    };
    let path = &recording.path;
    match write_atomically(path, text.as_bytes(), Existing::Replace) {
        Ok(()) => info!(
            "recorded {} frames to {}",
            recording.frames(),
            path.display()
        ),
        Err(e) => {
            let stamp = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_millis());
            let kept = std::env::temp_dir().join(format!("picture-character-{stamp}.bvh"));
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
    }
}
