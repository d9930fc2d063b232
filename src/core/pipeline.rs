//! The whole fit, stage by stage: contour loop, fitting view, silhouette loop,
//! correspondences, silhouette fitting (§4.1), skin fitting (§4.2), skeleton fitting (§4.3)
//! and thickness adjustment (§4.4).

use super::contour::{ContourError, ContourLoop, CoverageMask, DEFAULT_SPACING, contour_loop};
use super::correspond::{CorrespondenceError, LoopPair, validate};
use super::fit::{
    silhouette::fit_silhouette, skeleton, skin::SkinError, skin::SkinSystem, thickness,
};
use super::silhouette::{SilhouetteError, SilhouetteLoop, silhouette_loop};
use super::template::TemplateModel;
use super::view::FittingView;
use bevy::math::{Mat4, Vec2, Vec3};
use std::time::Instant;
use thiserror::Error;

/// One correspondence as the user gives it: a template vertex on the silhouette and the
/// picture point (pixels) it should go to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correspondence {
    pub vertex: u32,
    pub picture: Vec2,
}

/// Everything a fit needs.
#[derive(Clone, Debug)]
pub struct FitRequest {
    pub template: TemplateModel,
    /// The character's coverage in the picture.
    pub mask: CoverageMask,
    pub correspondences: Vec<Correspondence>,
    /// The view to fit in; `None` places the template over the contour's bounding box.
    pub view: Option<FittingView>,
}

/// The fitted character, in template space (Y-up metres), with what the fit went through.
#[derive(Clone, Debug)]
pub struct FittedCharacter {
    /// The template with its vertices and joints moved; same topology and weights.
    pub model: TemplateModel,
    pub view: FittingView,
    pub contour: ContourLoop,
    pub silhouette: SilhouetteLoop,
    /// The silhouette vertices' places on the contour (pixels), in silhouette order.
    pub silhouette_targets: Vec<Vec2>,
    pub timings: StageTimings,
}

/// Milliseconds spent in each stage.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimings {
    pub contour: f64,
    pub silhouette: f64,
    pub correspond: f64,
    pub factor: f64,
    pub solve: f64,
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
    #[error(
        "correspondence {index}: vertex {vertex} is not on the template's silhouette in this view; pick a vertex on the outline"
    )]
    NotOnSilhouette { index: usize, vertex: u32 },
    #[error("correspondences: {0}")]
    Correspondence(#[from] CorrespondenceError),
    #[error("skin fit: {0}")]
    Skin(#[from] SkinError),
}

fn milliseconds(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// Fits the template to the picture.
pub fn fit(request: &FitRequest) -> Result<FittedCharacter, FitError> {
    let start = Instant::now();
    let mut timings = StageTimings::default();
    let template = &request.template;
    let mesh = &template.mesh;

    let stage = Instant::now();
    let contour = contour_loop(&request.mask, DEFAULT_SPACING)?;
    timings.contour = milliseconds(stage);

    let stage = Instant::now();
    let view = request
        .view
        .unwrap_or_else(|| FittingView::over_contour(contour.bounds(), mesh.bounds()));
    let silhouette = silhouette_loop(mesh, &view)?;
    timings.silhouette = milliseconds(stage);

    let stage = Instant::now();
    let pairs = request
        .correspondences
        .iter()
        .enumerate()
        .map(|(index, c)| {
            let position = silhouette
                .vertices
                .iter()
                .position(|&v| v == c.vertex)
                .ok_or(FitError::NotOnSilhouette {
                    index,
                    vertex: c.vertex,
                })?;
            Ok(LoopPair {
                silhouette: position,
                contour: contour.arc_position(c.picture),
            })
        })
        .collect::<Result<Vec<_>, FitError>>()?;
    let pairs = validate(&pairs, &silhouette, &contour)?;
    let targets = fit_silhouette(silhouette.vertices.len(), &pairs, &contour);
    timings.correspond = milliseconds(stage);

    let projected: Vec<Vec3> = mesh.positions.iter().map(|&p| view.project(p)).collect();
    let rest: Vec<Vec2> = projected.iter().map(|p| p.truncate()).collect();
    let stage = Instant::now();
    let system = SkinSystem::factor(&rest, &mesh.triangles, &mesh.bridges, &silhouette.vertices)?;
    timings.factor = milliseconds(stage);
    let stage = Instant::now();
    let fitted = system.solve(&targets)?;
    timings.solve = milliseconds(stage);

    let mut model = template.clone();
    let mut positions: Vec<Vec3> = fitted
        .iter()
        .zip(&projected)
        .map(|(xy, p)| xy.extend(p.z))
        .collect();
    if let (Some(skeleton_model), Some(skin)) = (&template.skeleton, &template.skin) {
        let stage = Instant::now();
        let parents: Vec<Option<usize>> = skeleton_model.joints.iter().map(|j| j.parent).collect();
        let joints_before: Vec<Vec3> = skeleton_model
            .rest_positions()
            .iter()
            .map(|&p| view.project(p))
            .collect();
        let anchors =
            skeleton::anchor_joints(&projected, &mesh.triangles, skin, &joints_before, &parents);
        let depths: Vec<f32> = joints_before.iter().map(|p| p.z).collect();
        let joints_after = skeleton::place_joints(&anchors, &mesh.triangles, &fitted, &depths);
        timings.skeleton = milliseconds(stage);

        let stage = Instant::now();
        let bones_before = thickness::bone_segments(&joints_before, &parents);
        let bones_after = thickness::bone_segments(&joints_after, &parents);
        let outline_before: Vec<Vec2> = silhouette
            .vertices
            .iter()
            .map(|&v| rest[v as usize])
            .collect();
        let before = thickness::silhouette_distances(
            &bones_before,
            &silhouette.vertices,
            &outline_before,
            skin,
        );
        let after =
            thickness::silhouette_distances(&bones_after, &silhouette.vertices, &targets, skin);
        let depths = thickness::adjust_thickness(&positions, skin, &bones_after, &before, &after);
        for (p, z) in positions.iter_mut().zip(depths) {
            p.z = z;
        }
        timings.thickness = milliseconds(stage);

        let skeleton = model
            .skeleton
            .as_mut()
            .expect("cloned from a skinned template");
        for (joint, &placed) in skeleton.joints.iter_mut().zip(&joints_after) {
            // The joint moves; its orientation (and any scale in its rest) stays.
            let moved = view.unproject(placed);
            joint.rest = Mat4::from_translation(moved - joint.rest.w_axis.truncate()) * joint.rest;
        }
    }
    model.mesh.positions = positions.iter().map(|&p| view.unproject(p)).collect();
    timings.total = milliseconds(start);
    Ok(FittedCharacter {
        model,
        view,
        contour,
        silhouette,
        silhouette_targets: targets,
        timings,
    })
}
