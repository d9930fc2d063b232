//! What a fit is asked: the template, the character's coverage, the correspondences or the
//! joints they come from, and the options; and the sources a whole job names them by
//! ([`MaskSource`], [`CorrespondenceSource`]), one enum each for every front end.

use super::annotation::BodyPoints;
use super::body::humanoid::Limb;
use super::deform::{depth::DepthRule, silhouette::SilhouetteSpacing, skin::SkinEnergy};
use super::landmark::Landmark;
use super::mask::CoverageMask;
use super::part::OccludingPart;
use super::picture::PictureLimits;
use super::pose::PoseTurns;
use super::template::TemplateModel;
use super::texture::paint::TexturePaint;
use super::view::FittingView;
use bevy::math::Vec2;
use bevy::reflect::Reflect;
use serde::{Deserialize, Serialize};
use std::convert::Infallible;

/// The template side of a correspondence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TemplatePoint {
    /// A vertex on the template's silhouette.
    Vertex(u32),
    /// A body place, found on the template's silhouette from its skeleton.
    Landmark(Landmark),
}

/// One correspondence as the user gives it: a place on the template's silhouette and the
/// picture point (pixels) it should go to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correspondence {
    pub template: TemplatePoint,
    pub picture: Vec2,
}

impl Correspondence {
    pub fn vertex(vertex: u32, picture: Vec2) -> Self {
        Correspondence {
            template: TemplatePoint::Vertex(vertex),
            picture,
        }
    }

    pub fn landmark(landmark: Landmark, picture: Vec2) -> Self {
        Correspondence {
            template: TemplatePoint::Landmark(landmark),
            picture,
        }
    }
}

/// Everything a fit needs.
#[derive(Clone, Debug)]
pub struct FitRequest {
    pub template: TemplateModel,
    /// The character's coverage in the picture.
    pub mask: CoverageMask,
    /// Correspondences given by hand. When there are none, they come from `joints`.
    pub correspondences: Vec<Correspondence>,
    /// The picture's annotated joints (pixels), if any: the template is first posed to them
    /// (§3), and without hand-given correspondences they give the correspondences too
    /// (landmarks and both sides of each limb).
    pub joints: Option<BodyPoints>,
    /// Turns of the template's joints by hand, after the pose from `joints` (§3).
    pub pose: PoseTurns,
    /// Limbs drawn in front of the body, each with its own coverage (§3).
    pub parts: Vec<OccludingPart>,
    /// The view to fit in; `None` places the template over the contour's bounding box.
    pub view: Option<FittingView>,
    pub options: FitOptions,
}

/// How to fit, where there is a choice.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitOptions {
    /// The skin fit's shape energy (§4.2).
    pub energy: SkinEnergy,
    /// How silhouette vertices are spread between correspondences (§4.1).
    pub spacing: SilhouetteSpacing,
    /// What becomes of a correspondence whose vertex is not on the silhouette.
    pub off_outline: OffOutline,
    /// How deep each part is made (§4.4, or by what each part is).
    pub depth: DepthRule,
    /// How large a picture may be fitted.
    pub picture: PictureLimits,
}

/// What becomes of a correspondence given on a vertex that is not on the template's
/// silhouette in the fit's view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OffOutline {
    /// It is refused (a file naming an inner vertex is a mistake to put right).
    #[default]
    Refuse,
    /// It is carried to the silhouette vertex nearest to that vertex in the view (dropped
    /// where another correspondence has that vertex): what a change of pose asks, since
    /// the vertices on the outline change with the pose.
    Carry,
}

/// Where the character's coverage in the picture comes from. `Mask` is how a mask picture is
/// held where the source is named: its pixels in a [`super::job::Job`], an asset handle in
/// the plugin, a path in a project file or on the command line.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Reflect)]
pub enum MaskSource<Mask> {
    /// The picture's alpha (a cut-out).
    #[default]
    Alpha,
    /// A grey mask of the picture's size: white on the character.
    Image(Mask),
    /// Estimated from the picture's background ([`super::background`]): for a drawing on
    /// paper, or a character on a plain background.
    Automatic,
}

