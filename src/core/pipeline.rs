//! The whole fit, stage by stage: contour loop, pose adjustment (§3), fitting view,
//! silhouette loop, correspondences, silhouette fitting (§4.1), skin fitting (§4.2), skeleton
//! fitting (§4.3) and thickness adjustment (§4.4).

use super::annotation::BodyPoints;
use super::contour::{
    ContourError, ContourLoop, CoverageMask, DEFAULT_SPACING, THRESHOLD, contour_loop,
};
use super::correspond::{CorrespondenceError, LoopPair, validate};
use super::fit::{
    inside::fit_inside,
    silhouette::{SilhouetteSpacing, fit_silhouette},
    skeleton,
    skin::{SkinEnergy, SkinError, SkinMesh},
    thickness,
    untangle::{Freedom, Moves, Track, untangle},
};
use super::humanoid::{Humanoid, HumanoidError};
use super::landmark::{Landmark, OutlinePlace, find_places, uncrossed};
use super::pose::adjust_pose;
use super::silhouette::{SilhouetteError, SilhouetteLoop, silhouette_loop};
use super::template::{TemplateModel, connected_pieces};
use super::view::FittingView;
use bevy::math::{Mat4, Vec2, Vec3};
use std::collections::HashMap;
use std::time::Instant;
use thiserror::Error;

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
}

/// The fitted character, in template space (Y-up metres), with what the fit went through.
#[derive(Clone, Debug)]
pub struct FittedCharacter {
    /// The template with its vertices and joints moved; same topology and weights.
    pub model: TemplateModel,
    /// The template after pose adjustment, before the fit changed its shape (the template
    /// itself when no joints were given).
    pub posed: TemplateModel,
    /// The template's body joints, where they are recognised.
    pub humanoid: Option<Humanoid>,
    pub view: FittingView,
    pub contour: ContourLoop,
    pub silhouette: SilhouetteLoop,
    /// The silhouette vertices' places on the contour (pixels), in silhouette order.
    pub silhouette_targets: Vec<Vec2>,
    /// The correspondences the fit used: a silhouette vertex and its contour point (pixels).
    pub pinned: Vec<(u32, Vec2)>,
    pub timings: StageTimings,
}

/// Milliseconds spent in each stage.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimings {
    pub contour: f64,
    pub silhouette: f64,
    pub correspond: f64,
    pub factor: f64,
    /// One re-solve of the factored system (what a drag costs): the median of a few.
    pub solve: f64,
    /// Unfolding what the skin fit left folded.
    pub unfold: f64,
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
    #[error("template skeleton: {0}")]
    Humanoid(#[from] HumanoidError),
    #[error(
        "landmark `{}` could not be found on the template's silhouette; use a vertex correspondence instead",
        .0.name()
    )]
    LandmarkNotFound(Landmark),
    #[error(
        "landmarks need a template with a skeleton; this template is rigid, so give vertex correspondences"
    )]
    LandmarksOnRigid,
    #[error("skin fit: {0}")]
    Skin(#[from] SkinError),
}

/// How many re-solves are timed for [`StageTimings::solve`].
const SOLVES_TIMED: usize = 3;

