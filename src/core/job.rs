//! A whole job, the one way every front end (the plugin, the tool, the editor) turns a
//! picture into a character: the sources read into a [`Job`], then [`run`] finds the
//! character's coverage (given, from alpha, or estimated), fits the template (§3–4.4) in a
//! [`FitSession`] that is kept for re-solves, makes its texture (§4.5), retargets each
//! motion onto the fitted skeleton, fits the other characters of the picture beside it (each
//! to its own mask, in parallel) and the props (Fig. 6), stands them all where the picture
//! shows them ([`super::standing`]) and completes the picture behind them for a backdrop.

use super::annotation::BodyPoints;
use super::background::estimate_mask;
use super::compose::{Placement, SceneLayout, SceneModel, ScenePlacements, feet_of};
use super::fitted::{FitError, FittedCharacter};
use super::horizon::floor_horizon;
use super::inpaint::{Hole, InpaintError, complete};
use super::mask::CoverageMask;
use super::part::OccludingPart;
use super::pose::PoseTurns;
use super::prop::{FittedProp, fit_prop};
use super::request::{
    Correspondence, CorrespondenceSource, FitOptions, FitRequest, MaskSource, OffOutline,
    PartSource,
};
use super::room::{Room, find_ground_line};
use super::session::{FitSession, Refit, fit};
use super::standing::{Standing, Support, into_scene, stood_at};
use super::stick_figure::{StickFigure, StickFigureError};
use super::template::{TemplateModel, TriMesh};
use super::texture::{CharacterTexture, TextureCrop, paint::TexturePaint, transfer_texture_behind};
use super::view::FittingView;
use crate::motion::bvh::Motion;
use crate::motion::clip::{ClipError, retarget_onto};
use crate::motion::mapping::JointMapOverrides;
use crate::motion::retarget::Retargeted;
use bevy::math::{Mat4, Vec3};
use image::{GrayImage, Rgba, RgbaImage};
use std::time::Instant;
use thiserror::Error;

/// How far (pixels) the hole left by the character and props is grown past their coverage
/// before the picture is completed, so that their anti-aliased edges and strokes go too.
const HOLE_MARGIN: u32 = 2;

/// Everything a job works on, read out of its files or assets.
#[derive(Clone, Debug)]
pub struct Job {
    pub picture: RgbaImage,
    pub mask: MaskSource<GrayImage>,
    pub correspondences: CorrespondenceSource<Vec<Correspondence>, BodyPoints>,
    pub template: TemplateModel,
    /// Turns of the template's joints by hand, after the pose from the joints (§3).
    pub pose: PoseTurns,
    /// Limbs drawn in front of the body, each with its own mask (§3).
    pub parts: Vec<PartSource<GrayImage>>,
    /// Strokes painted on the texture by hand (§4.5).
    pub paint: TexturePaint,
    pub options: FitOptions,
    /// Each motion's name and capture, to retarget onto the fitted character.
    pub motions: Vec<(String, Motion)>,
    /// The other characters drawn in the picture, each fitted to its own mask.
    pub companions: Vec<CompanionJob>,
    /// The rigid objects in the picture to fit beside the character.
    pub props: Vec<PropJob>,
    /// Whether to complete the picture where the character and props were, for a backdrop.
    pub backdrop: bool,
}

/// Another character drawn in the picture: its coverage (a grey mask of the picture's size),
/// its template, how the template is matched to its outline, and its motions. It is fitted
/// as the first character is, without turns by hand, parts drawn in front or paint. (A
/// front end holds its mask as it reads images, until the job reads the pixels: `Mask`.)
#[derive(Clone, Debug)]
pub struct CompanionJob<Mask = GrayImage> {
    pub mask: Mask,
    pub template: TemplateModel,
    pub correspondences: CorrespondenceSource<Vec<Correspondence>, BodyPoints>,
    pub motions: Vec<(String, Motion)>,
}