impl<Mask> MaskSource<Mask> {
    /// The same source with its mask picture turned into another form (loaded, say); the
    /// first error stops it.
    pub fn try_map<Other, E>(
        &self,
        f: impl FnOnce(&Mask) -> Result<Other, E>,
    ) -> Result<MaskSource<Other>, E> {
        Ok(match self {
            MaskSource::Alpha => MaskSource::Alpha,
            MaskSource::Image(mask) => MaskSource::Image(f(mask)?),
            MaskSource::Automatic => MaskSource::Automatic,
        })
    }

    /// The same source with its mask picture turned into another form.
    pub fn map<Other>(&self, f: impl FnOnce(&Mask) -> Other) -> MaskSource<Other> {
        let Ok(source) = self.try_map(|mask| Ok::<_, Infallible>(f(mask)));
        source
    }
}

/// A limb drawn in front of the body (§3) and where the picture shows it: a grey mask of the
/// picture's size, white on the part, held as [`MaskSource`] holds its mask (pixels in a
/// job, an asset handle in the plugin, a path in a project file), and brush strokes painted
/// over it (in picture pixels, their colours aside), each adding to the other.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Reflect)]
pub struct PartSource<Mask> {
    pub limb: Limb,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<Mask>,
    #[serde(default, skip_serializing_if = "TexturePaint::is_empty")]
    pub strokes: TexturePaint,
}

impl<Mask> PartSource<Mask> {
    /// A part marked by a mask alone.
    pub fn masked(limb: Limb, mask: Mask) -> Self {
        PartSource {
            limb,
            mask: Some(mask),
            strokes: TexturePaint::default(),
        }
    }

    /// A part marked by brush strokes alone.
    pub fn brushed(limb: Limb, strokes: TexturePaint) -> Self {
        PartSource {
            limb,
            mask: None,
            strokes,
        }
    }

    /// The same part with its mask turned into another form (loaded, say).
    pub fn try_map<Other, E>(
        &self,
        f: impl FnOnce(&Mask) -> Result<Other, E>,
    ) -> Result<PartSource<Other>, E> {
        Ok(PartSource {
            limb: self.limb,
            mask: self.mask.as_ref().map(f).transpose()?,
            strokes: self.strokes.clone(),
        })
    }

    /// The same part with its mask turned into another form.
    pub fn map<Other>(&self, f: impl FnOnce(&Mask) -> Other) -> PartSource<Other> {
        let Ok(part) = self.try_map(|mask| Ok::<_, Infallible>(f(mask)));
        part
    }
}

/// How the template's silhouette is matched to the character's outline (§4.1). `Pairs` and
/// `Joints` are how a correspondence file and a joints file are held where the source is
/// named: read in a [`super::job::Job`], asset handles in the plugin, paths in a project file
/// or on the command line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Reflect)]
pub enum CorrespondenceSource<Pairs, Joints> {
    /// Correspondences placed by hand (by vertex or landmark, and a picture point), as a
    /// correspondence file holds them ([`super::correspondence_file`]).
    #[serde(alias = "File")]
    Pairs(Pairs),
    /// The picture's annotated joints (AnimatedDrawings' `char_cfg.yaml`): the template is
    /// posed to them (§3) and the correspondences are found from them.
    Joints(Joints),
    /// Correspondences placed by hand on the template posed to the picture's joints: what a
    /// fit from joints becomes once a person has edited its correspondences (the pose stays
    /// the joints', the pairs are theirs).
    Posed { joints: Joints, pairs: Pairs },
    /// Found from the picture alone: the template posed to the joints found in the
    /// character's outline ([`super::stick_figure`]) and the correspondences found from them.
    Automatic,
    /// Correspondences placed by hand on the template posed to the joints found in the
    /// outline: what an automatic fit becomes once a person has edited its correspondences
    /// (the joints are found again, the same, from the same outline).
    AutomaticPosed { pairs: Pairs },
}

