//! Motions written as BVH text, as the crate's reader ([`super::bvh`]) and other tools read
//! it: centimetres, the root with position and rotation channels, every other joint with
//! rotations only, each rotation as Euler angles in the channel order
//! `Zrotation Xrotation Yrotation` (R = Rz·Rx·Ry), degrees.

use super::bvh::{JointPose, MotionJoint};
use bevy::math::{EulerRot, Vec3};
use std::fmt::Write;

/// Centimetres per metre: BVH files are customarily in centimetres.
const CM: f32 = 100.0;

/// A BVH file of `frames`, each holding every one of `joints`' local pose (in Y-up metres,
/// as [`super::bvh::Motion`]'s are), `frame_time` seconds apart. `joints` come parents
/// first (in any such order), the first the root of all the others; the root's translation
/// is written as its position, the others' offsets as their offsets (their frames'
/// translations are not written).
pub fn bvh_text(joints: &[MotionJoint], frame_time: f32, frames: &[Vec<JointPose>]) -> String {
    let mut bvh = String::from("HIERARCHY\n");
    // A row's values come in the order the hierarchy lists the joints: depth first.
    let mut listed = Vec::with_capacity(joints.len());
    if !joints.is_empty() {
        write_joint(&mut bvh, joints, 0, 0, &mut listed);
    }
    // Writing to a String cannot fail.
    let _ = writeln!(
        bvh,
        "MOTION\nFrames: {}\nFrame Time: {frame_time:.7}",
        frames.len()
    );
    for frame in frames {
        let mut values = Vec::with_capacity(3 + 3 * frame.len());
        if let Some(root) = frame.first() {
            values.extend((root.translation * CM).to_array());
        }
        for pose in listed.iter().filter_map(|&j| frame.get(j)) {
            let (z, x, y) = pose.rotation.to_euler(EulerRot::ZXY);
            values.extend([z, x, y].map(f32::to_degrees));
        }
        let line: Vec<String> = values.iter().map(|&v| number(v)).collect();
        let _ = writeln!(bvh, "{}", line.join(" "));
    }
    bvh
}

/// Four decimals, and `0.0000` for what would read `-0.0000`.
fn number(v: f32) -> String {
    let v = if v.abs() < 5e-5 { 0.0 } else { v };
    format!("{v:.4}")
}

fn write_offset(bvh: &mut String, indent: &str, offset: Vec3) {
    let [x, y, z] = (offset * CM).to_array().map(number);
    let _ = writeln!(bvh, "{indent}OFFSET {x} {y} {z}");
}

/// Writes `joint` and the joints below it, adding each to `listed` as it is written.
fn write_joint(
    bvh: &mut String,
    joints: &[MotionJoint],
    joint: usize,
    depth: usize,
    listed: &mut Vec<usize>,
) {
    listed.push(joint);
    let indent = "\t".repeat(depth);
    let inner = format!("{indent}\t");
    let is_root = joint == 0;
    let keyword = if is_root { "ROOT" } else { "JOINT" };
    let _ = writeln!(bvh, "{indent}{keyword} {}\n{indent}{{", joints[joint].name);
    write_offset(bvh, &inner, joints[joint].offset);
    let channels = if is_root {
        "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
    } else {
        "3 Zrotation Xrotation Yrotation"
    };
    let _ = writeln!(bvh, "{inner}CHANNELS {channels}");
    let mut children = (0..joints.len()).filter(|&c| joints[c].parent == Some(joint));
    let is_leaf = children.clone().next().is_none();
    for child in &mut children {
        write_joint(bvh, joints, child, depth + 1, listed);
    }
    // A joint with no child ends in an end site (readers need one), of no length where
    // none is known.
    let end_site = match is_leaf {
        true => Some(joints[joint].end_site.unwrap_or(Vec3::ZERO)),
        false => joints[joint].end_site,
    };
    if let Some(end) = end_site {
        let _ = writeln!(bvh, "{inner}End Site\n{inner}{{");
        write_offset(bvh, &format!("{inner}\t"), end);
        let _ = writeln!(bvh, "{inner}}}");
    }
    let _ = writeln!(bvh, "{indent}}}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::bvh::{Motion, MotionOptions, MotionUnits};
    use bevy::math::Quat;

    #[test]
    fn written_frames_read_back_as_they_were() {
        let joints = vec![
            MotionJoint {
                name: "Hips".into(),
                parent: None,
                offset: Vec3::ZERO,
                end_site: None,
            },
            MotionJoint {
                name: "Spine".into(),
                parent: Some(0),
                offset: Vec3::new(0.0, 0.1, -0.01),
                end_site: None,
            },
            // Listed before the head, which hangs from the spine: the file lists it after.
            MotionJoint {
                name: "LeftUpLeg".into(),
                parent: Some(0),
                offset: Vec3::new(0.1, -0.05, 0.0),
                end_site: None,
            },
            MotionJoint {
                name: "Head".into(),
                parent: Some(1),
                offset: Vec3::new(0.0, 0.3, 0.0),
                end_site: Some(Vec3::Y * 0.2),
            },
        ];
        let turn = Quat::from_rotation_y(0.4) * Quat::from_rotation_x(-0.7);
        let frames: Vec<Vec<JointPose>> = (0..3)
            .map(|f| {
                (joints.iter().enumerate())
                    .map(|(j, joint)| JointPose {
                        translation: match joint.parent {
                            None => Vec3::new(0.1 * f as f32, 0.9, -0.2),
                            Some(_) => joint.offset,
                        },
                        rotation: Quat::from_rotation_z(0.3 * (f + j) as f32) * turn,
                    })
                    .collect()
            })
            .collect();
        let text = bvh_text(&joints, 1.0 / 30.0, &frames);
        // A skeleton this small would be guessed to be in inches.
        let options = MotionOptions {
            units: MotionUnits::Centimetres,
            ..MotionOptions::default()
        };
        let motion = Motion::parse(text.as_bytes(), &options).unwrap();
        assert_eq!(motion.frame_count(), 3);
        assert!((motion.frame_time - 1.0 / 30.0).abs() < 1e-6);
        let read_as = |j: usize| {
            (motion.joints.iter())
                .position(|read| read.name == joints[j].name)
                .unwrap()
        };
        for (j, written) in joints.iter().enumerate() {
            let read = &motion.joints[read_as(j)];
            assert_eq!(read.parent, written.parent.map(read_as));
            assert!(read.offset.distance(written.offset) < 1e-5);
            for (f, frame) in frames.iter().enumerate() {
                let read = motion.frame(f)[read_as(j)];
                assert!(read.translation.distance(frame[j].translation) < 1e-5);
                assert!(read.rotation.dot(frame[j].rotation).abs() > 1.0 - 1e-7);
            }
        }
    }
}
