//! A fit kept for dragging its correspondences. The skin system is factored once per
//! template and constraint set (§4.2), and every silhouette vertex is pinned, so moving a
//! correspondence along the outline changes where the pinned vertices go and nothing else:
//! a drag costs the silhouette fit (§4.1), one pair of triangular solves, the unfolding and
//! the skeleton and thickness stages (§4.3–4.4), with the holds and the factors kept.
//!
//! The holds that keep the skin inside the outline were chosen for the correspondences the
//! session started with; the outline does not change during a drag, so they still hold
//! inside it, but a drag that carries other vertices out is only undone by a new fit
//! ([`FitSession::start`]) once the drag ends.

use super::contour::{ContourLoop, CoverageMask, THRESHOLD};
use super::correspond::{LoopPair, validate};
use super::fit::{
    inside::{HeldSkin, fit_inside},
    silhouette::{SilhouetteSpacing, fit_silhouette},
    skeleton::{self, JointAnchor},
    skin::SkinMesh,
    thickness,
    untangle::{Freedom, Moves, Track, untangle},
};
use super::pipeline::{FitError, FitRequest, FittedCharacter, StageTimings, milliseconds, set_up};
use super::silhouette::SilhouetteLoop;
use super::template::{TemplateModel, connected_pieces};
use super::view::FittingView;
use bevy::math::{Mat4, Vec2, Vec3};
use std::collections::HashMap;
use std::time::Instant;

/// How many re-solves are timed for [`StageTimings::solve`].
const SOLVES_TIMED: usize = 3;

/// A fit and what it needs to be fitted again with its correspondences moved.
pub struct FitSession {
    mask: CoverageMask,
    spacing: SilhouetteSpacing,
    /// The silhouette vertices' places before the fit (pixels).
    outline: Vec<Vec2>,
    /// The correspondences on both loops, in silhouette order (as [`FittedCharacter::pinned`]).
    pairs: Vec<LoopPair>,
    /// The posed template's vertices in the fitting view (pixels and depth).
    projected: Vec<Vec3>,
    skin: HeldSkin,
    /// The skeleton's anchors and the thickness stage's measures before the fit.
    rig: Option<Rig>,
    fitted: FittedCharacter,
}

impl FitSession {
    /// Fits the template to the picture (every stage, the factorisations included) and keeps
    /// what a drag needs.
    pub fn start(request: &FitRequest) -> Result<FitSession, FitError> {
        let start = Instant::now();
        let mut timings = StageTimings::default();
        let setup = set_up(request, &mut timings)?;
        let mesh = &setup.template.mesh;
        let arcs = fit_silhouette(
            &setup.outline,
            &setup.pairs,
            &setup.contour,
            request.options.spacing,
        );
        let targets = setup.contour.points_at(&arcs);
        let projected: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|&p| setup.view.project(p))
            .collect();

        let stage = Instant::now();
        let skin_mesh = SkinMesh {
            positions: &projected,
            triangles: &mesh.triangles,
            bridges: &mesh.bridges,
        };
        let skin = fit_inside(
            &skin_mesh,
            request.options.energy,
            &setup.silhouette.vertices,
            &targets,
            &request.mask,
            &setup.contour,
        )?;
        timings.factor = milliseconds(stage);
        // What a drag costs: one more solve of the last factorisation (the median of a few).
        let mut solves = [0.0; SOLVES_TIMED];
        let mut fitted = skin.fitted.clone();
        for time in &mut solves {
            let stage = Instant::now();
            fitted = skin.system.solve(&targets, &skin.places)?;
            *time = milliseconds(stage);
        }
        solves.sort_by(f64::total_cmp);
        timings.solve = solves[SOLVES_TIMED / 2];

