//! BVH motion capture read into a [`Motion`]: the skeleton (names, parents, offsets, end
//! sites) and, for every frame, each joint's local translation and rotation, in Y-up metres
//! whatever the file's up axis and unit.
//!
//! The file is parsed by `bvh_anim`, behind a checking pass of our own. `bvh_anim` 0.4
//! panics on some malformed hierarchies (a stray `HIERARCHY`, a `JOINT` without a name, a
//! closing brace too many), refuses a file whose `Frames:` header disagrees with its data,
//! and its error messages do not always say where. So the text first has its line endings
//! made uniform and is checked line by line — every `OFFSET`, `CHANNELS` and data row, the
//! braces and the header — with errors that name the line; a header frame count that
//! disagrees with the data is replaced by the data's count, with a warning. Only then does
//! `bvh_anim` see it.
//!
//! Rotations: a joint's channels are applied in the order they are listed (for
//! `Zrotation Xrotation Yrotation`, R = Rz·Rx·Ry), in degrees. Position channels, where a
//! joint has them, replace its offset along their axes.

use crate::core::template::{Joint, Skeleton};
use bevy::asset::Asset;
use bevy::math::{Mat4, Quat, Vec3};
use bevy::reflect::TypePath;
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// What was wrong with a BVH file.
#[derive(Debug, Error)]
pub enum MotionError {
    #[error("could not read {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("line {line}: {message}")]
    Syntax { line: usize, message: String },
    #[error("the file has no skeleton: it must start with HIERARCHY and a ROOT joint")]
    NoSkeleton,
    #[error(
        "the file is {bytes} bytes, more than a motion may be ({MAX_MOTION_BYTES}); split the capture into takes"
    )]
    TooLarge { bytes: usize },
    #[error("the BVH reader failed: {0}")]
    Reader(String),
}

fn syntax(line: usize, message: impl Into<String>) -> MotionError {
    MotionError::Syntax {
        line,
        message: message.into(),
    }
}

/// The unit of the file's lengths.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MotionUnits {
    /// Guessed from the skeleton's height: over [`CENTIMETRE_GUESS`] units, centimetres;
    /// under [`METRE_GUESS`], metres; between, inches.
    #[default]
    Auto,
    Metres,
    Centimetres,
    Inches,
}

/// A skeleton taller than this many units is taken to be in centimetres.
pub const CENTIMETRE_GUESS: f32 = 100.0;
/// A skeleton shorter than this many units is taken to be in metres.
pub const METRE_GUESS: f32 = 3.0;

/// Which way the file's skeleton stands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MotionUp {
    /// Z up if the rest skeleton is taller along Z than along Y, else Y up.
    #[default]
    Auto,
    Y,
    Z,
}

/// How to read a BVH file (and the BVH asset loader's settings).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MotionOptions {
    pub units: MotionUnits,
    pub up: MotionUp,
    #[serde(default)]
    pub limits: MotionLimits,
}

/// The most joints a motion's skeleton may have by default: a full-body capture with
/// fingers and face has a few hundred.
pub const MAX_MOTION_JOINTS: usize = 1024;

/// The most poses (frames × joints) a motion may hold by default: ten minutes of a 120 Hz
/// capture of 140 joints, 320 MB in memory.
pub const MAX_MOTION_POSES: usize = 10_000_000;

/// The largest BVH text read: an hour of a dense capture. Within it the hierarchy's lines
/// are bounded (4 KiB), a joint lists its channels once (six at most), and the frames are
/// bounded by [`MotionLimits::max_poses`].
pub const MAX_MOTION_BYTES: usize = 512 << 20;

/// How large a motion may be. Raise them for a longer or denser capture, knowing that
/// a motion is held in memory whole (32 bytes a pose).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MotionLimits {
    pub max_joints: usize,
    pub max_poses: usize,
}

impl Default for MotionLimits {
    fn default() -> Self {
        MotionLimits {
            max_joints: MAX_MOTION_JOINTS,
            max_poses: MAX_MOTION_POSES,
        }
    }
}

