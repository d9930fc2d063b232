//! The character's 2D skeleton found in its outline alone: head, neck, chest, shoulders,
//! elbows, hands, hips, knees and feet, in picture pixels, each with how sure of it the
//! estimate is. With it a picture needs no annotated joints and no clicked correspondences:
//! the template is posed to it and fitted as to annotated joints (§3 names automatic pose as
//! future work; AnimatedDrawings asks a keypoint network for the same joints).
//!
//! A classical method, in three steps: the coverage on a coarse grid ([`grid`]), its medial
//! axis as a pruned tree ([`medial`]), and the tree's ends read as head, hands and feet, the
//! joints placed between them ([`limbs`]).
//!
//! It reads a figure with both arms apart from the body, seen from the front or
//! three-quarter, arms up, out or down, legs apart or drawn as one (four ends: its legs'
//! joints are then placed side by side in the one leg). A figure whose arms lie along its
//! body or whose hands meet it shows fewer ends, and is refused with
//! [`StickFigureError::TooFewEnds`]: then joints are placed by hand.

mod grid;
mod limbs;
mod medial;

use super::annotation::BodyPoints;
use super::body::Body;
use super::body::humanoid::{BodyJoint, Side};
use super::mask::CoverageMask;
use super::template::TemplateModel;
use bevy::math::Vec2;
use grid::Grid;
use medial::MedialTree;
use std::collections::BTreeMap;
use thiserror::Error;

/// A side branch of the medial axis shorter than this fraction of the figure's size is a
/// wobble of the outline, not a limb: fingers and tufts of hair are about this long.
const SIGNIFICANCE: f32 = 0.06;

/// Where an upper limb's middle joint lies, as a fraction of the limb's length from its root:
/// the template's own proportions, so that the pose adjustment bends it where it bends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimbProportions {
    /// The elbow, from the shoulder toward the hand.
    pub arm: f32,
    /// The knee, from the hip toward the foot.
    pub leg: f32,
}

impl LimbProportions {
    /// `template`'s own proportions, left and right taken together; a person's
    /// ([`Default`]) where it is no humanoid. A four-legged template is refused: the figure
    /// is read as one standing on two legs.
    pub fn of(template: &TemplateModel) -> Result<LimbProportions, StickFigureError> {
        let Some((body, rest)) = template.skeleton.as_ref().and_then(|skeleton| {
            let body = Body::recognise(skeleton, template.skin.as_ref()).ok()?;
            Some((body, skeleton.rest_positions()))
        }) else {
            return Ok(LimbProportions::default());
        };
        if body.is_four_legged() {
            return Err(StickFigureError::FourLegged);
        }
        let humanoid = body.humanoid();
        let at = |joint: BodyJoint| rest[humanoid.joint(joint)];
        // The upper segment's share of the limb, both sides' segments added.
        let share = |limb: usize| {
            let (mut upper, mut whole) = (0.0, 0.0);
            for side in Side::BOTH {
                let [root, middle, end] = BodyJoint::limbs(side)[limb];
                let first = at(root).distance(at(middle));
                upper += first;
                whole += first + at(middle).distance(at(end));
            }
            if whole > 0.0 { upper / whole } else { 0.5 }
        };
        Ok(LimbProportions {
            arm: share(0),
            leg: share(1),
        })
    }
}

impl Default for LimbProportions {
    /// A person's: upper arm and forearm, thigh and shin, about equal.
    fn default() -> Self {
        LimbProportions { arm: 0.5, leg: 0.5 }
    }
}

/// One joint found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatedJoint {
    /// Pixels, origin top-left, y down.
    pub position: Vec2,
    /// How sure the estimate is, 0 to 1: that its limb is one (it sticks out well past the
    /// body), and that the ends were told apart (no other reading of them came close).
    pub confidence: f32,
}

/// The joints found in a character's outline.
#[derive(Clone, Debug, PartialEq)]
pub struct StickFigure {
    pub joints: BTreeMap<BodyJoint, EstimatedJoint>,
}

/// Why no skeleton could be found in an outline.
#[derive(Debug, Error, PartialEq)]
pub enum StickFigureError {
    #[error(
        "the mask covers nothing, so there is no outline to find a skeleton in; give the character's mask (or a cut-out with a transparent background)"
    )]
    Empty,
    #[error(
        "the outline shows {found} ends where a figure shows four or five (head, two hands, its feet apart or together): arms along the body or hands touching it hide them; place the joints by hand (or give char_cfg.yaml)"
    )]
    TooFewEnds { found: usize },
    #[error(
        "the template stands on four legs, and a four-legged character's joints are not found in its outline yet; give its joints (a four-legged char_cfg.yaml: hip, torso, neck and each leg's hip, knee and foot, `_f` in front and `_b` behind) or its correspondences"
    )]
    FourLegged,
}

impl StickFigure {
    /// The skeleton of the character covering `mask`, its limbs bent where `proportions`
    /// say.
    pub fn find(
        mask: &CoverageMask,
        proportions: LimbProportions,
    ) -> Result<StickFigure, StickFigureError> {
        let grid = Grid::of(mask).ok_or(StickFigureError::Empty)?;
        let size = grid.size();
        let significance = SIGNIFICANCE * size;
        let tree = MedialTree::of(&grid, significance).ok_or(StickFigureError::Empty)?;
        let ends = limbs::classify(&grid, &tree, tree.tips(), size)?;
        let joints = limbs::place(&grid, &tree, &ends, proportions, significance)
            .into_iter()
            .map(|(joint, (cell, confidence))| {
                let position = grid.picture_position(cell);
                (
                    joint,
                    EstimatedJoint {
                        position,
                        confidence,
                    },
                )
            })
            .collect();
        Ok(StickFigure { joints })
    }

    /// The joints' positions, as annotated joints give them to the pose adjustment.
    pub fn body_points(&self) -> BodyPoints {
        self.joints
            .iter()
            .map(|(&joint, estimated)| (joint, estimated.position))
            .collect()
    }
}