        let stage = Instant::now();
        let rig = Rig::new(&setup.template, &setup.view, &projected, &setup.silhouette);
        timings.skeleton = milliseconds(stage);
        let mut session = FitSession {
            mask: request.mask.clone(),
            spacing: request.options.spacing,
            outline: setup.outline,
            pairs: setup.pairs,
            projected,
            skin,
            rig,
            fitted: FittedCharacter {
                // Until the shaping below puts the fitted one in its place.
                model: setup.template.clone(),
                posed: setup.template,
                humanoid: setup.humanoid,
                view: setup.view,
                contour: setup.contour,
                silhouette: setup.silhouette,
                silhouette_targets: Vec::new(),
                pinned: Vec::new(),
                timings,
            },
        };
        session.shape(fitted, arcs, &mut timings);
        timings.total = milliseconds(start);
        session.fitted.timings = timings;
        Ok(session)
    }

    /// The fit as it now is.
    pub fn fitted(&self) -> &FittedCharacter {
        &self.fitted
    }

    pub fn into_fitted(self) -> FittedCharacter {
        self.fitted
    }

    /// Moves correspondence `index` (of [`FittedCharacter::pinned`]) to the contour point
    /// nearest `picture` and fits again by re-solving. Where that would make the
    /// correspondences cross, nothing changes and the error says which.
    pub fn drag(&mut self, index: usize, picture: Vec2) -> Result<&FittedCharacter, FitError> {
        let start = Instant::now();
        let mut timings = StageTimings::default();
        let stage = Instant::now();
        let contour = &self.fitted.contour;
        let mut pairs = self.pairs.clone();
        let Some(pair) = pairs.get_mut(index) else {
            return Err(FitError::NoSuchCorrespondence {
                index,
                count: self.pairs.len(),
            });
        };
        pair.contour = contour.arc_position(picture);
        let pairs = validate(&pairs, &self.fitted.silhouette, contour)?;
        let arcs = fit_silhouette(&self.outline, &pairs, contour, self.spacing);
        let targets = contour.points_at(&arcs);
        timings.correspond = milliseconds(stage);
        let stage = Instant::now();
        let fitted = self.skin.system.solve(&targets, &self.skin.places)?;
        timings.solve = milliseconds(stage);
        self.pairs = pairs;
        self.shape(fitted, arcs, &mut timings);
        timings.total = milliseconds(start);
        self.fitted.timings = timings;
        Ok(&self.fitted)
    }

    /// From the skin fit's positions on: the folds undone, then the skeleton and thickness
    /// stages (§4.3–4.4), into [`FitSession::fitted`]. `arcs` are the silhouette vertices'
    /// contour positions.
    fn shape(&mut self, mut fitted: Vec<Vec2>, arcs: Vec<f32>, timings: &mut StageTimings) {
        let FittedCharacter {
            posed,
            view,
            contour,
            silhouette,
            ..
        } = &self.fitted;
        let mesh = &posed.mesh;
        let stage = Instant::now();
        let mut targets = vec![Vec2::ZERO; arcs.len()];
        unfold(
            &SkinMesh {
                positions: &self.projected,
                triangles: &mesh.triangles,
                bridges: &mesh.bridges,
            },
            &mut fitted,
            silhouette,
            &self.pairs,
            (contour, &self.mask),
            (&arcs, &mut targets),
        );
        timings.unfold = milliseconds(stage);

        let mut model = posed.clone();
        let mut positions: Vec<Vec3> = fitted
            .iter()
            .zip(&self.projected)
            .map(|(xy, p)| xy.extend(p.z))
            .collect();
        if let (Some(rig), Some(skeleton), Some(skin)) =
            (&self.rig, model.skeleton.as_mut(), &posed.skin)
        {
            let stage = Instant::now();
            let joints_after =
                skeleton::place_joints(&rig.anchors, &mesh.triangles, &fitted, &rig.depths);
            timings.skeleton += milliseconds(stage);

            let stage = Instant::now();
            let bones_after = thickness::bone_segments(&joints_after, &rig.parents);
            let after =
                thickness::silhouette_distances(&bones_after, &silhouette.vertices, &targets, skin);
            let depths =
                thickness::adjust_thickness(&positions, skin, &bones_after, &rig.before, &after);
            for (p, z) in positions.iter_mut().zip(depths) {
                p.z = z;
            }
            timings.thickness = milliseconds(stage);

            for (joint, &placed) in skeleton.joints.iter_mut().zip(&joints_after) {
                // The joint moves; its orientation (and any scale in its rest) stays.
                let moved = view.unproject(placed);
                joint.rest =
                    Mat4::from_translation(moved - joint.rest.w_axis.truncate()) * joint.rest;
            }
        }
        model.mesh.positions = positions.iter().map(|&p| view.unproject(p)).collect();
        let pair_arcs: Vec<f32> = self.pairs.iter().map(|p| p.contour).collect();
        let pinned = self
            .pairs
            .iter()
            .zip(contour.points_at(&pair_arcs))
            .map(|(p, at)| (silhouette.vertices[p.silhouette], at))
            .collect();
        self.fitted.model = model;
        self.fitted.silhouette_targets = targets;
        self.fitted.pinned = pinned;
    }
}

/// What the skeleton and thickness stages (§4.3–4.4) need of the posed template, found once
/// per session: where each joint is anchored in the projected mesh, and each bone's distance
/// to the silhouette before the fit.
struct Rig {
    parents: Vec<Option<usize>>,
    anchors: Vec<JointAnchor>,
    /// Each joint's depth in the view, which the fit keeps.
    depths: Vec<f32>,
    before: Vec<f32>,
}

impl Rig {
    /// The rig of a skinned `template` (none for a rigid one).
    fn new(
        template: &TemplateModel,
        view: &FittingView,
        projected: &[Vec3],
        silhouette: &SilhouetteLoop,
    ) -> Option<Rig> {
        let (skeleton, skin) = (template.skeleton.as_ref()?, template.skin.as_ref()?);
        let parents: Vec<Option<usize>> = skeleton.joints.iter().map(|j| j.parent).collect();
        let joints: Vec<Vec3> = skeleton
            .rest_positions()
            .iter()
            .map(|&p| view.project(p))
            .collect();
        let anchors =
            skeleton::anchor_joints(projected, &template.mesh.triangles, skin, &joints, &parents);
        let outline: Vec<Vec2> = silhouette
            .vertices
            .iter()
            .map(|&v| projected[v as usize].truncate())
            .collect();
        let before = thickness::silhouette_distances(
            &thickness::bone_segments(&joints, &parents),
            &silhouette.vertices,
            &outline,
            skin,
        );
        Some(Rig {
            depths: joints.iter().map(|p| p.z).collect(),
            parents,
            anchors,
            before,
        })
    }
}

/// Unfolds what the skin fit left folded ([`untangle`]): inner vertices move freely,
/// silhouette vertices (at arc lengths `loop_arc`) slide along the contour between their
/// neighbours on the loop, the correspondences stay where they are, and the vertices that
/// bridges tie together move together (alone, a vertex would tear its piece from the next;
/// with a silhouette vertex or a correspondence among them, they stay); `targets` are set to
/// where the silhouette vertices end.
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