impl<Mask> CompanionJob<Mask> {
    /// The same companion, its mask read by `read`.
    pub fn try_map_mask<M, E>(
        self,
        read: impl FnOnce(Mask) -> Result<M, E>,
    ) -> Result<CompanionJob<M>, E> {
        Ok(CompanionJob {
            mask: read(self.mask)?,
            template: self.template,
            correspondences: self.correspondences,
            motions: self.motions,
        })
    }
}

/// A rigid object in the picture: its coverage (a grey mask of the picture's size) and a
/// template without a skin.
#[derive(Clone, Debug)]
pub struct PropJob {
    pub mask: GrayImage,
    pub template: TemplateModel,
}

/// Why a job failed. Each error names the input that was wrong and how to put it right.
#[derive(Debug, Error)]
pub enum JobError {
    #[error(
        "the {input} is {width}×{height} but the picture is {picture_width}×{picture_height}; give the mask made for this picture"
    )]
    MaskSize {
        /// "mask", "part mask" or "prop mask".
        input: &'static str,
        width: u32,
        height: u32,
        picture_width: u32,
        picture_height: u32,
    },
    /// No skeleton was found in the outline for automatic correspondences.
    #[error(transparent)]
    StickFigure(#[from] StickFigureError),
    #[error(transparent)]
    Fit(#[from] FitError),
    #[error("motion `{name}`: {source}")]
    Motion {
        /// The motion's place in [`Job::motions`], and its name.
        index: usize,
        name: String,
        source: ClipError,
    },
    #[error("prop {index}: {source}")]
    Prop { index: usize, source: FitError },
    #[error("companion {index} (the picture's other characters, counted from 0): {source}")]
    Companion { index: usize, source: Box<JobError> },
    #[error(
        "the picture is {width}×{height} pixels, more than the {max_side} a side a fit takes; scale it down, or raise FitOptions::picture if it must be this large"
    )]
    PictureTooLarge {
        width: u32,
        height: u32,
        max_side: u32,
    },
    #[error("the picture could not be completed for the backdrop: {0}")]
    Backdrop(#[from] InpaintError),
}

/// A job done: the fitted character (its session kept for re-solves) with its texture and
/// motions, the props, where they all lie, and the backdrop.
pub struct FinishedJob {
    pub picture: RgbaImage,
    /// The character's coverage, as given or estimated.
    pub mask: CoverageMask,
    /// The picture's joints, annotated or estimated, where the correspondences came from
    /// them.
    pub joints: Option<BodyPoints>,
    /// The joints estimated from the outline, each with its confidence, where the
    /// correspondences were automatic.
    pub estimate: Option<StickFigure>,
    /// The template as given (before its pose is adjusted), the turns of its joints by hand,
    /// and the options it is fitted with: what a change of pose fits afresh.
    pub template: TemplateModel,
    pub pose: PoseTurns,
    pub options: FitOptions,
    /// The limbs drawn in front of the body, which a change of pose fits again.
    pub parts: Vec<OccludingPart>,
    pub session: FitSession,
    pub texture: CharacterTexture,
    /// The picture's part of the character's texture (with the strokes painted on it by
    /// hand), which each refit's texture shares.
    pub texture_crop: TextureCrop,
    /// Each motion's name and its retargeted frames, in the job's order.
    pub motions: Vec<(String, Retargeted)>,
    /// The picture's other characters, fitted and stood in the scene.
    pub companions: Vec<FittedCompanion>,
    pub props: Vec<TexturedProp>,
    pub layout: SceneLayout,
    /// The picture with the character and props taken out, completed, and the colour of the
    /// ground under them.
    pub backdrop: Option<Backdrop>,
    /// How long the texture took (milliseconds); the fit's own stages are in its timings.
    pub texture_ms: f64,
}

/// Another character of the picture, fitted in a view of its own and stood in the scene.
pub struct FittedCompanion {
    /// The fit, in the companion's own space (its fitting view's).
    pub fitted: FittedCharacter,
    pub mask: CoverageMask,
    /// The joints it was posed to, annotated or estimated.
    pub joints: Option<BodyPoints>,
    /// Its texture (without what stands in front of it).
    pub texture: CharacterTexture,
    /// Each motion's name and its retargeted frames, in the job's order.
    pub motions: Vec<(String, Retargeted)>,
    /// From its own space into the scene's: a uniform scale and a move.
    pub to_scene: Mat4,
    /// What it stands on: where the scene has a room, it is stood on that; without one it
    /// stays as drawn.
    pub support: Support,
}