/// One joint of a motion's skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionJoint {
    pub name: String,
    /// Parents come before their children.
    pub parent: Option<usize>,
    /// From the parent (metres, Y up).
    pub offset: Vec3,
    /// The end of a chain's last bone, from this joint.
    pub end_site: Option<Vec3>,
}

/// A joint's local transform in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointPose {
    pub translation: Vec3,
    pub rotation: Quat,
}

/// A motion: a skeleton and its poses over time. A Bevy asset, loaded from `.bvh` files by
/// [`super::asset::MotionLoader`].
#[derive(Asset, TypePath, Clone, Debug)]
pub struct Motion {
    pub joints: Vec<MotionJoint>,
    /// Seconds per frame.
    pub frame_time: f32,
    /// Frame-major: frame f's poses are `poses[f·joints .. (f+1)·joints]`.
    poses: Vec<JointPose>,
    /// Things that were wrong but could be mended (a header frame count that disagreed).
    pub warnings: Vec<String>,
    /// How a row of the file's channel values becomes a frame: what reads frames of the same
    /// hierarchy streamed live ([`super::live`]).
    pub layout: FrameLayout,
}

/// A rotation or position channel of a BVH joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    RotationX,
    RotationY,
    RotationZ,
    PositionX,
    PositionY,
    PositionZ,
}

/// How one row of a BVH hierarchy's channel values becomes each joint's local pose in Y-up
/// metres: each joint's channels (and where each is in the row), the row's length, the
/// file's unit and its up axis.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameLayout {
    channels: Vec<Vec<(Channel, usize)>>,
    values: usize,
    scale: f32,
    to_y_up: Quat,
}

impl FrameLayout {
    /// How many values a row holds.
    pub fn values(&self) -> usize {
        self.values
    }

    /// Each of `joints`' local pose (`joints` being the motion's own, in Y-up metres) for
    /// one row of channel `values`; `None` for a row of another length, or with a value
    /// that is not a finite number.
    pub fn frame(&self, joints: &[MotionJoint], values: &[f32]) -> Option<Vec<JointPose>> {
        if values.len() != self.values || !values.iter().all(|v| v.is_finite()) {
            return None;
        }
        let length = |v: Vec3| self.to_y_up * v * self.scale;
        let poses = (joints.iter().zip(&self.channels)).map(|(joint, joint_channels)| {
            let mut translation = joint.offset;
            let mut file_translation: Option<Vec3> = None;
            let mut rotation = Quat::IDENTITY;
            for &(kind, index) in joint_channels {
                let value = values[index];
                let angle = value.to_radians();
                // Rotations compose in the listed order, each about the joint's own axes.
                match kind {
                    Channel::RotationX => rotation *= Quat::from_rotation_x(angle),
                    Channel::RotationY => rotation *= Quat::from_rotation_y(angle),
                    Channel::RotationZ => rotation *= Quat::from_rotation_z(angle),
                    Channel::PositionX => file_translation.get_or_insert(Vec3::NAN).x = value,
                    Channel::PositionY => file_translation.get_or_insert(Vec3::NAN).y = value,
                    Channel::PositionZ => file_translation.get_or_insert(Vec3::NAN).z = value,
                }
            }
            if let Some(given) = file_translation {
                // Axes without a position channel keep the offset's (in the file's frame).
                let offset = self.to_y_up.inverse() * translation / self.scale;
                let file = Vec3::select(given.is_nan_mask(), offset, given);
                translation = length(file);
            }
            JointPose {
                translation,
                rotation: (self.to_y_up * rotation * self.to_y_up.inverse()).normalize(),
            }
        });
        Some(poses.collect())
    }
}

impl Motion {
    /// Reads a BVH file.
    pub fn load(path: &Path, options: &MotionOptions) -> Result<Motion, MotionError> {
        let io = |source| MotionError::Io {
            path: path.display().to_string(),
            source,
        };
        let size = std::fs::metadata(path).map_err(io)?.len();
        if size > MAX_MOTION_BYTES as u64 {
            return Err(MotionError::TooLarge {
                bytes: size as usize,
            });
        }
        let bytes = std::fs::read(path).map_err(io)?;
        Motion::parse(&bytes, options)
    }