fn milliseconds(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// Fits the template to the picture.
pub fn fit(request: &FitRequest) -> Result<FittedCharacter, FitError> {
    let start = Instant::now();
    let mut timings = StageTimings::default();

    let stage = Instant::now();
    let contour = contour_loop(&request.mask, DEFAULT_SPACING)?;
    timings.contour = milliseconds(stage);

    let stage = Instant::now();
    let names_landmarks = request
        .correspondences
        .iter()
        .any(|c| matches!(c.template, TemplatePoint::Landmark(_)));
    let humanoid = match &request.template.skeleton {
        Some(skeleton) if names_landmarks || request.joints.is_some() => Some(Humanoid::classify(
            skeleton,
            request.template.skin.as_ref(),
        )?),
        None if names_landmarks => return Err(FitError::LandmarksOnRigid),
        _ => None,
    };
    let template = match (&humanoid, &request.joints) {
        (Some(humanoid), Some(joints)) => adjust_pose(&request.template, humanoid, joints),
        _ => request.template.clone(),
    };
    let mesh = &template.mesh;
    let view = request
        .view
        .unwrap_or_else(|| FittingView::over_contour(contour.bounds(), mesh.bounds()));
    let silhouette = silhouette_loop(mesh, &view)?;
    timings.silhouette = milliseconds(stage);

    let stage = Instant::now();
    let outline: Vec<Vec2> = silhouette
        .vertices
        .iter()
        .map(|&v| view.project_xy(mesh.positions[v as usize]))
        .collect();
    // The template's body joints in the picture, and the places they mark on its outline.
    let template_places: HashMap<OutlinePlace, usize> = match (&humanoid, &template.skeleton) {
        (Some(humanoid), Some(skeleton)) => {
            let joints = skeleton.rest_positions();
            let body: BodyPoints = humanoid
                .parts()
                .into_iter()
                .map(|(part, j)| (part, view.project_xy(joints[j])))
                .collect();
            find_places(&outline, &body).into_iter().collect()
        }
        _ => HashMap::new(),
    };
    let pairs = if request.correspondences.is_empty()
        && let Some(joints) = &request.joints
    {
        automatic_pairs(&template_places, &contour, joints)
    } else {
        given_pairs(
            &request.correspondences,
            &silhouette,
            &template_places,
            &contour,
        )?
    };
    let pairs = validate(&pairs, &silhouette, &contour)?;
    let arcs = fit_silhouette(&outline, &pairs, &contour, request.options.spacing);
    let mut targets: Vec<Vec2> = arcs.iter().map(|&s| contour.point_at(s)).collect();
    let pinned = pairs
        .iter()
        .map(|p| {
            (
                silhouette.vertices[p.silhouette],
                contour.point_at(p.contour),
            )
        })
        .collect();
    timings.correspond = milliseconds(stage);

    let projected: Vec<Vec3> = mesh.positions.iter().map(|&p| view.project(p)).collect();
    let rest: Vec<Vec2> = projected.iter().map(|p| p.truncate()).collect();
    let stage = Instant::now();
    let skin_mesh = SkinMesh {
        positions: &projected,
        triangles: &mesh.triangles,
        bridges: &mesh.bridges,
    };
    let skin_fit = fit_inside(
        &skin_mesh,
        request.options.energy,
        &silhouette.vertices,
        &targets,
        &request.mask,
        &contour,
    )?;
    timings.factor = milliseconds(stage);
    // What a drag costs: one more solve of the last factorisation (the median of a few).
    let mut solves = [0.0; SOLVES_TIMED];
    let mut fitted = skin_fit.fitted;
    for time in &mut solves {
        let stage = Instant::now();
        fitted = skin_fit.system.solve(&targets, &skin_fit.places)?;
        *time = milliseconds(stage);
    }
    solves.sort_by(f64::total_cmp);
    timings.solve = solves[SOLVES_TIMED / 2];
    let stage = Instant::now();
    unfold(
        &skin_mesh,
        &mut fitted,
        &silhouette,
        &pairs,
        (&contour, &request.mask),
        (&arcs, &mut targets),
    );
    timings.unfold = milliseconds(stage);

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
        posed: template,
        humanoid,
        view,
        contour,
        silhouette,
        silhouette_targets: targets,
        pinned,
        timings,
    })
}

