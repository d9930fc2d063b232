//! One fit as a background job: the inputs copied out of their assets, then off the main
//! thread the pictures read out of their images, the core's job run ([`crate::core::job`])
//! and its results made Bevy assets (the skinned mesh, the texture, each motion's clip, the
//! props' meshes, the room's), so that the frame that receives it only adds assets and
//! spawns entities.

use super::components::FitProgress;
use super::error::PictureCharacterError;
use crate::core::{
    Correspondence, CorrespondenceSource, FitOptions, MaskSource, PartSource, PoseTurns,
    annotation::BodyPoints,
    job::{self, CompanionJob, FinishedJob, Job, PropJob},
    template::TemplateModel,
    texture::{CharacterTexture, paint::TexturePaint},
};
use crate::draw::{character_mesh, skinned_character_mesh, surface_mesh, texture_image};
use crate::motion::{
    bvh::Motion,
    clip::{RootMotion, clip_of},
    retarget::Retargeted,
};
use bevy::prelude::*;
use bevy::render::render_resource::TextureFormat;
use image::{DynamicImage, GrayImage};

/// What a fit works on, copied out of the assets.
pub(crate) struct FitJob {
    pub picture: Image,
    pub mask: MaskSource<Image>,
    pub correspondences: CorrespondenceSource<Vec<Correspondence>, BodyPoints>,
    pub template: TemplateModel,
    pub pose: PoseTurns,
    /// Each part drawn in front, with its mask image.
    pub parts: Vec<PartSource<Image>>,
    pub paint: TexturePaint,
    pub options: FitOptions,
    /// Each motion's name and capture.
    pub motions: Vec<(String, Motion)>,
    /// The picture's other characters, each with its mask image.
    pub companions: Vec<CompanionJob<Image>>,
    /// Each prop's mask image and template.
    pub props: Vec<(Image, TemplateModel)>,
    pub backdrop: bool,
    pub root: RootMotion,
}

/// A prop's mesh (in the character's space) and texture.
pub(crate) struct PropParts {
    pub mesh: Mesh,
    pub texture: Image,
}

/// What a finished fit gives the scene: the core's job, kept for refits, and its assets.
pub(crate) struct FitOutcome {
    pub job: FinishedJob,
    pub character: CharacterParts,
    /// The picture's other characters' meshes (in their own spaces), textures and clips.
    pub companions: Vec<CharacterParts>,
    pub props: Vec<PropParts>,
    /// The room laid out behind and under the models.
    pub room: Option<RoomParts>,
}

/// A composed picture's room as meshes: the wall and the floor, textured by the picture
/// completed behind the models, and the plain wall and ground around them in their colours.
pub(crate) struct RoomParts {
    pub picture: Image,
    pub wall: Mesh,
    pub floor: Mesh,
    pub plain_wall: (Mesh, Color),
    pub ground: (Mesh, Color),
}

/// The fitted character's own assets: what a refit makes anew.
pub(crate) struct CharacterParts {
    pub mesh: Mesh,
    pub texture: Image,
    pub clips: Vec<(String, AnimationClip)>,
}

/// `image`'s pixels (the `input` named in errors).
fn pixels(mut image: Image, input: &'static str) -> Result<DynamicImage, PictureCharacterError> {
    // Bevy converts 8-bit colour only as sRGB; a mask made in code is often linear data of
    // the same bytes, read as they are.
    let format = &mut image.texture_descriptor.format;
    if *format == TextureFormat::Rgba8Unorm {
        *format = TextureFormat::Rgba8UnormSrgb;
    }
    image
        .try_into_dynamic()
        .map_err(|e| PictureCharacterError::Pixels {
            input,
            reason: e.to_string(),
        })
}

fn grey(image: Image, input: &'static str) -> Result<GrayImage, PictureCharacterError> {
    Ok(pixels(image, input)?.to_luma8())
}

/// Each part drawn in front with its mask's pixels (the mask images, copied out of their
/// assets already, read in place).
pub(crate) fn grey_parts(
    parts: Vec<PartSource<Image>>,
) -> Result<Vec<PartSource<GrayImage>>, PictureCharacterError> {
    parts
        .into_iter()
        .map(|part| {
            Ok(PartSource {
                limb: part.limb,
                mask: part.mask.map(|m| grey(m, "part mask")).transpose()?,
                strokes: part.strokes,
            })
        })
        .collect()
}

