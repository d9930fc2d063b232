//! Which template joint each motion joint drives, found without a hand-written map: both
//! skeletons' body parts are recognised ([`crate::core::body::humanoid`]: names in the common
//! dialects, else the skeleton's shape) and the parts found on both are paired. A small RON
//! file can change pairs by name where the guess is wrong:
//!
//! ```ron
//! (pairs: {"LeftHandIndex1": Some("index_01_l"), "RHipJoint": None})
//! ```
//!
//! pairs the motion's `LeftHandIndex1` with the template's `index_01_l` and leaves
//! `RHipJoint` unmapped.

use crate::core::body::{
    Body,
    humanoid::{BodyJoint, HumanoidError, Side},
};
use crate::core::template::{Skeleton, SkinWeights};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;
use thiserror::Error;

/// Why no joint map could be made.
#[derive(Debug, Error)]
pub enum MappingError {
    #[error("the motion's skeleton: {0}")]
    Motion(HumanoidError),
    #[error("the template's skeleton: {0}")]
    Template(HumanoidError),
    #[error(
        "the motion's skeleton stands on {motion} legs and the template's on {template}: a motion plays on a template that stands as the motion's own skeleton does"
    )]
    Stance { motion: u8, template: u8 },
    #[error("the joint map names `{name}`, which the {skeleton}'s skeleton does not have")]
    UnknownJoint {
        name: String,
        skeleton: &'static str,
    },
    #[error("could not read the joint map {path}: {message}")]
    File { path: String, message: String },
}

/// Pairs to change in an automatic map: a motion joint's name and the template joint it
/// should drive (`None`: none).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
pub struct JointMapOverrides {
    pub pairs: BTreeMap<String, Option<String>>,
}

impl JointMapOverrides {
    pub fn parse(text: &str) -> Result<Self, MappingError> {
        ron::from_str(text).map_err(|e| MappingError::File {
            path: "(text)".into(),
            message: e.to_string(),
        })
    }

    pub fn load(path: &Path) -> Result<Self, MappingError> {
        let failed = |message: String| MappingError::File {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| failed(e.to_string()))?;
        ron::from_str(&text).map_err(|e| failed(e.to_string()))
    }
}

/// One motion joint and the template joint it drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointPair {
    pub motion: usize,
    pub template: usize,
    /// The body part both are, where the pair was found by part (not given by name).
    pub part: Option<BodyJoint>,
}

/// The motion joints that drive template joints; at most one pair per joint on each side.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointMap {
    /// In part order, then the pairs given by name.
    pub pairs: Vec<JointPair>,
}

/// The parts paired when both skeletons have them.
fn mapped_parts() -> Vec<BodyJoint> {
    let mut parts = vec![
        BodyJoint::Hips,
        BodyJoint::Spine,
        BodyJoint::Chest,
        BodyJoint::Neck,
        BodyJoint::Head,
    ];
    for side in Side::BOTH {
        parts.push(BodyJoint::Clavicle(side));
        parts.extend(BodyJoint::limbs(side).into_iter().flatten());
        parts.push(BodyJoint::Toes(side));
    }
    parts
}

/// Maps the `motion` skeleton's joints onto the `template`'s (whose `skin`, if given, tells
/// which joints carry the mesh), then applies `overrides`.
pub fn map_joints(
    motion: &Skeleton,
    template: &Skeleton,
    skin: Option<&SkinWeights>,
    overrides: &JointMapOverrides,
) -> Result<JointMap, MappingError> {
    let source = Body::recognise(motion, None).map_err(MappingError::Motion)?;
    let target = Body::recognise(template, skin).map_err(MappingError::Template)?;
    // Bodies of one plan map part to part.
    if source.legs() != target.legs() {
        return Err(MappingError::Stance {
            motion: source.legs(),
            template: target.legs(),
        });
    }
    let (source, target) = (source.humanoid(), target.humanoid());
    let mut pairs: Vec<JointPair> = mapped_parts()
        .into_iter()
        .filter_map(|part| {
            Some(JointPair {
                motion: source.get(part)?,
                template: target.get(part)?,
                part: Some(part),
            })
        })
        .collect();
    // Two parts on one joint (a neck that is also the head): the first part keeps it.
    let mut seen = (Vec::new(), Vec::new());
    pairs.retain(|p| {
        let fresh = !seen.0.contains(&p.motion) && !seen.1.contains(&p.template);
        seen.0.push(p.motion);
        seen.1.push(p.template);
        fresh
    });
    for (from, to) in &overrides.pairs {
        let find = |skeleton: &Skeleton, name: &str, which: &'static str| {
            skeleton
                .find(name)
                .ok_or_else(|| MappingError::UnknownJoint {
                    name: name.to_owned(),
                    skeleton: which,
                })
        };
        let m = find(motion, from, "motion")?;
        let t = to
            .as_deref()
            .map(|name| find(template, name, "template"))
            .transpose()?;
        pairs.retain(|p| p.motion != m && Some(p.template) != t);
        if let Some(t) = t {
            pairs.push(JointPair {
                motion: m,
                template: t,
                part: None,
            });
        }
    }
    Ok(JointMap { pairs })
}

impl JointMap {
    /// The template joint `motion` joint drives, if any.
    pub fn template_of(&self, motion: usize) -> Option<usize> {
        self.pairs
            .iter()
            .find(|p| p.motion == motion)
            .map(|p| p.template)
    }

    /// A table for a person to check: each pair's part, motion joint and template joint,
    /// then the motion joints left unmapped.
    pub fn table(&self, motion: &Skeleton, template: &Skeleton) -> String {
        let mut out = String::new();
        let width = motion
            .joints
            .iter()
            .map(|j| j.name.len())
            .max()
            .unwrap_or(0);
        for pair in &self.pairs {
            let part = pair
                .part
                .map(|p| format!("{p:?}"))
                .unwrap_or_else(|| "(by name)".into());
            let _ = writeln!(
                out,
                "{part:<18} {:<width$} -> {}",
                motion.joints[pair.motion].name, template.joints[pair.template].name
            );
        }
        let unmapped: Vec<&str> = (0..motion.joints.len())
            .filter(|&j| self.template_of(j).is_none())
            .map(|j| motion.joints[j].name.as_str())
            .collect();
        if !unmapped.is_empty() {
            let _ = writeln!(out, "not mapped: {}", unmapped.join(", "));
        }
        out
    }
}