impl FittedCompanion {
    /// Where it stands in the scene's space: the middle of its lowest points.
    pub fn feet(&self) -> Vec3 {
        let feet = feet_of(&self.fitted.model.mesh.positions, &self.fitted.view);
        self.to_scene.transform_point3(feet)
    }

    /// The transform from its own space to where `placement` stands it in the scene.
    pub fn placed(&self, placement: &Placement) -> Mat4 {
        placement.transform(self.feet()) * self.to_scene
    }
}

/// A prop fitted and textured (without what stands in front of it).
pub struct TexturedProp {
    pub prop: FittedProp,
    pub texture: CharacterTexture,
}

/// The picture completed behind the models, its room laid out in 3D, and the colours of the
/// plain wall and ground around the picture's, taken from its wall and floor.
pub struct Backdrop {
    pub picture: RgbaImage,
    pub room: Room,
    pub plain_colours: [Rgba<u8>; 2],
}

/// `mask` (the `input` named in errors) as coverage, if it is the picture's size.
pub fn coverage(
    mask: &GrayImage,
    input: &'static str,
    (picture_width, picture_height): (u32, u32),
) -> Result<CoverageMask, JobError> {
    if mask.dimensions() != (picture_width, picture_height) {
        return Err(JobError::MaskSize {
            input,
            width: mask.width(),
            height: mask.height(),
            picture_width,
            picture_height,
        });
    }
    Ok(CoverageMask::from_gray(mask))
}

/// The parts drawn in front of the body (§3) of a picture of `size` pixels, each marked by
/// its mask, its brush strokes or both.
pub fn occluding_parts(
    parts: &[PartSource<GrayImage>],
    size: (u32, u32),
) -> Result<Vec<OccludingPart>, JobError> {
    parts
        .iter()
        .map(|part| {
            let mask = part
                .mask
                .as_ref()
                .map(|mask| coverage(mask, "part mask", size))
                .transpose()?;
            Ok(OccludingPart::marked(
                part.limb,
                size,
                mask.as_ref(),
                &part.strokes.0,
            ))
        })
        .collect()
}

/// The character's coverage in `picture` from `source`.
pub fn character_coverage(
    source: &MaskSource<GrayImage>,
    picture: &RgbaImage,
) -> Result<CoverageMask, JobError> {
    Ok(match source {
        MaskSource::Alpha => CoverageMask::from_alpha(picture),
        MaskSource::Image(mask) => coverage(mask, "mask", picture.dimensions())?,
        MaskSource::Automatic => estimate_mask(picture),
    })
}

/// The parts of a job, in the order it does them: what a report of its progress names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum JobStage {
    /// The character's coverage: given, from the picture's alpha, or estimated.
    Coverage,
    /// The template fitted to it (§3–4.4), and the picture's other characters to theirs.
    Fit,
    /// The motions retargeted onto the fitted skeleton.
    Motions,
    /// The props fitted, and every model stood where the picture shows it.
    Props,
    /// The textures (§4.5), each without what stands in front of it.
    Texture,
    /// The picture completed behind the character and props.
    Backdrop,
}

impl JobStage {
    pub const ALL: [JobStage; 6] = [
        JobStage::Coverage,
        JobStage::Fit,
        JobStage::Motions,
        JobStage::Props,
        JobStage::Texture,
        JobStage::Backdrop,
    ];

    /// What the job is doing in this stage, as a progress report says it.
    pub fn describe(self) -> &'static str {
        match self {
            JobStage::Coverage => "finding the character",
            JobStage::Fit => "fitting the template",
            JobStage::Motions => "retargeting the motions",
            JobStage::Props => "fitting the props",
            JobStage::Texture => "texturing",
            JobStage::Backdrop => "completing the picture behind",
        }
    }
}