    /// Reads BVH text.
    pub fn parse(bytes: &[u8], options: &MotionOptions) -> Result<Motion, MotionError> {
        if bytes.len() > MAX_MOTION_BYTES {
            return Err(MotionError::TooLarge { bytes: bytes.len() });
        }
        let text = String::from_utf8_lossy(bytes);
        let (checked, warnings) = check(&text, &options.limits)?;
        // The checks above rule out what makes bvh_anim panic; should it still, the panic
        // becomes an error rather than taking the program down.
        let parsed = std::panic::catch_unwind(|| bvh_anim::from_str(&checked))
            .map_err(|_| MotionError::Reader("it stopped on an unexpected line".into()))?
            .map_err(|e| match e.line() {
                Some(line) => syntax(line, e.to_string()),
                None => MotionError::Reader(e.to_string()),
            })?;
        convert(&parsed, options, warnings)
    }

    pub fn frame_count(&self) -> usize {
        self.poses.len() / self.joints.len().max(1)
    }

    /// Each joint's local pose in frame `f`.
    pub fn frame(&self, f: usize) -> &[JointPose] {
        let n = self.joints.len();
        &self.poses[f * n..(f + 1) * n]
    }

    /// Seconds from the first frame to the last.
    pub fn duration(&self) -> f32 {
        self.frame_time * self.frame_count().saturating_sub(1) as f32
    }

    /// Each joint's position in the rest pose (offsets only, no rotation), metres.
    pub fn rest_positions(&self) -> Vec<Vec3> {
        rest_positions(&self.joints)
    }

    /// The skeleton in its rest pose as the fitting core's type ([`skeleton_of`]).
    pub fn skeleton(&self) -> Skeleton {
        skeleton_of(&self.joints)
    }

    /// Each joint's model-space rotation and position in frame `f`.
    pub fn world_pose(&self, f: usize) -> Vec<(Quat, Vec3)> {
        world_pose(&self.joints, self.frame(f))
    }
}

/// Each of `joints`' position in the rest pose (offsets only, no rotation), metres.
pub fn rest_positions(joints: &[MotionJoint]) -> Vec<Vec3> {
    let mut positions: Vec<Vec3> = Vec::with_capacity(joints.len());
    for joint in joints {
        let base = joint.parent.map_or(Vec3::ZERO, |p| positions[p]);
        positions.push(base + joint.offset);
    }
    positions
}

/// A motion skeleton in its rest pose (offsets, no rotation) as the fitting core's type, so
/// that the same classifier reads its body parts.
pub fn skeleton_of(joints: &[MotionJoint]) -> Skeleton {
    Skeleton {
        joints: joints
            .iter()
            .zip(rest_positions(joints))
            .map(|(joint, position)| Joint {
                name: joint.name.clone(),
                parent: joint.parent,
                rest: Mat4::from_translation(position),
            })
            .collect(),
    }
}

/// Each joint's model-space rotation and position for local `poses` of `joints` (parents
/// first, as in a BVH file).
pub fn world_pose(joints: &[MotionJoint], poses: &[JointPose]) -> Vec<(Quat, Vec3)> {
    let mut world: Vec<(Quat, Vec3)> = Vec::with_capacity(joints.len());
    for (joint, pose) in joints.iter().zip(poses) {
        world.push(match joint.parent {
            Some(p) => {
                let (rotation, position) = world[p];
                (
                    rotation * pose.rotation,
                    position + rotation * pose.translation,
                )
            }
            None => (pose.rotation, pose.translation),
        });
    }
    world
}