/// What a [`CorrespondenceSource`] poses the template to before it is fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PosedTo<Joints> {
    /// Its rest pose (correspondences placed by hand, on no joints).
    Rest,
    /// The picture's annotated joints.
    Joints(Joints),
    /// The joints found in the character's outline.
    JointsFound,
}

impl<Pairs, Joints> CorrespondenceSource<Pairs, Joints> {
    /// The same source with its file turned into another form (loaded, say); the first
    /// error stops it.
    pub fn try_map<P, J, E>(
        &self,
        pairs: impl FnOnce(&Pairs) -> Result<P, E>,
        joints: impl FnOnce(&Joints) -> Result<J, E>,
    ) -> Result<CorrespondenceSource<P, J>, E> {
        Ok(match self {
            CorrespondenceSource::Pairs(p) => CorrespondenceSource::Pairs(pairs(p)?),
            CorrespondenceSource::Joints(j) => CorrespondenceSource::Joints(joints(j)?),
            CorrespondenceSource::Posed {
                joints: j,
                pairs: p,
            } => CorrespondenceSource::Posed {
                joints: joints(j)?,
                pairs: pairs(p)?,
            },
            CorrespondenceSource::Automatic => CorrespondenceSource::Automatic,
            CorrespondenceSource::AutomaticPosed { pairs: p } => {
                CorrespondenceSource::AutomaticPosed { pairs: pairs(p)? }
            }
        })
    }

    /// The same source with its file turned into another form.
    pub fn map<P, J>(
        &self,
        pairs: impl FnOnce(&Pairs) -> P,
        joints: impl FnOnce(&Joints) -> J,
    ) -> CorrespondenceSource<P, J> {
        let Ok(source) =
            self.try_map::<_, _, std::convert::Infallible>(|p| Ok(pairs(p)), |j| Ok(joints(j)));
        source
    }

    /// What the template is posed to before it is fitted.
    pub fn posed_to(&self) -> PosedTo<&Joints> {
        match self {
            CorrespondenceSource::Pairs(_) => PosedTo::Rest,
            CorrespondenceSource::Joints(joints) | CorrespondenceSource::Posed { joints, .. } => {
                PosedTo::Joints(joints)
            }
            CorrespondenceSource::Automatic | CorrespondenceSource::AutomaticPosed { .. } => {
                PosedTo::JointsFound
            }
        }
    }

    /// The pairs given by hand, if any.
    pub fn pairs(&self) -> Option<&Pairs> {
        match self {
            CorrespondenceSource::Pairs(pairs)
            | CorrespondenceSource::Posed { pairs, .. }
            | CorrespondenceSource::AutomaticPosed { pairs } => Some(pairs),
            CorrespondenceSource::Joints(_) | CorrespondenceSource::Automatic => None,
        }
    }

    /// The joints the template is posed to, if any.
    pub fn joints(&self) -> Option<&Joints> {
        match self {
            CorrespondenceSource::Joints(joints) | CorrespondenceSource::Posed { joints, .. } => {
                Some(joints)
            }
            CorrespondenceSource::Pairs(_)
            | CorrespondenceSource::Automatic
            | CorrespondenceSource::AutomaticPosed { .. } => None,
        }
    }

    /// `pairs` in place of the correspondences this source gives, on the same pose: what
    /// a fit of this source becomes when its correspondences are edited.
    pub fn with_pairs(&self, pairs: Pairs) -> Self
    where
        Joints: Clone,
    {
        match self {
            CorrespondenceSource::Joints(joints) | CorrespondenceSource::Posed { joints, .. } => {
                CorrespondenceSource::Posed {
                    joints: joints.clone(),
                    pairs,
                }
            }
            CorrespondenceSource::Automatic | CorrespondenceSource::AutomaticPosed { .. } => {
                CorrespondenceSource::AutomaticPosed { pairs }
            }
            CorrespondenceSource::Pairs(_) => CorrespondenceSource::Pairs(pairs),
        }
    }
}
