//! Annotated 2D joints of a picture, as AnimatedDrawings writes them (`char_cfg.yaml`: the
//! picture's `width` and `height`, and a `skeleton` list of joints, each with a `name`, a
//! `parent` and a `loc` in pixels). They drive the pose adjustment (§3) and give the fit its
//! correspondences without clicking.

use super::body::humanoid::{BodyJoint, Side};
use bevy::math::Vec2;
use std::collections::BTreeMap;
use std::path::Path;
use thiserror::Error;
use yaml_rust2::{
    Yaml, YamlLoader,
    parser::{Event, Parser},
};

/// Picture positions (pixels) of body joints.
pub type BodyPoints = BTreeMap<BodyJoint, Vec2>;

/// A picture's annotated joints.
#[derive(Clone, Debug, PartialEq)]
pub struct Annotation {
    pub width: u32,
    pub height: u32,
    pub joints: Vec<AnnotatedJoint>,
}

/// One annotated joint.
#[derive(Clone, Debug, PartialEq)]
pub struct AnnotatedJoint {
    pub name: String,
    pub parent: Option<String>,
    /// Pixels, origin top-left, y down.
    pub position: Vec2,
}

/// Why an annotation file could not be read.
#[derive(Debug, Error)]
pub enum AnnotationError {
    #[error("cannot read the annotation file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("the annotation is not valid YAML: {0}")]
    Yaml(String),
    #[error(
        "the annotation nests lists or maps more than {MAX_NESTING} deep; a char_cfg.yaml nests four (the file's map, the skeleton's list, a joint, its `loc`)"
    )]
    TooDeep,
    #[error(
        "the annotation uses YAML aliases (`*name`); a char_cfg.yaml has none: write the values out"
    )]
    Alias,
    #[error(
        "the annotation has no `{0}`: an AnimatedDrawings char_cfg.yaml has `width`, `height` and a `skeleton` list"
    )]
    MissingField(&'static str),
    #[error(
        "skeleton entry {index} of the annotation is malformed: {problem} (each entry needs `name`, `parent` and `loc: [x, y]`)"
    )]
    BadJoint { index: usize, problem: String },
    #[error(
        "the annotation has no `{0}` joint; an AnimatedDrawings annotation names hip, torso, neck and the shoulders, elbows, hands, hips, knees and feet of both sides (a four-legged character's: hip, torso, neck and each leg's hip, knee and foot, `_f` in front and `_b` behind)"
    )]
    MissingJoint(&'static str),
}

/// The deepest nesting of lists and maps an annotation may have. The YAML loader builds
/// (and drops) its tree recursively, so a file nested a hundred thousand deep would overflow
/// the stack; a real one nests four deep.
pub const MAX_NESTING: usize = 32;

/// Refuses text nested deeper than [`MAX_NESTING`], and aliases (the loader copies the
/// anchored tree for each, so a few lines of aliases of aliases make billions of nodes,
/// nested as deep as they like), found from the YAML parser's events one by one (its
/// `load` recurses as the loader does) before the loader sees the text.
fn check_nesting(text: &str) -> Result<(), AnnotationError> {
    let mut parser = Parser::new_from_str(text);
    let mut depth = 0usize;
    loop {
        let (event, _) = parser
            .next_token()
            .map_err(|e| AnnotationError::Yaml(e.to_string()))?;
        match event {
            Event::StreamEnd => return Ok(()),
            Event::SequenceStart(..) | Event::MappingStart(..) => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(AnnotationError::TooDeep);
                }
            }
            Event::SequenceEnd | Event::MappingEnd => depth = depth.saturating_sub(1),
            Event::Alias(_) => return Err(AnnotationError::Alias),
            _ => {}
        }
    }
}

/// The body joints an annotation marks: what the joints a humanoid template is posed to
/// must all have.
pub fn annotated_joints() -> impl Iterator<Item = BodyJoint> {
    ANIMATED_DRAWINGS_JOINTS.into_iter().map(|(_, joint)| joint)
}