/// Makes line endings uniform and checks the text line by line (see the module's notes);
/// returns the text bvh_anim is given and any warnings. The lines are taken one at a time,
/// so that what the check holds grows with the text's frames, not its line breaks.
fn check(text: &str, limits: &MotionLimits) -> Result<(String, Vec<String>), MotionError> {
    let mut lines = text.lines().map(|l| l.trim_end_matches('\r')).zip(1usize..);
    let mut out: Vec<String> = Vec::new();
    let mut warnings = Vec::new();
    let mut depth = 0usize;
    let mut channels = 0usize;
    let (mut seen_hierarchy, mut seen_root) = (false, false);
    let mut joints = 0usize;
    // A joint's name line (or `End Site`) must be followed by its opening brace, and a
    // joint lists its channels once (an end site none).
    let mut opening = false;
    let mut may_list_channels = false;
    let mut last = 0;
    // The hierarchy.
    for (line, number) in lines.by_ref() {
        last = number;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if line.len() > MAX_HIERARCHY_LINE {
            return Err(syntax(
                number,
                format!("a hierarchy line longer than {MAX_HIERARCHY_LINE} bytes"),
            ));
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        if opening && words[0] != "{" {
            return Err(syntax(number, "expected `{` after the joint's name"));
        }
        opening = matches!(words[0], "ROOT" | "JOINT" | "End");
        if matches!(words[0], "ROOT" | "JOINT") {
            joints += 1;
            if joints > limits.max_joints {
                return Err(syntax(
                    number,
                    format!(
                        "more than {} joints; raise MotionLimits::max_joints if the skeleton has so many",
                        limits.max_joints
                    ),
                ));
            }
        }
        match words[0] {
            // Once (bvh_anim panics on a second).
            "HIERARCHY" if !seen_hierarchy && !seen_root => seen_hierarchy = true,
            "ROOT" if !seen_root => {
                named(&words, number, "ROOT")?;
                seen_root = true;
                may_list_channels = true;
            }
            "JOINT" if depth > 0 => {
                named(&words, number, "JOINT")?;
                may_list_channels = true;
            }
            "End" if depth > 0 && words.get(1) == Some(&"Site") => may_list_channels = false,
            "{" if seen_root => depth += 1,
            "}" if depth > 0 => depth -= 1,
            "OFFSET" if depth > 0 => offset(&words, number)?,
            "CHANNELS" if depth > 0 && may_list_channels => {
                channels += channel_list(&words, number)?;
                may_list_channels = false;
            }
            "CHANNELS" => {
                return Err(syntax(
                    number,
                    "CHANNELS listed twice for a joint, or for an end site",
                ));
            }
            "MOTION" if seen_root && depth == 0 => {
                out.push(line.to_owned());
                break;
            }
            "MOTION" => {
                return Err(syntax(number, "MOTION before the hierarchy's braces close"));
            }
            _ if !seen_root => return Err(MotionError::NoSkeleton),
            word => {
                return Err(syntax(
                    number,
                    format!("unexpected `{word}` in the hierarchy"),
                ));
            }
        }
        out.push(normalise_numbers(line));
    }
    if !seen_root {
        return Err(MotionError::NoSkeleton);
    }
    if out.last().map(String::as_str) != Some("MOTION") {
        return Err(syntax(last, "the file ends before its MOTION section"));
    }
    // The header: `Frames: n` and `Frame Time: t`, on the next two lines that are not empty.
    let mut header = lines.by_ref().filter(|(line, _)| !line.trim().is_empty());
    let (Some((frames_line, frames_number)), Some((time_line, time_number))) =
        (header.next(), header.next())
    else {
        return Err(syntax(
            last,
            "MOTION needs `Frames:` and `Frame Time:` lines",
        ));
    };
    let declared = header_value(frames_line, "Frames:")
        .and_then(|v| v.parse::<usize>().ok())
        .ok_or_else(|| syntax(frames_number, "expected `Frames: <count>`"))?;
    let frame_time = header_value(time_line, "Frame Time:")
        .and_then(|v| v.parse::<f32>().ok())
        .filter(|t| t.is_finite() && *t > 0.0)
        .ok_or_else(|| syntax(time_number, "expected `Frame Time: <seconds>`, above zero"))?;
    // The data: one row of `channels` finite numbers per frame.
    let mut rows = Vec::new();
    for (line, number) in lines {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let mut values = 0usize;
        for word in line.split_whitespace() {
            if !word.parse::<f32>().is_ok_and(f32::is_finite) {
                return Err(syntax(
                    number,
                    "a frame row holds something that is not a finite number",
                ));
            }
            values += 1;
            if values > channels {
                break;
            }
        }
        if values != channels {
            let counted = if values > channels {
                format!("more than {channels}")
            } else {
                values.to_string()
            };
            return Err(syntax(
                number,
                format!(
                    "a frame row has {counted} values; the hierarchy declares {channels} channels"
                ),
            ));
        }
        if (rows.len() + 1) * joints > limits.max_poses {
            return Err(syntax(
                number,
                format!(
                    "more than {} poses (frames × joints); raise MotionLimits::max_poses for so long a capture",
                    limits.max_poses
                ),
            ));
        }
        rows.push(normalise_numbers(line));
    }
    if declared != rows.len() {
        warnings.push(format!(
            "the header says {declared} frames but the file has {}; using the {}",
            rows.len(),
            rows.len()
        ));
    }
    out.push(format!("Frames: {}", rows.len()));
    out.push(format!("Frame Time: {frame_time}"));
    out.extend(rows);
    out.push(String::new());
    Ok((out.join("\n"), warnings))
}

/// The longest line a BVH hierarchy may have: its longest real line (`CHANNELS 6 …`) is
/// some 70 bytes.
const MAX_HIERARCHY_LINE: usize = 4096;

fn named(words: &[&str], line: usize, keyword: &str) -> Result<(), MotionError> {
    if words.len() < 2 {
        return Err(syntax(line, format!("{keyword} needs a name")));
    }
    Ok(())
}

fn offset(words: &[&str], line: usize) -> Result<(), MotionError> {
    if words.len() != 4 || numbers(&words[1..]).is_none() {
        return Err(syntax(line, "OFFSET needs three numbers"));
    }
    Ok(())
}

/// Checks `CHANNELS n names…` and returns n.
fn channel_list(words: &[&str], line: usize) -> Result<usize, MotionError> {
    let count: usize = words
        .get(1)
        .and_then(|n| n.parse().ok())
        .ok_or_else(|| syntax(line, "CHANNELS needs a count"))?;
    let names = &words[2.min(words.len())..];
    if names.len() != count {
        return Err(syntax(
            line,
            format!("CHANNELS says {count} but lists {}", names.len()),
        ));
    }
    for (k, name) in names.iter().enumerate() {
        if !CHANNEL_NAMES.contains(name) {
            return Err(syntax(
                line,
                format!("unknown channel `{name}` (expected X/Y/Z position or rotation)"),
            ));
        }
        if names[..k].contains(name) {
            return Err(syntax(line, format!("channel `{name}` is listed twice")));
        }
    }
    Ok(count)
}

const CHANNEL_NAMES: [&str; 6] = [
    "Xposition",
    "Yposition",
    "Zposition",
    "Xrotation",
    "Yrotation",
    "Zrotation",
];

/// The text after `key` on a header line (`Frames: 10`, `Frame Time:\t.0333`).
fn header_value<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let line = line.trim();
    let rest = line.strip_prefix(key).or_else(|| {
        // `Frames 10` and `Frame Time .0333` without the colon.
        line.strip_prefix(key.trim_end_matches(':'))
    })?;
    let value = rest.trim().trim_start_matches(':').trim();
    (!value.is_empty()).then_some(value)
}