/// Runs the whole job.
pub fn run(job: Job) -> Result<FinishedJob, JobError> {
    run_reporting(job, |_| {})
}

/// Runs the whole job, telling `starting` each of its stages as it starts, every stage in
/// the order of [`JobStage::ALL`].
pub fn run_reporting(
    job: Job,
    mut starting: impl FnMut(JobStage),
) -> Result<FinishedJob, JobError> {
    let Job {
        picture,
        mask,
        correspondences,
        template,
        pose,
        parts,
        paint,
        options,
        motions,
        companions: companion_jobs,
        props: prop_jobs,
        backdrop,
    } = job;
    let (width, height) = picture.dimensions();
    let max_side = options.picture.max_side;
    if width.max(height) > max_side {
        return Err(JobError::PictureTooLarge {
            width,
            height,
            max_side,
        });
    }
    starting(JobStage::Coverage);
    let size = picture.dimensions();
    let mask = character_coverage(&mask, &picture)?;
    let parts = occluding_parts(&parts, size)?;
    let prop_masks = prop_jobs
        .iter()
        .map(|prop| coverage(&prop.mask, "prop mask", size))
        .collect::<Result<Vec<_>, _>>()?;
    let companion_masks = companion_jobs
        .iter()
        .enumerate()
        .map(|(index, companion)| {
            coverage(&companion.mask, "companion mask", size).map_err(|e| in_companion(index, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let estimate = match correspondences {
        CorrespondenceSource::Automatic | CorrespondenceSource::AutomaticPosed { .. } => {
            Some(StickFigure::for_template(&mask, &template)?)
        }
        _ => None,
    };
    let joints = match &estimate {
        Some(found) => Some(found.body_points()),
        None => correspondences.joints().cloned(),
    };
    let correspondences = correspondences.pairs().cloned().unwrap_or_default();
    let request = FitRequest {
        template,
        mask: mask.clone(),
        correspondences,
        joints,
        pose,
        parts,
        view: None,
        options,
    };
    starting(JobStage::Fit);
    // The job already runs off the frame (on Bevy's async compute pool, or in the tool); the
    // other characters are fitted beside the first on threads of its own, so that a picture
    // of several takes about as long as its slowest fit.
    let (session, companions) = std::thread::scope(|scope| {
        let fits: Vec<_> = (companion_jobs.iter().zip(&companion_masks))
            .map(|(companion, mask)| scope.spawn(move || fit_companion(companion, mask, options)))
            .collect();
        let session = FitSession::start(&request);
        let companions: Vec<_> = fits
            .into_iter()
            .map(|fit| {
                fit.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect();
        (session, companions)
    });
    let session = session?;
    let companions = (companions.into_iter().enumerate())
        .map(|(index, fitted)| fitted.map_err(|e| in_companion(index, e)))
        .collect::<Result<Vec<_>, _>>()?;
    let fitted = session.fitted();
    let view = fitted.view;
    starting(JobStage::Motions);
    let motions = retarget_motions(
        motions.iter().map(|(name, motion)| (name.as_str(), motion)),
        fitted,
    )?;

    starting(JobStage::Props);
    let feet = feet_of(&fitted.model.mesh.positions, &view);
    let mut props = Vec::with_capacity(prop_jobs.len());
    // The height each prop carries a character at, once it does.
    let mut carried = Vec::with_capacity(prop_jobs.len());
    for (index, (prop_job, prop_mask)) in prop_jobs.iter().zip(&prop_masks).enumerate() {
        let mut prop = fit_prop(&prop_job.template, prop_mask, &view)
            .map_err(|source| JobError::Prop { index, source })?;
        carried.push(prop.carry(feet, &view).then_some(feet.y));
        props.push(prop);
    }
    let first_support = carried.iter().position(Option::is_some);
    let layout = scene_layout(fitted, &props, &[], size);
    // Every model's coverage: the holes the backdrop is completed in.
    let holes: Vec<&CoverageMask> = (std::iter::once(&mask))
        .chain(&companion_masks)
        .chain(&prop_masks)
        .collect();
    let backdrop_room = backdrop.then(|| {
        let feet_row = layout.ground_row();
        let ground_line = find_ground_line(&picture, &holes, feet_row);
        let horizon = floor_horizon(&picture, &holes, ground_line.unwrap_or(feet_row));
        (
            ground_line,
            horizon,
            Room::new(&layout, ground_line, horizon).camera,
        )
    });
    let eye = backdrop_room.map(|(_, _, camera)| camera.eye);
    let floor = layout.ground_height;
    let stood: Vec<_> = (companions.iter())
        .map(|(fitted, ..)| stand_companion(fitted, &mut props, &mut carried, floor, eye, &view))
        .collect();
    let placed: Vec<_> = (companions.iter().zip(&stood))
        .map(|((fitted, ..), (to_scene, _))| placed_mesh(&fitted.model.mesh, to_scene))
        .collect();
    let layout = scene_layout(fitted, &props, &placed, size);

    starting(JobStage::Texture);
    let started = Instant::now();
    let supports: Vec<_> = stood.iter().map(|(_, support)| *support).collect();
    let standing = depth_order(
        (&mask, first_support),
        &prop_masks,
        (&companion_masks, &supports),
    );
    let hidden = |model: usize| standing[model].hidden_by(&standing);
    let mut texture_crop = TextureCrop::new(&picture, &mask, hidden(0).as_ref());
    texture_crop.hide_behind(&request.parts);
    texture_crop.set_paint(&paint);
    let texture = texture_crop.texture(fitted);
    let texture_ms = started.elapsed().as_secs_f64() * 1e3;
    let props: Vec<_> = (props.into_iter().zip(&prop_masks).enumerate())
        .map(|(i, (prop, prop_mask))| {
            let texture =
                transfer_texture_behind(&picture, prop_mask, hidden(1 + i).as_ref(), &prop.fitted);
            TexturedProp { prop, texture }
        })
        .collect();
    let first_companion = 1 + props.len();
    let companions: Vec<_> = (companions.into_iter().zip(stood).enumerate())
        .map(|(i, ((fitted, joints, motions), (to_scene, support)))| {
            let mask = &companion_masks[i];
            let hidden = hidden(first_companion + i);
            FittedCompanion {
                texture: transfer_texture_behind(&picture, mask, hidden.as_ref(), &fitted),
                fitted,
                mask: mask.clone(),
                joints,
                motions,
                to_scene,
                support,
            }
        })
        .collect();

    starting(JobStage::Backdrop);
    let backdrop = match backdrop_room {
        Some((ground_line, horizon, camera)) => {
            // The models stood on the floor have their lowest points on it: the floor, the
            // horizon and so the camera are those the companions were stood by.
            let room = Room::new(&layout, ground_line, horizon);
            debug_assert!(room.camera.eye.abs_diff_eq(camera.eye, 1e-4));
            let completed = complete_room(&picture, &holes, room.seam_row)?;
            Some(Backdrop {
                plain_colours: room.plain_colours(&completed),
                picture: completed,
                room,
            })
        }
        None => None,
    };
    Ok(FinishedJob {
        joints: request.joints,
        estimate,
        template: request.template,
        pose: request.pose,
        parts: request.parts,
        options,
        picture,
        mask,
        session,
        texture,
        texture_crop,
        motions,
        companions,
        props,
        layout,
        backdrop,
        texture_ms,
    })
}

/// `error` of the companion at `index`.
fn in_companion(index: usize, error: JobError) -> JobError {
    JobError::Companion {
        index,
        source: Box::new(error),
    }
}

/// A companion fitted in its own view, with the joints it was posed to and its motions
/// retargeted: before it is stood in the scene and textured.
type CompanionFit = (
    FittedCharacter,
    Option<BodyPoints>,
    Vec<(String, Retargeted)>,
);

/// Fits another character of the picture (covering `mask`) in its own view, and retargets
/// its motions; it is stood in the scene and textured once every model is fitted.
fn fit_companion(
    job: &CompanionJob,
    mask: &CoverageMask,
    options: FitOptions,
) -> Result<CompanionFit, JobError> {
    let joints = match &job.correspondences {
        CorrespondenceSource::Automatic | CorrespondenceSource::AutomaticPosed { .. } => {
            Some(StickFigure::for_template(mask, &job.template)?.body_points())
        }
        source => source.joints().cloned(),
    };
    let fitted = fit(&FitRequest {
        template: job.template.clone(),
        mask: mask.clone(),
        correspondences: job.correspondences.pairs().cloned().unwrap_or_default(),
        joints: joints.clone(),
        pose: PoseTurns::default(),
        parts: Vec::new(),
        view: None,
        options,
    })?;
    let motions = retarget_motions(
        job.motions
            .iter()
            .map(|(name, motion)| (name.as_str(), motion)),
        &fitted,
    )?;
    Ok((fitted, joints, motions))
}

/// Where a companion fitted as `fitted` stands in the scene seen through `view`: brought
/// into it, on the prop under its feet (carried by it at their height, unless it carries a
/// character already) or on the floor at `floor`, and, where the scene has a room seen from
/// `eye`, stood on that. Its transform from its own space into the scene's, and what it
/// stands on.
fn stand_companion(
    fitted: &FittedCharacter,
    props: &mut [FittedProp],
    carried: &mut [Option<f32>],
    floor: f32,
    eye: Option<Vec3>,
    view: &FittingView,
) -> (Mat4, Support) {
    let to_scene = into_scene(&fitted.view, view);
    let feet = to_scene.transform_point3(feet_of(&fitted.model.mesh.positions, &fitted.view));
    let (support, level) = match props.iter().position(|prop| prop.is_under(feet, view)) {
        Some(index) => {
            let level = *carried[index].get_or_insert_with(|| {
                props[index].carry(feet, view);
                feet.y
            });
            (Support::Prop(index), level)
        }
        None => (Support::Floor, floor),
    };
    // Where it cannot be stood (no room, or drawn above the horizon) it stays as drawn.
    let stood = eye.and_then(|eye| stood_at(eye, feet, level));
    (stood.map_or(to_scene, |stood| stood * to_scene), support)
}

/// `mesh` moved by `transform`.
fn placed_mesh(mesh: &TriMesh, transform: &Mat4) -> TriMesh {
    let mut placed = mesh.clone();
    for p in &mut placed.positions {
        *p = transform.transform_point3(*p);
    }
    placed
}

/// Every model's place in the depth order, the first character first (its coverage and the
/// prop it stands on), then the props, then the companions (their coverage and what they
/// stand on): each prop and each character on the floor where its coverage reaches lowest,
/// each character on a prop just in front of it.
fn depth_order<'a>(
    (mask, first_support): (&'a CoverageMask, Option<usize>),
    prop_masks: &'a [CoverageMask],
    (companion_masks, supports): (&'a [CoverageMask], &[Support]),
) -> Vec<Standing<'a>> {
    let props: Vec<Standing> = prop_masks.iter().map(Standing::on_floor).collect();
    let character = |mask: &'a CoverageMask, support: Option<usize>| match support {
        Some(prop) => Standing::on(mask, &props[prop]),
        None => Standing::on_floor(mask),
    };
    let companions = companion_masks.iter().zip(supports).map(|(mask, support)| {
        let on = match support {
            Support::Prop(index) => Some(*index),
            Support::Floor => None,
        };
        character(mask, on)
    });
    std::iter::once(character(mask, first_support))
        .chain(props.iter().copied())
        .chain(companions)
        .collect()
}

/// The layout of a picture of `size` pixels with the fitted character, `props` and the
/// companions' `placed` meshes (each in the scene's space) in it.
fn scene_layout(
    fitted: &FittedCharacter,
    props: &[FittedProp],
    placed: &[TriMesh],
    size: (u32, u32),
) -> SceneLayout {
    let models: Vec<_> = std::iter::once(&fitted.model.mesh)
        .chain(props.iter().map(|p| &p.placed.mesh))
        .chain(placed)
        .collect();
    SceneLayout::new(fitted.view, size, &models)
}

impl FinishedJob {
    /// The fitted character as it now is.
    pub fn fitted(&self) -> &FittedCharacter {
        self.session.fitted()
    }

    /// Each of the scene's models — the character, its companions, its props — with its
    /// mesh (in its own space) and the transform that stands it where `placements` say.
    pub fn placed_models<'a>(
        &'a self,
        placements: &'a ScenePlacements,
    ) -> impl Iterator<Item = (SceneModel, &'a TriMesh, Mat4)> + 'a {
        let view = &self.fitted().view;
        let about_feet = move |model, mesh: &'a TriMesh| {
            let feet = feet_of(&mesh.positions, view);
            (model, mesh, placements.of(model).transform(feet))
        };
        let character = about_feet(SceneModel::Character, &self.fitted().model.mesh);
        let companions = self.companions.iter().enumerate().map(|(i, companion)| {
            let model = SceneModel::Companion(i);
            let placed = companion.placed(&placements.of(model));
            (model, &companion.fitted.model.mesh, placed)
        });
        let props = (self.props.iter().enumerate())
            .map(move |(i, prop)| about_feet(SceneModel::Prop(i), &prop.prop.placed.mesh));
        std::iter::once(character).chain(companions).chain(props)
    }

    /// How long the character's fit and its texture took (milliseconds); the companions are
    /// fitted beside it, the props and their textures after.
    pub fn milliseconds(&self) -> f64 {
        self.fitted().timings.total + self.texture_ms
    }

    /// Fits the character again to new `correspondences` in its session (by re-solving, or
    /// fitting the skin afresh: `how`), then gives its texture new coordinates (on the same
    /// crop of the picture) and retargets `motions` (each named) anew. The props and the
    /// backdrop stay. A set that cannot be used changes nothing.
    pub fn refit<'a>(
        &mut self,
        correspondences: &[Correspondence],
        how: Refit,
        motions: impl IntoIterator<Item = (&'a str, &'a Motion)>,
    ) -> Result<(), JobError> {
        let fitted = self.session.set_correspondences(correspondences, how)?;
        let started = Instant::now();
        let texture = match how {
            Refit::Resolve => self.texture_crop.texture_following(fitted, &self.texture),
            Refit::Settle => self.texture_crop.texture(fitted),
        };
        self.retextured(texture, started, motions)
    }

    /// What fits the character afresh with its joints turned by hand as `pose` says, to
    /// `correspondences` (each vertex the new pose takes off the outline carried to the
    /// nearest one on it: [`OffOutline::Carry`]), on this job's template, outline and
    /// joints. Its parts drawn in front are left to give ([`occluding_parts`]: their masks
    /// are read where the fit runs). Its fit ([`FitSession::start`]) takes too long for a
    /// frame: run it in the background and give it to [`FinishedJob::adopt`].
    pub fn refit_request(
        &self,
        pose: &PoseTurns,
        correspondences: &[Correspondence],
    ) -> FitRequest {
        FitRequest {
            template: self.template.clone(),
            mask: self.mask.clone(),
            correspondences: correspondences.to_vec(),
            joints: self.joints.clone(),
            pose: pose.clone(),
            parts: Vec::new(),
            view: None,
            options: FitOptions {
                off_outline: OffOutline::Carry,
                ..self.options
            },
        }
    }

    /// Takes `session`, fitted afresh for `request` (a [`FinishedJob::refit_request`], its
    /// joints perhaps changed: `found` where they were found afresh in the outline) in place
    /// of its own, then textures it on the same crop of the picture (the body behind the
    /// request's parts hidden) and retargets `motions` anew. The props and the backdrop stay.
    pub fn adopt<'a>(
        &mut self,
        session: FitSession,
        request: FitRequest,
        found: Option<StickFigure>,
        motions: impl IntoIterator<Item = (&'a str, &'a Motion)>,
    ) -> Result<(), JobError> {
        if request.parts != self.parts {
            self.texture_crop.hide_behind(&request.parts);
        }
        if found.is_some() || request.joints != self.joints {
            self.estimate = found;
            self.joints = request.joints;
        }
        self.pose = request.pose;
        self.parts = request.parts;
        self.take_session(session, motions)
    }

    /// Takes `session` in place of its own (one fitted afresh in the background: for a new
    /// pose, or a copy of its own settled there for new correspondences), textures it on the
    /// same crop of the picture and retargets `motions` anew: as [`FinishedJob::refit`]
    /// settling would have left the job.
    pub fn take_session<'a>(
        &mut self,
        session: FitSession,
        motions: impl IntoIterator<Item = (&'a str, &'a Motion)>,
    ) -> Result<(), JobError> {
        self.session = session;
        let started = Instant::now();
        let texture = self.texture_crop.texture(self.session.fitted());
        self.retextured(texture, started, motions)
    }

    /// Paints `paint` on the character's texture in place of the strokes it had: the fit
    /// stays.
    pub fn repaint(&mut self, paint: &TexturePaint) {
        self.texture_crop.set_paint(paint);
        self.texture.image = self.texture_crop.painted().clone();
    }

    /// Takes `texture` (made since `started`) and `motions` retargeted onto the fit as it
    /// now is.
    fn retextured<'a>(
        &mut self,
        texture: CharacterTexture,
        started: Instant,
        motions: impl IntoIterator<Item = (&'a str, &'a Motion)>,
    ) -> Result<(), JobError> {
        let texture_ms = started.elapsed().as_secs_f64() * 1e3;
        self.motions = retarget_motions(motions, self.session.fitted())?;
        self.texture = texture;
        self.texture_ms = texture_ms;
        Ok(())
    }
}

