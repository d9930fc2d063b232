//! The performer as a VMC stream shows them: the newest pose of each humanoid bone, and the
//! skeleton those bones make. VMC sends no hierarchy; each bone comes with its position
//! local to its humanoid parent, which at rest (every local rotation none, the T-pose of a
//! VRM's normalised bones) is the bone's offset. So the skeleton is learned from the
//! stream: the bones it has sent, hung from their nearest sent ancestors, with the offsets
//! it gave. A new avatar (other bones, or other proportions) is a new skeleton.

use super::message::Update;
use super::unity::{HUMAN_BONES, present_parent};
use crate::motion::bvh::{JointPose, MotionJoint};
use bevy::math::{Quat, Vec3};
use std::sync::Arc;

/// How far a bone's offset may move before it is another avatar's: 2 mm, or 2% of the
/// bone's length, whichever is more; well above a sender's rounding and a calibration's
/// small stretches, well below any two avatars' difference.
const SAME_OFFSET: f32 = 2e-3;
const SAME_OFFSET_SHARE: f32 = 0.02;

/// The skeleton a stream's bones make: motion joints (parents first) and the bone each is.
#[derive(Debug, PartialEq)]
pub struct PerformerSkeleton {
    /// Counts the skeletons a receiver has learned: a new one needs a new retargeting.
    pub generation: u64,
    pub joints: Vec<MotionJoint>,
    bones: Vec<usize>,
}

/// One frame of a VMC stream: each of its skeleton's joints' local pose.
#[derive(Debug)]
pub struct PerformerFrame {
    pub skeleton: Arc<PerformerSkeleton>,
    pub poses: Vec<JointPose>,
}

/// What a receiver knows of the performer.
pub struct Performer {
    bones: [Option<(Vec3, Quat)>; HUMAN_BONES.len()],
    root: (Vec3, Quat),
    skeleton: Option<Arc<PerformerSkeleton>>,
    generations: u64,
}

impl Default for Performer {
    fn default() -> Self {
        Performer {
            bones: [None; HUMAN_BONES.len()],
            root: (Vec3::ZERO, Quat::IDENTITY),
            skeleton: None,
            generations: 0,
        }
    }
}

impl Performer {
    /// Takes a packet's updates, the newest value of each bone winning; whether the pose
    /// changed.
    pub fn apply(&mut self, updates: &[Update]) -> bool {
        let mut posed = false;
        for update in updates {
            match *update {
                Update::Bone {
                    bone,
                    position,
                    rotation,
                } => {
                    self.bones[bone] = Some((position, rotation));
                    posed = true;
                }
                Update::Root { position, rotation } => {
                    self.root = (position, rotation);
                    posed = true;
                }
                // The avatar was unloaded: the next may be another.
                Update::Loaded(false) => self.bones = [None; HUMAN_BONES.len()],
                Update::Loaded(true) | Update::Time(_) => {}
            }
        }
        posed
    }

    /// The pose now, on the skeleton the bones sent so far make; `None` until the hips
    /// came.
    pub fn frame(&mut self) -> Option<PerformerFrame> {
        self.bones[0]?;
        if !self.skeleton.as_ref().is_some_and(|s| self.fits(s)) {
            self.generations += 1;
            self.skeleton = Some(Arc::new(self.learned(self.generations)));
        }
        let skeleton = Arc::clone(self.skeleton.as_ref()?);
        let (root_at, root_turn) = self.root;
        // Every bone of the skeleton is there: it fits them.
        let poses = (skeleton.joints.iter().zip(&skeleton.bones))
            .map(|(joint, &bone)| {
                let (position, rotation) = self.bones[bone]?;
                Some(match bone {
                    0 => JointPose {
                        translation: root_at + root_turn * position,
                        rotation: root_turn * rotation,
                    },
                    _ => JointPose {
                        translation: joint.offset,
                        rotation,
                    },
                })
            })
            .collect::<Option<Vec<JointPose>>>()?;
        Some(PerformerFrame { skeleton, poses })
    }

    /// Whether `skeleton` is the one the bones now make: the same bones, at the same
    /// offsets.
    fn fits(&self, skeleton: &PerformerSkeleton) -> bool {
        let present = self.bones.iter().filter(|b| b.is_some()).count();
        present == skeleton.bones.len()
            && (skeleton.joints.iter().zip(&skeleton.bones)).all(|(joint, &bone)| {
                self.bones[bone].is_some_and(|(position, _)| {
                    let within = SAME_OFFSET.max(SAME_OFFSET_SHARE * joint.offset.length());
                    bone == 0 || position.distance(joint.offset) <= within
                })
            })
    }

    fn learned(&self, generation: u64) -> PerformerSkeleton {
        let present: Vec<bool> = self.bones.iter().map(Option::is_some).collect();
        let bones: Vec<usize> = (0..HUMAN_BONES.len()).filter(|&b| present[b]).collect();
        let joints = bones
            .iter()
            .map(|&bone| MotionJoint {
                name: HUMAN_BONES[bone].0.into(),
                parent: present_parent(bone, &present)
                    .map(|parent| bones.binary_search(&parent).expect("a present bone")),
                // The hips' place is their pose's; the others' offsets are as sent.
                offset: match bone {
                    0 => Vec3::ZERO,
                    _ => self.bones[bone].map_or(Vec3::ZERO, |(position, _)| position),
                },
                end_site: None,
            })
            .collect();
        PerformerSkeleton {
            generation,
            joints,
            bones,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::live::vmc::unity::bone_index;

    fn bone(name: &str, position: Vec3) -> Update {
        Update::Bone {
            bone: bone_index(name).unwrap(),
            position,
            rotation: Quat::IDENTITY,
        }
    }

    #[test]
    fn the_skeleton_is_the_bones_sent_and_changes_with_the_avatar() {
        let mut performer = Performer::default();
        performer.apply(&[bone("Spine", Vec3::Y * 0.1)]);
        assert!(performer.frame().is_none(), "no hips yet");
        performer.apply(&[
            bone("Hips", Vec3::Y * 0.9),
            bone("Neck", Vec3::Y * 0.4),
            Update::Root {
                position: Vec3::X,
                rotation: Quat::IDENTITY,
            },
        ]);
        let frame = performer.frame().unwrap();
        let names: Vec<&str> = (frame.skeleton.joints.iter())
            .map(|j| j.name.as_str())
            .collect();
        assert_eq!(names, ["Hips", "Spine", "Neck"]);
        // The neck hangs from the spine, the nearest bone there of its ancestors.
        assert_eq!(frame.skeleton.joints[2].parent, Some(1));
        assert_eq!(frame.poses[0].translation, Vec3::new(1.0, 0.9, 0.0));
        // The same bones again: the same skeleton.
        performer.apply(&[bone("Neck", Vec3::Y * 0.4003)]);
        assert_eq!(performer.frame().unwrap().skeleton.generation, 1);
        // Longer bones: another avatar.
        performer.apply(&[bone("Neck", Vec3::Y * 0.5)]);
        assert_eq!(performer.frame().unwrap().skeleton.generation, 2);
        performer.apply(&[Update::Loaded(false)]);
        assert!(performer.frame().is_none());
    }
}
