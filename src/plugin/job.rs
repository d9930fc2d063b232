//! One fit as a background job: plain inputs copied from the assets, and everything the
//! scene needs built off the main thread — the pictures read out of their images, the mask
//! (estimated where asked), the fit (§3–4.4), its texture (§4.5), each
//! motion's clip, the props (Fig. 6) and the completed picture for the backdrop — so that the
//! frame that receives it only adds assets and spawns entities.

use super::error::PictureCharacterError;
use crate::character::{character_mesh, skinned_character_mesh, texture_image};
use crate::core::{
    Correspondence, FitOptions, FitRequest, FittedCharacter,
    annotation::BodyPoints,
    background::estimate_mask,
    compose::SceneLayout,
    contour::CoverageMask,
    inpaint::{Hole, complete},
    prop::fit_prop,
    template::TemplateModel,
    texture::{transfer_texture, transfer_texture_behind},
};
use crate::motion::{
    bvh::Motion,
    clip::{RootMotion, clip_for_template},
    mapping::JointMapOverrides,
};
use bevy::prelude::*;
use image::{DynamicImage, RgbaImage};

/// How far (pixels) the hole left by the character and props is grown past their coverage
/// before the picture is completed, so that their anti-aliased edges and strokes go too.
const HOLE_MARGIN: u32 = 2;

/// Where the character's coverage comes from, the mask image copied out of its asset.
pub(crate) enum JobMask {
    Alpha,
    Automatic,
    Image(Box<Image>),
}

/// What a fit works on, copied out of the assets.
pub(crate) struct FitJob {
    pub picture: Image,
    pub mask: JobMask,
    pub template: TemplateModel,
    pub correspondences: Vec<Correspondence>,
    pub joints: Option<BodyPoints>,
    /// Each motion's name and capture.
    pub motions: Vec<(String, Motion)>,
    /// Each prop's mask image and template.
    pub props: Vec<(Image, TemplateModel)>,
    pub backdrop: bool,
    pub root_motion: bool,
}

/// A prop's mesh (in the character's space) and texture.
pub(crate) struct PropParts {
    pub mesh: Mesh,
    pub texture: Image,
}

/// What a finished fit gives the scene.
pub(crate) struct FitOutcome {
    pub fitted: FittedCharacter,
    pub mesh: Mesh,
    pub texture: Image,
    pub clips: Vec<(String, AnimationClip)>,
    pub props: Vec<PropParts>,
    pub layout: SceneLayout,
    /// The picture with the character and props taken out, and the ground's colour.
    pub backdrop: Option<(Image, Color)>,
}

/// `image`'s pixels (the `input` named in errors).
fn pixels(image: Image, input: &'static str) -> Result<DynamicImage, PictureCharacterError> {
    image
        .try_into_dynamic()
        .map_err(|e| PictureCharacterError::Pixels {
            input,
            reason: e.to_string(),
        })
}

/// The grey mask `image` (the `input` named in errors) as coverage, if it is the picture's
/// size.
fn coverage(
    image: Image,
    input: &'static str,
    picture: &RgbaImage,
) -> Result<CoverageMask, PictureCharacterError> {
    let mask = pixels(image, input)?.to_luma8();
    if mask.dimensions() != picture.dimensions() {
        return Err(PictureCharacterError::MaskSize {
            input,
            width: mask.width(),
            height: mask.height(),
            picture_width: picture.width(),
            picture_height: picture.height(),
        });
    }
    Ok(CoverageMask::from_gray(&mask))
}

/// Runs the whole job.
pub(crate) fn run(job: FitJob) -> Result<FitOutcome, PictureCharacterError> {
    let picture = pixels(job.picture, "picture")?.to_rgba8();
    let mask = match job.mask {
        JobMask::Alpha => CoverageMask::from_alpha(&picture),
        JobMask::Automatic => estimate_mask(&picture),
        JobMask::Image(image) => coverage(*image, "mask", &picture)?,
    };
    let prop_inputs = job
        .props
        .into_iter()
        .map(|(image, template)| Ok((coverage(image, "prop mask", &picture)?, template)))
        .collect::<Result<Vec<_>, PictureCharacterError>>()?;
    let fitted = crate::core::fit(&FitRequest {
        template: job.template,
        mask: mask.clone(),
        correspondences: job.correspondences,
        joints: job.joints,
        view: None,
        options: FitOptions::default(),
    })?;
    let texture = transfer_texture(&picture, &mask, &fitted);
    let mut mesh = skinned_character_mesh(&fitted.model, Some(&texture));
    if fitted.model.skin.is_some() {
        // Bounds that follow the joints, so that a moving character is never culled.
        mesh.generate_skinned_mesh_bounds()
            .map_err(|e| PictureCharacterError::SkinBounds(e.to_string()))?;
    }
    let root = if job.root_motion {
        RootMotion::Travel
    } else {
        RootMotion::InPlace
    };
    let clips = job
        .motions
        .iter()
        .map(|(name, motion)| {
            clip_for_template(motion, &fitted.model, &JointMapOverrides::default(), root)
                .map(|clip| (name.clone(), clip))
                .map_err(|source| PictureCharacterError::Motion {
                    name: name.clone(),
                    source,
                })
        })
        .collect::<Result<Vec<_>, _>>()?;

    let feet = lowest_point(&fitted.model.mesh.positions, 2.0 / fitted.view.scale);
    let mut props = Vec::with_capacity(prop_inputs.len());
    let mut placed = Vec::with_capacity(prop_inputs.len());
    for (index, (prop_mask, template)) in prop_inputs.iter().enumerate() {
        let mut prop = fit_prop(template, prop_mask, &fitted.view)
            .map_err(|source| PictureCharacterError::Prop { index, source })?;
        prop.carry(feet, &fitted.view);
        // The character stands in front of its props: what it hides of them is not theirs.
        let texture = transfer_texture_behind(&picture, prop_mask, Some(&mask), &prop.fitted);
        props.push(PropParts {
            mesh: character_mesh(&prop.placed, Some(&texture)),
            texture: texture_image(&texture),
        });
        placed.push(prop.placed);
    }
    let models: Vec<_> = std::iter::once(&fitted.model.mesh)
        .chain(placed.iter().map(|p| &p.mesh))
        .collect();
    let layout = SceneLayout::new(fitted.view, picture.dimensions(), &models);

    let backdrop = if job.backdrop {
        let (width, height) = picture.dimensions();
        let holes: Vec<Hole> = std::iter::once(&mask)
            .chain(prop_inputs.iter().map(|(mask, _)| mask))
            .map(|mask| Hole::around(mask, HOLE_MARGIN))
            .collect();
        let inside = (0..width * height)
            .map(|i| holes.iter().any(|h| h.contains(i % width, i / width)))
            .collect();
        let completed = complete(&picture, &Hole::from_pixels(width, height, inside))?;
        let [r, g, b, _] = layout.ground_colour(&completed).0;
        Some((
            Image::from_dynamic(completed.into(), true, default()),
            Color::srgb_u8(r, g, b),
        ))
    } else {
        None
    };
    Ok(FitOutcome {
        fitted,
        mesh,
        texture: texture_image(&texture),
        clips,
        props,
        layout,
        backdrop,
    })
}

/// The middle of a character's lowest points (within `band` metres of the lowest): where it
/// stands.
fn lowest_point(positions: &[Vec3], band: f32) -> Vec3 {
    let lowest = positions.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let (lo, hi) = positions
        .iter()
        .filter(|p| p.y < lowest + band)
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    ((lo + hi) / 2.0).with_y(lowest)
}