/// Each of `motions` retargeted onto the fitted skeleton.
fn retarget_motions<'a>(
    motions: impl IntoIterator<Item = (&'a str, &'a Motion)>,
    fitted: &FittedCharacter,
) -> Result<Vec<(String, Retargeted)>, JobError> {
    motions
        .into_iter()
        .enumerate()
        .map(|(index, (name, motion))| {
            retarget_onto(motion, &fitted.model, &JointMapOverrides::default())
                .map(|moved| (name.to_owned(), moved))
                .map_err(|source| JobError::Motion {
                    index,
                    name: name.to_owned(),
                    source,
                })
        })
        .collect()
}

/// `picture` completed where any of the `covered` masks covers it (each widened by
/// [`HOLE_MARGIN`]), above `seam_row` from the wall and below it from the floor: a model
/// standing across the seam leaves a hole filled on each side from that side alone, so that
/// neither's pattern runs into the other. A side the models cover whole is filled from the
/// picture as a whole.
fn complete_room(
    picture: &RgbaImage,
    covered: &[&CoverageMask],
    seam_row: f32,
) -> Result<RgbaImage, InpaintError> {
    let (width, height) = picture.dimensions();
    let holes: Vec<Hole> = covered
        .iter()
        .map(|mask| Hole::around(mask, HOLE_MARGIN))
        .collect();
    // The hole over the picture's `rows` from row `top`.
    let hole_over = |top: u32, rows: u32| {
        let inside = (0..width * rows)
            .map(|i| holes.iter().any(|h| h.contains(i % width, top + i / width)))
            .collect();
        Hole::from_pixels(width, rows, inside)
    };
    let seam = (seam_row.round().max(0.0) as u32).min(height);
    let mut completed = picture.clone();
    let mut whole = None;
    for (top, rows) in [(0, seam), (seam, height - seam)] {
        if rows == 0 {
            continue;
        }
        let side = image::imageops::crop_imm(picture, 0, top, width, rows).to_image();
        let filled = match complete(&side, &hole_over(top, rows)) {
            Err(InpaintError::NothingKnown) => {
                if whole.is_none() {
                    whole = Some(complete(picture, &hole_over(0, height))?);
                }
                let whole = whole.as_ref().expect("just completed");
                image::imageops::crop_imm(whole, 0, top, width, rows).to_image()
            }
            filled => filled?,
        };
        image::imageops::replace(&mut completed, &filled, 0, i64::from(top));
    }
    Ok(completed)
}