/// The AnimatedDrawings joint names of a figure and the body joints they mark.
const ANIMATED_DRAWINGS_JOINTS: [(&str, BodyJoint); 16] = [
    ("hip", BodyJoint::Hips),
    ("torso", BodyJoint::Chest),
    ("neck", BodyJoint::Neck),
    ("left_shoulder", BodyJoint::UpperArm(Side::Left)),
    ("left_elbow", BodyJoint::LowerArm(Side::Left)),
    ("left_hand", BodyJoint::Hand(Side::Left)),
    ("right_shoulder", BodyJoint::UpperArm(Side::Right)),
    ("right_elbow", BodyJoint::LowerArm(Side::Right)),
    ("right_hand", BodyJoint::Hand(Side::Right)),
    ("left_hip", BodyJoint::UpperLeg(Side::Left)),
    ("left_knee", BodyJoint::LowerLeg(Side::Left)),
    ("left_foot", BodyJoint::Foot(Side::Left)),
    ("right_hip", BodyJoint::UpperLeg(Side::Right)),
    ("right_knee", BodyJoint::LowerLeg(Side::Right)),
    ("right_foot", BodyJoint::Foot(Side::Right)),
    ("root", BodyJoint::Hips),
];

/// A four-legged character's, read as a humanoid's ([`super::body::four_legged`]): the
/// front legs (`_f`) are its arms, the back legs (`_b`) its legs. Its `hip` (the `root`)
/// lies under the middle of its back rather than between its back legs; taken for the hips,
/// it turns the template's spine up toward the head as the drawing's rises (the hips put
/// between the back legs instead fitted char6 worse: IoU 0.934 against 0.945, with the
/// legs posed parallel).
const FOUR_LEGGED_JOINTS: [(&str, BodyJoint); 16] = [
    ("hip", BodyJoint::Hips),
    ("torso", BodyJoint::Chest),
    ("neck", BodyJoint::Neck),
    ("left_hip_f", BodyJoint::UpperArm(Side::Left)),
    ("left_knee_f", BodyJoint::LowerArm(Side::Left)),
    ("left_foot_f", BodyJoint::Hand(Side::Left)),
    ("right_hip_f", BodyJoint::UpperArm(Side::Right)),
    ("right_knee_f", BodyJoint::LowerArm(Side::Right)),
    ("right_foot_f", BodyJoint::Hand(Side::Right)),
    ("left_hip_b", BodyJoint::UpperLeg(Side::Left)),
    ("left_knee_b", BodyJoint::LowerLeg(Side::Left)),
    ("left_foot_b", BodyJoint::Foot(Side::Left)),
    ("right_hip_b", BodyJoint::UpperLeg(Side::Right)),
    ("right_knee_b", BodyJoint::LowerLeg(Side::Right)),
    ("right_foot_b", BodyJoint::Foot(Side::Right)),
    ("root", BodyJoint::Hips),
];

impl Annotation {
    /// Reads a `char_cfg.yaml` file.
    pub fn load(path: &Path) -> Result<Annotation, AnnotationError> {
        let text = std::fs::read_to_string(path).map_err(|source| AnnotationError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Annotation::parse(&text)
    }

    /// Reads the text of a `char_cfg.yaml` file.
    pub fn parse(text: &str) -> Result<Annotation, AnnotationError> {
        check_nesting(text)?;
        let documents =
            YamlLoader::load_from_str(text).map_err(|e| AnnotationError::Yaml(e.to_string()))?;
        let root = documents
            .first()
            .ok_or(AnnotationError::MissingField("skeleton"))?;
        let size = |field: &'static str| {
            root[field]
                .as_i64()
                .and_then(|v| u32::try_from(v).ok())
                .ok_or(AnnotationError::MissingField(field))
        };
        let (width, height) = (size("width")?, size("height")?);
        let entries = root["skeleton"]
            .as_vec()
            .ok_or(AnnotationError::MissingField("skeleton"))?;
        let joints = entries
            .iter()
            .enumerate()
            .map(|(index, entry)| read_joint(index, entry))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Annotation {
            width,
            height,
            joints,
        })
    }

    /// The position of the joint called `name`.
    pub fn position(&self, name: &str) -> Option<Vec2> {
        self.joints
            .iter()
            .find(|j| j.name == name)
            .map(|j| j.position)
    }

    /// The body joints the annotation marks. Every joint AnimatedDrawings names must be there
    /// (a four-legged character's, where it names legs in front and behind).
    pub fn body_points(&self) -> Result<BodyPoints, AnnotationError> {
        let four_legged = self
            .joints
            .iter()
            .any(|j| j.name.ends_with("_f") || j.name.ends_with("_b"));
        let mut points = BodyPoints::new();
        for &(name, part) in joint_names(four_legged) {
            match self.position(name) {
                Some(p) => {
                    points.entry(part).or_insert(p);
                }
                // `root` and `hip` are one place; either will do.
                None if name == "root" => {}
                None => return Err(AnnotationError::MissingJoint(name)),
            }
        }
        Ok(points)
    }
}