/// Runs the whole job, telling `progress` each stage as it starts.
pub(crate) fn run(
    job: FitJob,
    progress: &FitProgress,
) -> Result<FitOutcome, PictureCharacterError> {
    let root = job.root;
    let mask = match job.mask {
        MaskSource::Alpha => MaskSource::Alpha,
        MaskSource::Image(image) => MaskSource::Image(grey(image, "mask")?),
        MaskSource::Automatic => MaskSource::Automatic,
    };
    let props = job
        .props
        .into_iter()
        .map(|(mask, template)| {
            Ok(PropJob {
                mask: grey(mask, "prop mask")?,
                template,
            })
        })
        .collect::<Result<Vec<_>, PictureCharacterError>>()?;
    let parts = grey_parts(job.parts)?;
    let companions = (job.companions.into_iter())
        .map(|companion| companion.try_map_mask(|mask| grey(mask, "companion mask")))
        .collect::<Result<_, _>>()?;
    let finished = job::run_reporting(
        Job {
            picture: pixels(job.picture, "picture")?.to_rgba8(),
            mask,
            correspondences: job.correspondences,
            template: job.template,
            pose: job.pose,
            parts,
            paint: job.paint,
            options: job.options,
            motions: job.motions,
            companions,
            props,
            backdrop: job.backdrop,
        },
        |stage| progress.starting(stage),
    )?;
    let character = character_parts(&finished, root)?;
    let companions = (finished.companions.iter())
        .map(|companion| {
            let motions = &companion.motions;
            body_parts(&companion.fitted.model, &companion.texture, motions, root)
        })
        .collect::<Result<_, _>>()?;
    let props = finished
        .props
        .iter()
        .map(|prop| PropParts {
            mesh: character_mesh(&prop.prop.placed, Some(&prop.texture)),
            texture: texture_image(&prop.texture),
        })
        .collect();
    let room = finished.backdrop.as_ref().map(|backdrop| {
        let room = &backdrop.room;
        let [wall_colour, ground_colour] = backdrop
            .plain_colours
            .map(|image::Rgba([r, g, b, _])| Color::srgb_u8(r, g, b));
        let plain = |normal: Vec3, (centre, size): (Vec3, Vec2)| {
            let plane = Plane3d::new(normal, size / 2.0);
            plane.mesh().build().translated_by(centre)
        };
        RoomParts {
            picture: Image::from_dynamic(backdrop.picture.clone().into(), true, default()),
            wall: surface_mesh(&room.wall()),
            floor: surface_mesh(&room.floor()),
            plain_wall: (plain(Vec3::Z, room.plain_wall()), wall_colour),
            ground: (plain(Vec3::Y, room.ground()), ground_colour),
        }
    });
    Ok(FitOutcome {
        job: finished,
        character,
        companions,
        props,
        room,
    })
}

/// The fitted character's mesh (skinned, with bounds that follow its joints), texture and
/// clips, from `job` as it now is.
pub(crate) fn character_parts(
    job: &FinishedJob,
    root: RootMotion,
) -> Result<CharacterParts, PictureCharacterError> {
    body_parts(&job.fitted().model, &job.texture, &job.motions, root)
}

/// A fitted `model`'s mesh (skinned, with bounds that follow its joints), with `texture`,
/// and its `motions` as clips that play as `root` says.
fn body_parts(
    model: &TemplateModel,
    texture: &CharacterTexture,
    motions: &[(String, Retargeted)],
    root: RootMotion,
) -> Result<CharacterParts, PictureCharacterError> {
    let mut mesh = skinned_character_mesh(model, Some(texture));
    if model.skin.is_some() {
        // Bounds that follow the joints, so that a moving character is never culled.
        mesh.generate_skinned_mesh_bounds()
            .map_err(|e| PictureCharacterError::SkinBounds(e.to_string()))?;
    }
    let clips = match &model.skeleton {
        Some(skeleton) => motions
            .iter()
            .map(|(name, moved)| (name.clone(), clip_of(moved, skeleton, root)))
            .collect(),
        None => Vec::new(),
    };
    Ok(CharacterParts {
        mesh,
        texture: texture_image(texture),
        clips,
    })
}