/// Unfolds what the skin fit left folded ([`untangle`]): inner vertices move freely,
/// silhouette vertices (at arc lengths `loop_arc`) slide along the contour between their
/// neighbours on the loop, the correspondences stay where they are, and the vertices that
/// bridges tie together move together (alone, a vertex would tear its piece from the next;
/// with a silhouette vertex or a correspondence among them, they stay); `targets` follow the
/// silhouette vertices.
fn unfold(
    mesh: &SkinMesh,
    fitted: &mut [Vec2],
    silhouette: &SilhouetteLoop,
    pairs: &[LoopPair],
    (contour, mask): (&ContourLoop, &CoverageMask),
    (loop_arc, targets): (&[f32], &mut [Vec2]),
) {
    let track = Track::new(contour);
    let mut freedom = vec![Freedom::Free; fitted.len()];
    let mut arc = vec![0.0; fitted.len()];
    let n = silhouette.vertices.len();
    for (k, &v) in silhouette.vertices.iter().enumerate() {
        arc[v as usize] = loop_arc[k];
        freedom[v as usize] = Freedom::Along {
            previous: silhouette.vertices[(k + n - 1) % n],
            next: silhouette.vertices[(k + 1) % n],
        };
    }
    for pair in pairs {
        freedom[silhouette.vertices[pair.silhouette] as usize] = Freedom::Fixed;
    }
    let groups = bridged_groups(fitted.len(), mesh.bridges);
    for (g, group) in groups.iter().enumerate() {
        let free = group.iter().all(|&v| freedom[v as usize] == Freedom::Free);
        for &v in group {
            freedom[v as usize] = if free {
                Freedom::Together(g)
            } else {
                Freedom::Fixed
            };
        }
    }
    let rest: Vec<Vec2> = mesh.positions.iter().map(|p| p.truncate()).collect();
    let inside = |p: Vec2| mask.get(p.x.floor() as i64, p.y.floor() as i64) >= THRESHOLD;
    let moves = Moves {
        freedom: &freedom,
        track: &track,
        groups: &groups,
    };
    untangle(&rest, fitted, mesh.triangles, &moves, &mut arc, inside);
    for (target, &v) in targets.iter_mut().zip(&silhouette.vertices) {
        *target = fitted[v as usize];
    }
}

/// The vertices that `bridges` tie together, each group in increasing order (groups of two
/// or more only).
fn bridged_groups(vertex_count: usize, bridges: &[[u32; 2]]) -> Vec<Vec<u32>> {
    // Each bridge as a triangle with one corner twice: the pieces it joins are its groups.
    let linked: Vec<[u32; 3]> = bridges.iter().map(|&[a, b]| [a, b, b]).collect();
    let piece = connected_pieces(vertex_count, &linked);
    let mut members: HashMap<u32, Vec<u32>> = HashMap::new();
    for v in bridges.iter().flatten().copied() {
        members.entry(piece[v as usize]).or_default().push(v);
    }
    let mut groups: Vec<Vec<u32>> = members
        .into_values()
        .map(|mut group| {
            group.sort_unstable();
            group.dedup();
            group
        })
        .filter(|group| group.len() > 1)
        .collect();
    groups.sort_unstable();
    groups
}

/// The correspondences given by hand, placed on both loops.
fn given_pairs(
    correspondences: &[Correspondence],
    silhouette: &SilhouetteLoop,
    template_places: &HashMap<OutlinePlace, usize>,
    contour: &ContourLoop,
) -> Result<Vec<LoopPair>, FitError> {
    correspondences
        .iter()
        .enumerate()
        .map(|(index, c)| {
            let position = match c.template {
                TemplatePoint::Vertex(vertex) => silhouette
                    .vertices
                    .iter()
                    .position(|&v| v == vertex)
                    .ok_or(FitError::NotOnSilhouette { index, vertex })?,
                TemplatePoint::Landmark(landmark) => *template_places
                    .get(&OutlinePlace::Landmark(landmark))
                    .ok_or(FitError::LandmarkNotFound(landmark))?,
            };
            Ok(LoopPair {
                silhouette: position,
                contour: contour.arc_position(c.picture),
            })
        })
        .collect()
}

/// Correspondences from annotated joints: every place found both on the template's outline
/// and on the picture's contour, less any that would cross the others.
fn automatic_pairs(
    template_places: &HashMap<OutlinePlace, usize>,
    contour: &ContourLoop,
    joints: &BodyPoints,
) -> Vec<LoopPair> {
    let arc = contour.arc_lengths();
    let picture_places = find_places(&contour.points, joints);
    let mut pairs: Vec<LoopPair> = picture_places
        .into_iter()
        .filter_map(|(place, i)| {
            Some(LoopPair {
                silhouette: *template_places.get(&place)?,
                contour: arc[i],
            })
        })
        .collect();
    pairs.sort_by_key(|p| p.silhouette);
    pairs.dedup_by_key(|p| p.silhouette);
    let loop_positions: Vec<(usize, f32)> =
        pairs.iter().map(|p| (p.silhouette, p.contour)).collect();
    uncrossed(&loop_positions, contour.perimeter())
        .into_iter()
        .map(|k| pairs[k])
        .collect()
}