/// The name AnimatedDrawings gives `joint`, if it names it (`hip` for the hips), on a
/// figure or on a four-legged character (`right_hip_f` for its right front leg's root).
pub fn animated_drawings_name(joint: BodyJoint, four_legged: bool) -> Option<&'static str> {
    joint_names(four_legged)
        .iter()
        .find(|(_, part)| *part == joint)
        .map(|(name, _)| *name)
}

/// The joint names of a figure's annotation, or of a four-legged character's.
fn joint_names(four_legged: bool) -> &'static [(&'static str, BodyJoint)] {
    if four_legged {
        &FOUR_LEGGED_JOINTS
    } else {
        &ANIMATED_DRAWINGS_JOINTS
    }
}

fn read_joint(index: usize, entry: &Yaml) -> Result<AnnotatedJoint, AnnotationError> {
    let bad = |problem: &str| AnnotationError::BadJoint {
        index,
        problem: problem.to_string(),
    };
    let name = entry["name"]
        .as_str()
        .ok_or_else(|| bad("no `name`"))?
        .to_string();
    let parent = match &entry["parent"] {
        Yaml::Null | Yaml::BadValue => None,
        Yaml::String(p) => Some(p.clone()),
        _ => return Err(bad("`parent` is neither a name nor null")),
    };
    let number = |v: &Yaml| v.as_f64().or_else(|| v.as_i64().map(|i| i as f64));
    let loc = entry["loc"].as_vec().ok_or_else(|| bad("no `loc`"))?;
    let position = match loc.as_slice() {
        [x, y] => match (number(x), number(y)) {
            (Some(x), Some(y)) if x.is_finite() && y.is_finite() => Vec2::new(x as f32, y as f32),
            _ => return Err(bad("`loc` holds something other than two numbers")),
        },
        _ => return Err(bad("`loc` is not a pair [x, y]")),
    };
    Ok(AnnotatedJoint {
        name,
        parent,
        position,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_files_are_refused_with_what_is_wrong() {
        assert!(matches!(
            Annotation::parse("width: 10\nheight: 10\n"),
            Err(AnnotationError::MissingField("skeleton"))
        ));
        assert!(matches!(
            Annotation::parse(
                "width: 10\nheight: 10\nskeleton: [{name: hip, parent: null, loc: [1]}]"
            ),
            Err(AnnotationError::BadJoint { index: 0, .. })
        ));
        assert!(matches!(
            Annotation::parse("width: [\n"),
            Err(AnnotationError::Yaml(_))
        ));
        let one = Annotation::parse(
            "width: 10\nheight: 10\nskeleton: [{name: hip, parent: null, loc: [1, 2.5]}]",
        )
        .unwrap();
        assert_eq!(one.position("hip"), Some(Vec2::new(1.0, 2.5)));
        assert!(matches!(
            one.body_points(),
            Err(AnnotationError::MissingJoint("torso"))
        ));
    }

    #[test]
    fn deep_nesting_and_aliases_are_refused_before_the_tree_is_built() {
        let deep = format!(
            "width: 10\nheight: 10\nskeleton:\n{}x\n",
            "- ".repeat(50_000)
        );
        assert!(matches!(
            Annotation::parse(&deep),
            Err(AnnotationError::TooDeep)
        ));
        // Nine aliases of nine aliases of …: a few lines that the loader makes billions of.
        let mut laughs = String::from("a0: &a0 [x, x, x, x, x, x, x, x, x]\n");
        for level in 1..9 {
            let row = vec![format!("*a{}", level - 1); 9].join(", ");
            laughs += &format!("a{level}: &a{level} [{row}]\n");
        }
        assert!(matches!(
            Annotation::parse(&laughs),
            Err(AnnotationError::Alias)
        ));
    }
}
