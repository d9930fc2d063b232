//! The template's body plan: which of its joints is which part of the body, and what the fit
//! asks of that — where the joints mark places on the template's outline (§4.1), how the
//! template is posed to the picture's joints (§3), which limb each vertex hangs from (so that
//! the skin is held inside the outline along its own limb), and where the head is (for the
//! back of the head, §4.5).
//!
//! The plan is chosen in one place, [`Body::recognise`], and the fit asks the [`Body`] rather
//! than a humanoid: a humanoid today ([`humanoid`]); a four-legged plan is another variant
//! with its own module, and the stages stay as they are.

pub mod humanoid;

use super::annotation::BodyPoints;
use super::correspond::TemplatePlaces;
use super::landmark::find_places;
use super::pose::{PoseTurns, adjust_pose};
use super::template::{Skeleton, SkinWeights, TemplateModel};
use super::view::FittingView;
use bevy::math::Vec2;
use humanoid::{BodyJoint, Humanoid, HumanoidError, Limb};

/// A template's body, as its plan reads its skeleton.
#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    Humanoid(Humanoid),
}

/// Which part of the body a vertex hangs from, as the fit sees it: the trunk, which meets
/// every limb, or one of the limbs that hang from it (numbered by the body plan), which
/// meets only the trunk and itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Region {
    Trunk,
    Limb(u8),
}

impl Region {
    /// Whether the two meet: every limb meets the trunk, and no limb another.
    pub fn meets(self, other: Region) -> bool {
        self == other || self == Region::Trunk || other == Region::Trunk
    }
}

impl Body {
    /// The body plan of `skeleton` (whose joints no vertex of `skin` is weighted to, where
    /// given, are passed over).
    pub fn recognise(
        skeleton: &Skeleton,
        skin: Option<&SkinWeights>,
    ) -> Result<Body, HumanoidError> {
        Humanoid::classify(skeleton, skin).map(Body::Humanoid)
    }

    /// The humanoid, for a humanoid body.
    pub fn humanoid(&self) -> Option<&Humanoid> {
        match self {
            Body::Humanoid(humanoid) => Some(humanoid),
        }
    }

    /// `template` posed so that its bones point as the picture's `joints` do (§3), if
    /// given, then turned by hand as `turns` say.
    pub fn pose(
        &self,
        template: &TemplateModel,
        joints: Option<&BodyPoints>,
        turns: &PoseTurns,
    ) -> TemplateModel {
        match self {
            Body::Humanoid(humanoid) => adjust_pose(template, humanoid, joints, turns),
        }
    }

    /// The places the body's joints mark on the template's outline (the silhouette
    /// vertices' picture places, `outline`), with `skeleton` at rest in `view`.
    pub fn outline_places(
        &self,
        skeleton: &Skeleton,
        view: &FittingView,
        outline: &[Vec2],
    ) -> TemplatePlaces {
        match self {
            Body::Humanoid(humanoid) => {
                let joints = skeleton.rest_positions();
                let body: BodyPoints = humanoid
                    .parts()
                    .into_iter()
                    .map(|(part, j)| (part, view.project_xy(joints[j])))
                    .collect();
                find_places(outline, &body).into_iter().collect()
            }
        }
    }

    /// Each vertex's region: that of the joint it is weighted to most.
    pub fn vertex_regions(&self, skeleton: &Skeleton, skin: &SkinWeights) -> Vec<Region> {
        match self {
            Body::Humanoid(humanoid) => humanoid
                .vertex_limbs(skeleton, skin)
                .into_iter()
                .map(humanoid_region)
                .collect(),
        }
    }

    /// The region a humanoid's `limb` is, on a humanoid body.
    pub fn limb_region(&self, limb: Limb) -> Option<Region> {
        match self {
            Body::Humanoid(_) => Some(humanoid_region(limb)),
        }
    }

    /// The joint the head hangs from (a humanoid's neck, or its head where it has no neck),
    /// if the body has a head.
    pub fn head_root(&self) -> Option<usize> {
        match self {
            Body::Humanoid(humanoid) => humanoid
                .get(BodyJoint::Neck)
                .or_else(|| humanoid.get(BodyJoint::Head)),
        }
    }
}

/// A humanoid limb as a region: the torso is the trunk, and the head, the arms and the legs
/// are its limbs.
fn humanoid_region(limb: Limb) -> Region {
    use humanoid::Side::{Left, Right};
    match limb {
        Limb::Torso => Region::Trunk,
        Limb::Head => Region::Limb(0),
        Limb::Arm(Left) => Region::Limb(1),
        Limb::Arm(Right) => Region::Limb(2),
        Limb::Leg(Left) => Region::Limb(3),
        Limb::Leg(Right) => Region::Limb(4),
    }
}
