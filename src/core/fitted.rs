//! What a fit gives: the fitted character with what the fit went through
//! ([`FittedCharacter`]), each stage's time ([`StageTimings`]), and why a fit failed
//! ([`FitError`]).

use super::body::{
    Body,
    humanoid::{BodyJoint, HumanoidError},
};
use super::contour::{ContourError, ContourLoop};
use super::correspond::CorrespondenceError;
use super::part::{FittedPart, PartError};
use super::request::Correspondence;
use super::silhouette::{SilhouetteError, SilhouetteLoop};
use super::solve::SolveError;
use super::template::TemplateModel;
use super::view::FittingView;
use bevy::math::Vec2;
use thiserror::Error;

/// The fitted character, in template space (Y-up metres), with what the fit went through.
#[derive(Clone, Debug)]
pub struct FittedCharacter {
    /// The template with its vertices and joints moved; same topology and weights.
    pub model: TemplateModel,
    /// The template after pose adjustment, before the fit changed its shape (the template
    /// itself when no joints were given).
    pub posed: TemplateModel,
    /// The template's body, where its plan was recognised (a fit to joints or landmarks).
    pub body: Option<Body>,
    pub view: FittingView,
    pub contour: ContourLoop,
    pub silhouette: SilhouetteLoop,
    /// The silhouette vertices' places on the contour (pixels), in silhouette order.
    pub silhouette_targets: Vec<Vec2>,
    /// The correspondences the fit used: a silhouette vertex and its contour point (pixels).
    pub pinned: Vec<(u32, Vec2)>,
    /// The limbs drawn in front of the body, each fitted to its own contour (§3).
    pub parts: Vec<FittedPart>,
    pub timings: StageTimings,
}

impl FittedCharacter {
    /// The correspondences the fit used, as vertex pairs: given back to a fit of the same
    /// template, they pin the same vertices to the same points.
    pub fn pinned_correspondences(&self) -> Vec<Correspondence> {
        self.pinned
            .iter()
            .map(|&(vertex, at)| Correspondence::vertex(vertex, at))
            .collect()
    }
}

/// Milliseconds spent in each stage. After a re-solve (a drag, new correspondences), the
/// stages it does not repeat (contour, pose, silhouette loop, factorisation) are zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimings {
    /// The contour loop C (§3).
    pub contour: f64,
    /// Recognising the template's body joints and posing it to the picture's joints (§3).
    pub pose: f64,
    /// The silhouette loop S in the fitting view (§3).
    pub silhouette: f64,
    /// Placing the correspondences on both loops and checking them (§4.1).
    pub correspond: f64,
    /// Spreading the other silhouette vertices along the contour (§4.1).
    pub silhouette_fit: f64,
    /// Factoring the skin system (§4.2), every holding round's but the last solve; after a
    /// settle, only the rounds' (the system without holds is the first fit's).
    pub factor: f64,
    /// One solve of the factored system (the heart of a drag,
    /// [`super::FitSession::drag`]): the fit's last, or the one a re-solve made.
    pub solve: f64,
    /// Unfolding what the skin fit left folded (on a first fit, finding the posed mesh's
    /// rest facing too).
    pub unfold: f64,
    /// Anchoring (on a first fit) and placing the joints (§4.3).
    pub skeleton: f64,
    pub thickness: f64,
    pub total: f64,
}

/// Why a fit failed.
#[derive(Debug, Error)]
pub enum FitError {
    #[error("picture mask: {0}")]
    Contour(#[from] ContourError),
    #[error("template silhouette: {0}")]
    Silhouette(#[from] SilhouetteError),
    #[error(transparent)]
    Correspondence(#[from] CorrespondenceError),
    #[error("template skeleton: {0}")]
    Humanoid(#[from] HumanoidError),
    #[error(
        "landmarks need a template with a skeleton; this template is rigid, so give vertex correspondences"
    )]
    LandmarksOnRigid,
    #[error(
        "a pose adjustment needs a template with a skeleton; this template is rigid, so leave its pose as it is"
    )]
    PoseOnRigid,
    #[error(
        "parts drawn in front need a template with a skeleton; this template is rigid, so give it one outline"
    )]
    PartsOnRigid,
    #[error(
        "the picture's joints stand on {drawn} legs but the template on {template}: give a template that stands as the drawing does (a four-legged drawing, a four-legged template such as the Khronos Fox)"
    )]
    Stance { drawn: u8, template: u8 },
    #[error(
        "the picture's {} is at ({}, {}), far outside the {width}×{height} picture: put each joint on the character",
        joint.describe(), at.x, at.y
    )]
    JointOutsidePicture {
        joint: BodyJoint,
        at: Vec2,
        width: u32,
        height: u32,
    },
    #[error(
        "correspondence {index}'s picture point is at ({}, {}), far outside the {width}×{height} picture: put it on the character's outline",
        at.x, at.y
    )]
    CorrespondenceOutsidePicture {
        index: usize,
        at: Vec2,
        width: u32,
        height: u32,
    },
    #[error("part in front: {0}")]
    Part(#[from] PartError),
    #[error("skin fit: {0}")]
    Skin(#[from] SolveError),
    #[error("there is no correspondence {index} to move: the fit has {count}")]
    NoSuchCorrespondence { index: usize, count: usize },
}
