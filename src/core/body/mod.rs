//! The template's body plan: which of its joints is which part of the body, and what the fit
//! asks of that — where the joints mark places on the template's outline (§4.1), how the
//! template is posed to the picture's joints (§3), which limb each vertex hangs from (so that
//! the skin is held inside the outline along its own limb), and where the head is (for the
//! back of the head, §4.5).
//!
//! The plan is chosen in one place, [`Body::recognise`], and the fit asks the [`Body`] rather
//! than a humanoid: a humanoid ([`humanoid`]), or a four-legged body read through the
//! humanoid's joints and seen from its side ([`four_legged`]).

pub mod four_legged;
pub mod humanoid;

use super::annotation::BodyPoints;
use super::correspond::TemplatePlaces;
use super::landmark::find_places;
use super::pose::{LimbPose, PoseTurns, adjust_pose};
use super::template::{Skeleton, SkinWeights, TemplateModel};
use super::view::FittingView;
use bevy::math::Vec2;
use four_legged::FourLegged;
use humanoid::{BodyJoint, Humanoid, HumanoidError, Limb};

/// A template's body, as its plan reads its skeleton.
#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    Humanoid(Humanoid),
    FourLegged(FourLegged),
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
        let humanoid = Humanoid::classify(skeleton, skin)?;
        Ok(match FourLegged::recognise(&humanoid, skeleton) {
            Some(four_legged) => Body::FourLegged(four_legged),
            None => Body::Humanoid(humanoid),
        })
    }

    /// The body's joints as a humanoid's (a four-legged body's front legs are its arms).
    pub fn humanoid(&self) -> &Humanoid {
        match self {
            Body::Humanoid(humanoid) => humanoid,
            Body::FourLegged(four_legged) => &four_legged.joints,
        }
    }

    /// Whether the body stands on four legs, and so is drawn from its side.
    pub fn is_four_legged(&self) -> bool {
        matches!(self, Body::FourLegged(_))
    }

    /// How many legs the body stands on: a fit and a motion mix no bodies of two kinds.
    pub fn legs(&self) -> u8 {
        four_legged::legs(self.is_four_legged())
    }

    /// `template` posed so that its bones point as the picture's `joints` do (§3), if
    /// given, then turned by hand as `turns` say; a four-legged one turned side-on first,
    /// its legs aimed at the picture's joints ([`LimbPose::Aimed`]).
    pub fn pose(
        &self,
        template: &TemplateModel,
        joints: Option<&BodyPoints>,
        turns: &PoseTurns,
    ) -> TemplateModel {
        match self {
            Body::Humanoid(humanoid) => {
                adjust_pose(template, humanoid, joints, turns, LimbPose::Parallel)
            }
            Body::FourLegged(four_legged) => {
                let side_on = four_legged.side_on(template, joints);
                adjust_pose(
                    &side_on,
                    &four_legged.joints,
                    joints,
                    turns,
                    LimbPose::Aimed,
                )
            }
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
        let joints = skeleton.rest_positions();
        let body: BodyPoints = self
            .humanoid()
            .parts()
            .into_iter()
            .map(|(part, j)| (part, view.project_xy(joints[j])))
            .collect();
        find_places(outline, &body).into_iter().collect()
    }

    /// Each vertex's region: that of the joint it is weighted to most.
    pub fn vertex_regions(&self, skeleton: &Skeleton, skin: &SkinWeights) -> Vec<Region> {
        self.humanoid()
            .vertex_limbs(skeleton, skin)
            .into_iter()
            .map(humanoid_region)
            .collect()
    }

    /// The region a humanoid's `limb` is.
    pub fn limb_region(&self, limb: Limb) -> Region {
        humanoid_region(limb)
    }

    /// The joint the head hangs from (a humanoid's neck, or its head where it has no neck),
    /// if the body has a head.
    pub fn head_root(&self) -> Option<usize> {
        let humanoid = self.humanoid();
        humanoid
            .get(BodyJoint::Neck)
            .or_else(|| humanoid.get(BodyJoint::Head))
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