/// The words as numbers, if each is a finite one (`nan`, `inf` and `1e39` are not, as f32).
fn numbers(words: &[&str]) -> Option<Vec<f32>> {
    words
        .iter()
        .map(|w| w.parse::<f32>().ok().filter(|v| v.is_finite()))
        .collect()
}

/// Numbers written `.5` or `-.5` become `0.5` and `-0.5`, which every reader accepts.
fn normalise_numbers(line: &str) -> String {
    line.split_whitespace()
        .map(|w| {
            if let Some(rest) = w.strip_prefix("-.") {
                format!("-0.{rest}")
            } else if let Some(rest) = w.strip_prefix('.') {
                format!("0.{rest}")
            } else {
                w.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// From bvh_anim's tree to a [`Motion`] in Y-up metres.
fn convert(
    bvh: &bvh_anim::Bvh,
    options: &MotionOptions,
    warnings: Vec<String>,
) -> Result<Motion, MotionError> {
    use bvh_anim::ChannelType;
    // bvh_anim's vectors are mint's, which turn into arrays.
    let vector = |v: [f32; 3]| Vec3::from_array(v);
    let mut joints: Vec<MotionJoint> = Vec::new();
    let mut channels: Vec<Vec<(Channel, usize)>> = Vec::new();
    for joint in bvh.joints() {
        let data = joint.data();
        joints.push(MotionJoint {
            name: data.name().to_string(),
            parent: data.parent_index(),
            offset: vector((*data.offset()).into()),
            end_site: data.end_site().map(|&e| vector(e.into())),
        });
        let channel = |kind| match kind {
            ChannelType::RotationX => Channel::RotationX,
            ChannelType::RotationY => Channel::RotationY,
            ChannelType::RotationZ => Channel::RotationZ,
            ChannelType::PositionX => Channel::PositionX,
            ChannelType::PositionY => Channel::PositionY,
            ChannelType::PositionZ => Channel::PositionZ,
        };
        channels.push(
            data.channels()
                .iter()
                .map(|c| (channel(c.channel_type()), c.motion_index()))
                .collect(),
        );
    }
    if joints.is_empty() {
        return Err(MotionError::NoSkeleton);
    }

    // Units and up axis, from the rest skeleton in the file's own frame.
    let mut rest: Vec<Vec3> = Vec::with_capacity(joints.len());
    let mut ends = Vec::new();
    for joint in &joints {
        let p = joint.parent.map_or(Vec3::ZERO, |q| rest[q]) + joint.offset;
        rest.push(p);
        ends.extend(joint.end_site.map(|e| p + e));
    }
    let all: Vec<Vec3> = rest.iter().chain(&ends).copied().collect();
    let extent = all.iter().fold(Vec3::NEG_INFINITY, |m, p| m.max(*p))
        - all.iter().fold(Vec3::INFINITY, |m, p| m.min(*p));
    let z_up = match options.up {
        MotionUp::Auto => extent.z > extent.y,
        MotionUp::Y => false,
        MotionUp::Z => true,
    };
    let height = if z_up { extent.z } else { extent.y };
    let scale = match options.units {
        MotionUnits::Metres => 1.0,
        MotionUnits::Centimetres => 0.01,
        MotionUnits::Inches => 0.0254,
        MotionUnits::Auto if height > CENTIMETRE_GUESS => 0.01,
        MotionUnits::Auto if height < METRE_GUESS => 1.0,
        MotionUnits::Auto => 0.0254,
    };
    // Z up to Y up: a quarter turn about X takes +Z to +Y.
    let to_y_up = if z_up {
        Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2)
    } else {
        Quat::IDENTITY
    };
    for joint in &mut joints {
        joint.offset = to_y_up * joint.offset * scale;
        joint.end_site = joint.end_site.map(|e| to_y_up * e * scale);
    }
    let layout = FrameLayout {
        values: channels.iter().map(Vec::len).sum(),
        channels,
        scale,
        to_y_up,
    };

    let mut poses = Vec::with_capacity(joints.len() * bvh.num_frames());
    for frame in bvh.frames() {
        // The checking pass let through only rows of finite values, one per channel.
        let frame = layout
            .frame(&joints, frame.as_slice())
            .ok_or_else(|| MotionError::Reader("a frame row does not fit its hierarchy".into()))?;
        poses.extend(frame);
    }
    Ok(Motion {
        joints,
        frame_time: bvh.frame_time().as_secs_f32(),
        poses,
        warnings,
        layout,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-joint chain, Z up, in centimetres, with CRLF endings and a header that
    /// claims three frames for two rows.
    const CHAIN: &str = "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n\tJOINT Spine\r\n\t{\r\n\t\tOFFSET 0 0 150\r\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 0 20\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 3\r\nFrame Time: .05\r\n10 0 100 0 0 0 0 0 0\r\n10 0 100 90 0 0 0 30 0\r\n";

    #[test]
    fn a_z_up_centimetre_file_reads_as_y_up_metres_with_its_data_frame_count() {
        let motion = Motion::parse(CHAIN.as_bytes(), &MotionOptions::default()).unwrap();
        assert_eq!(motion.frame_count(), 2);
        assert_eq!(motion.warnings.len(), 1, "{:?}", motion.warnings);
        assert!((motion.frame_time - 0.05).abs() < 1e-6);
        let spine = &motion.joints[1];
        assert_eq!((spine.name.as_str(), spine.parent), ("Spine", Some(0)));
        assert!(spine.offset.abs_diff_eq(Vec3::new(0.0, 1.5, 0.0), 1e-6));
        assert!(
            spine
                .end_site
                .unwrap()
                .abs_diff_eq(Vec3::new(0.0, 0.2, 0.0), 1e-6)
        );
        // The root's position: x 10 cm, z (up) 100 cm.
        let root = motion.frame(0)[0].translation;
        assert!(root.abs_diff_eq(Vec3::new(0.1, 1.0, 0.0), 1e-6), "{root}");
    }

    #[test]
    fn rotations_compose_in_the_listed_order_about_the_converted_axes() {
        let motion = Motion::parse(CHAIN.as_bytes(), &MotionOptions::default()).unwrap();
        // Frame 1: the root turns 90° about the file's Z (up), so Y up in ours; the spine
        // then 30° about the file's X, which stays X.
        let world = motion.world_pose(1);
        let expected = Quat::from_rotation_y(90f32.to_radians());
        assert!(world[0].0.abs_diff_eq(expected, 1e-5), "{}", world[0].0);
        let spine = world[1].0 * Vec3::Y;
        let tilted = expected * Quat::from_rotation_x(30f32.to_radians()) * Vec3::Y;
        assert!(spine.abs_diff_eq(tilted, 1e-5), "{spine} against {tilted}");
        // The spine stands 1.5 m above the hips, which stand 1 m up.
        assert!(world[1].1.abs_diff_eq(Vec3::new(0.1, 2.5, 0.0), 1e-5));
    }

    #[test]
    fn a_child_joint_may_have_six_channels_in_any_order() {
        // The spine slides and turns (Y then X): its position channels replace its offset.
        let text = CHAIN
            .replace(
                "CHANNELS 3 Zrotation Xrotation Yrotation",
                "CHANNELS 6 Yrotation Zposition Xrotation Xposition Yposition Zrotation",
            )
            .replace("10 0 100 0 0 0 0 0 0", "10 0 100 0 0 0 90 5 30 1 2 0")
            .replace("10 0 100 90 0 0 0 30 0", "10 0 100 0 0 0 0 5 0 1 2 0");
        let motion = Motion::parse(text.as_bytes(), &MotionOptions::default()).unwrap();
        let spine = motion.frame(0)[1];
        // File (x, y, z) = (1, 2, 5) cm, Z up: ours (0.01, 0.05, −0.02) m.
        assert!(
            spine
                .translation
                .abs_diff_eq(Vec3::new(0.01, 0.05, -0.02), 1e-6),
            "{}",
            spine.translation
        );
        let expected =
            Quat::from_rotation_z(-90f32.to_radians()) * Quat::from_rotation_x(30f32.to_radians());
        assert!(
            spine.rotation.abs_diff_eq(expected, 1e-5),
            "{}",
            spine.rotation
        );
    }

    #[test]
    fn errors_name_the_line() {
        let bad = |from: &str, to: &str| {
            let text = CHAIN.replace(from, to);
            Motion::parse(text.as_bytes(), &MotionOptions::default())
                .expect_err("a bad file")
                .to_string()
        };
        assert_eq!(
            bad(
                "CHANNELS 3 Zrotation Xrotation Yrotation",
                "CHANNELS 3 Zrotation Xrotation Wrotation"
            ),
            "line 9: unknown channel `Wrotation` (expected X/Y/Z position or rotation)"
        );
        assert_eq!(
            bad("OFFSET 0 0 150", "OFFSET 0 zero 150"),
            "line 8: OFFSET needs three numbers"
        );
        assert!(
            bad("10 0 100 90 0 0 0 30 0", "10 0 100 90 0 0 0 30")
                .starts_with("line 20: a frame row has 8 values")
        );
        assert!(bad("JOINT Spine", "JOINT").starts_with("line 6: JOINT needs a name"));
        // A brace too many, which would make bvh_anim panic.
        assert!(bad("MOTION", "}\r\nMOTION").starts_with("line 16: unexpected `}`"));
        assert!(matches!(
            Motion::parse(b"not a bvh file", &MotionOptions::default()),
            Err(MotionError::NoSkeleton)
        ));
    }
}
