//! The character's 2D skeleton found in its outline alone: head, neck, chest, shoulders,
//! elbows, hands, hips, knees and feet, in picture pixels, each with how sure of it the
//! estimate is. With it a picture needs no annotated joints and no clicked correspondences:
//! the template is posed to it and fitted as to annotated joints (§3 names automatic pose as
//! future work; AnimatedDrawings asks a keypoint network for the same joints).
//!
//! A classical method, in three steps: the coverage on a coarse grid (`grid`), its medial
//! axis as a pruned tree (`medial`), and the tree's ends read as head, hands and feet, the
//! joints placed between them (`limbs`).
//!
//! It reads a figure with both arms apart from the body, seen from the front or
//! three-quarter, arms up, out or down, legs apart or drawn as one (four ends: its legs'
//! joints are then placed side by side in the one leg). A figure whose arms lie along its
//! body or whose hands meet it shows fewer ends, and is refused with
//! [`StickFigureError::TooFewEnds`]: then joints are placed by hand. For a four-legged
//! template the outline is read as a four-legged figure seen from its side (`four_legs`).

mod four_legs;
mod grid;
mod limbs;
mod medial;

use super::annotation::BodyPoints;
use super::body::Body;
use super::body::humanoid::{BodyJoint, Side};
use super::mask::CoverageMask;
use super::template::TemplateModel;
use bevy::math::{Vec2, Vec3};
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
    /// `template`'s own proportions, left and right taken together (a four-legged one's
    /// front legs as its arms); a person's ([`Default`]) where it has no body.
    pub fn of(template: &TemplateModel) -> LimbProportions {
        match template_body(template) {
            Some((body, rest)) => LimbProportions::of_body(&body, &rest),
            None => LimbProportions::default(),
        }
    }

    /// The proportions of `body`, its joints at `rest`.
    fn of_body(body: &Body, rest: &[Vec3]) -> LimbProportions {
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
        LimbProportions {
            arm: share(0),
            leg: share(1),
        }
    }
}

/// `template`'s body, and its joints at rest, where it has one.
fn template_body(template: &TemplateModel) -> Option<(Body, Vec<Vec3>)> {
    let skeleton = template.skeleton.as_ref()?;
    let body = Body::recognise(skeleton, template.skin.as_ref()).ok()?;
    Some((body, skeleton.rest_positions()))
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
        "the outline shows {found} ends where a four-legged figure seen from its side shows five or more (its head and four feet): legs drawn as one hide them; give its joints (a four-legged char_cfg.yaml)"
    )]
    TooFewEndsOnFour { found: usize },
}

impl StickFigure {
    /// The skeleton of the character covering `mask`, its limbs bent where `proportions`
    /// say.
    pub fn find(
        mask: &CoverageMask,
        proportions: LimbProportions,
    ) -> Result<StickFigure, StickFigureError> {
        StickFigure::read(mask, |grid, tree, significance| {
            let ends = limbs::classify(grid, tree, tree.tips(), grid.size())?;
            Ok(limbs::place(grid, tree, &ends, proportions, significance))
        })
    }

    /// The skeleton of the four-legged character covering `mask`, seen from its side, its
    /// legs bent where `proportions` say (the front legs' as the arms').
    pub fn find_on_four(
        mask: &CoverageMask,
        proportions: LimbProportions,
    ) -> Result<StickFigure, StickFigureError> {
        StickFigure::read(mask, |grid, tree, significance| {
            four_legs::place(grid, tree, &tree.tips(), proportions, significance)
        })
    }

    /// The skeleton of the character covering `mask`, read as `template` stands: on four
    /// legs or on two, its limbs bent where the template's are.
    pub fn for_template(
        mask: &CoverageMask,
        template: &TemplateModel,
    ) -> Result<StickFigure, StickFigureError> {
        match template_body(template) {
            Some((body, rest)) if body.is_four_legged() => {
                StickFigure::find_on_four(mask, LimbProportions::of_body(&body, &rest))
            }
            _ => StickFigure::find(mask, LimbProportions::of(template)),
        }
    }

    /// The joints that `place` finds in the medial tree of `mask`'s coarse grid (its side
    /// branches pruned below the significance it is given), in picture pixels.
    fn read(
        mask: &CoverageMask,
        place: impl FnOnce(&Grid, &MedialTree, f32) -> Result<limbs::PlacedJoints, StickFigureError>,
    ) -> Result<StickFigure, StickFigureError> {
        let grid = Grid::of(mask).ok_or(StickFigureError::Empty)?;
        let significance = SIGNIFICANCE * grid.size();
        let tree = MedialTree::of(&grid, significance).ok_or(StickFigureError::Empty)?;
        let joints = place(&grid, &tree, significance)?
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
