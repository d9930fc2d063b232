//! The one driver of a fit: [`FitSession::start`] runs every stage (contour, pose adjustment
//! and silhouette loop, §3; correspondences and silhouette fitting, §4.1; the skin, held
//! inside the outline and unfolded, §4.2; skeleton and thickness, §4.3–4.4) and keeps what
//! a re-solve needs; [`fit()`] is a first fit alone.
//!
//! Every silhouette vertex is pinned, so moving the correspondences along the outline
//! ([`FitSession::drag`], [`FitSession::set_correspondences`]) changes where the pinned
//! vertices go and nothing else in the skin system: a re-solve costs the silhouette fit, one
//! solve of the last factorisation (for as-rigid-as-possible, its rounds too), the unfolding
//! and the skeleton and thickness stages; nothing is factored again.
//!
//! The holds that keep the skin inside the outline stay as the last full skin fit chose
//! them, at their places: the outline does not change during a drag, so they still lie
//! inside it, but vertices the drag carries out are not held. When the drag ends, a refit
//! that settles ([`Refit::Settle`]) fits the skin afresh and chooses the holds anew: the
//! same fit, bit for bit, as a first fit of those correspondences, without the contour, the
//! pose, the silhouette loop or the rig again, and from the skin system the first fit
//! factored before it held anything (kept for this: its assembly, ordering and first
//! factorisation were half a settle's time).

use super::body::{Body, Region, four_legged::legs_drawn, humanoid::Limb};
use super::contour::{ContourLoop, DEFAULT_SPACING, contour_loop};
use super::correspond::{
    LoopPair, TemplatePlaces, carried_onto_outline, pairs_from_correspondences, pairs_from_joints,
    validate,
};
use super::deform::{
    depth::{DepthMeasures, DepthRule},
    inside::{HeldSkin, fit_inside},
    silhouette::{SilhouetteSpacing, fit_silhouette},
    skeleton::{self, JointAnchor},
    skin::{SkinEnergy, SkinMesh, SkinSystem},
    thickness,
    unfold::Unfolding,
};
use super::fitted::{FitError, FittedCharacter, StageTimings};
use super::mask::CoverageMask;
use super::part::{FittedPart, PartError, PartPins, bring_forward, fit_part};
use super::request::{Correspondence, FitRequest, OffOutline, TemplatePoint};
use super::silhouette::{SilhouetteLoop, silhouette_loop};
use super::template::TemplateModel;
use super::view::FittingView;
use bevy::math::{Mat4, Vec2, Vec3};
use std::sync::Arc;
use std::time::Instant;

/// Fits the template to the picture: a session's first fit, the session given up.
pub fn fit(request: &FitRequest) -> Result<FittedCharacter, FitError> {
    FitSession::start(request).map(FitSession::into_fitted)
}

fn milliseconds(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// A fit and what it needs to be fitted again with its correspondences moved.
///
/// ```no_run
/// use bevy::math::Vec2;
/// use bevy_picture_character::core::{FitError, FitRequest, FitSession};
///
/// fn drag_the_first_up(request: &FitRequest) -> Result<(), FitError> {
///     let mut session = FitSession::start(request)?;
///     let (_, at) = session.fitted().pinned[0];
///     // Each step of a drag: the contour point nearest the cursor, then one re-solve.
///     for step in 1..=10 {
///         let fitted = session.drag(0, at - Vec2::new(0.0, step as f32))?;
///         println!("{:.1} ms", fitted.timings.total);
///     }
///     Ok(())
/// }
/// ```
#[derive(Clone)]
pub struct FitSession {
    mask: CoverageMask,
    spacing: SilhouetteSpacing,
    energy: SkinEnergy,
    /// Each vertex's body region, where the template has a body: the holds pull a vertex
    /// along its own limb.
    regions: Option<Vec<Region>>,
    /// The silhouette vertices' places before the fit (pixels).
    outline: Vec<Vec2>,
    /// Where the template's joints mark landmarks on its outline, for correspondences
    /// given by landmark.
    places: TemplatePlaces,
    /// The correspondences on both loops, in silhouette order (as [`FittedCharacter::pinned`]).
    pairs: Vec<LoopPair>,
    /// The correspondences the first fit was given, as it used them.
    first: Vec<Correspondence>,
    /// The posed template's vertices in the fitting view (pixels and depth).
    projected: Vec<Vec3>,
    /// The vertices the skin fit pins: the silhouette's, then the parts' (`part_pins`).
    pinned: Vec<u32>,
    part_pins: PartPins,
    skin: HeldSkin,
    /// The skeleton's anchors and the thickness stage's measures before the fit.
    rig: Option<Rig>,
    /// What the unfolding knows of the posed mesh (shared by the session's copies).
    unfolding: Arc<Unfolding>,
    fitted: FittedCharacter,
}

/// Whether any of `correspondences` names a landmark rather than a vertex.
fn names_landmarks(correspondences: &[Correspondence]) -> bool {
    correspondences
        .iter()
        .any(|c| matches!(c.template, TemplatePoint::Landmark(_)))
}

/// What the fit knows before the skin fit: the posed template in its view, both loops and
/// the correspondences placed on them.
struct Setup {
    /// The template after pose adjustment.
    template: TemplateModel,
    body: Option<Body>,
    view: FittingView,
    contour: ContourLoop,
    silhouette: SilhouetteLoop,
    /// The silhouette vertices' places in the picture before the fit (pixels).
    outline: Vec<Vec2>,
    places: TemplatePlaces,
    /// The correspondences given, each vertex off the outline carried where the options
    /// say so ([`OffOutline`]); none where they came from the joints.
    given: Vec<Correspondence>,
    /// Validated: sorted along the silhouette, in the same cyclic order on the contour.
    pairs: Vec<LoopPair>,
}

/// The stages up to the correspondences: contour loop, pose adjustment (§3), fitting view,
/// silhouette loop and correspondences (§4.1), each timed into `timings`.
fn set_up(request: &FitRequest, timings: &mut StageTimings) -> Result<Setup, FitError> {
    points_on_the_picture(request)?;
    let stage = Instant::now();
    let contour = contour_loop(&request.mask, DEFAULT_SPACING)?;
    timings.contour = milliseconds(stage);

    let stage = Instant::now();
    let names_landmarks = names_landmarks(&request.correspondences);
    let posed = request.joints.is_some() || !request.pose.is_empty();
    let has_parts = !request.parts.is_empty();
    let needs_body = names_landmarks || posed || has_parts;
    // A four-legged body is always read: it is seen from its side, whatever the fit is given.
    let body = match &request.template.skeleton {
        Some(skeleton) => match Body::recognise(skeleton, request.template.skin.as_ref()) {
            Ok(body) if needs_body || body.is_four_legged() => Some(body),
            Err(unread) if needs_body => return Err(unread.into()),
            _ => None,
        },
        None if names_landmarks => return Err(FitError::LandmarksOnRigid),
        None if posed => return Err(FitError::PoseOnRigid),
        None if has_parts => return Err(FitError::PartsOnRigid),
        None => None,
    };
    if let (Some(body), Some(joints)) = (&body, &request.joints) {
        let (drawn, template) = (legs_drawn(joints), body.legs());
        if drawn != template {
            return Err(FitError::Stance { drawn, template });
        }
    }
    let template = match &body {
        Some(body) if posed || body.is_four_legged() => {
            body.pose(&request.template, request.joints.as_ref(), &request.pose)
        }
        _ => request.template.clone(),
    };
    timings.pose = milliseconds(stage);

    let stage = Instant::now();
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
    let places = match (&body, &template.skeleton) {
        (Some(body), Some(skeleton)) => body.outline_places(skeleton, &view, &outline),
        _ => TemplatePlaces::new(),
    };
    let given = match request.options.off_outline {
        OffOutline::Refuse => request.correspondences.clone(),
        OffOutline::Carry => {
            carried_onto_outline(&request.correspondences, &silhouette, &outline, |v| {
                view.project_xy(mesh.positions[v as usize])
            })
        }
    };
    let pairs = if given.is_empty()
        && let Some(joints) = &request.joints
    {
        pairs_from_joints(&places, &contour, joints)
    } else {
        pairs_from_correspondences(&given, &silhouette, &places, &contour)?
    };
    let pairs = validate(&pairs, &silhouette, &contour)?;
    timings.correspond = milliseconds(stage);
    Ok(Setup {
        template,
        body,
        view,
        contour,
        silhouette,
        outline,
        places,
        given,
        pairs,
    })
}

/// How far past the picture's edges a joint or a correspondence may lie, in picture widths
/// and heights: a hand drawn to the edge may be annotated a little beyond it, but a point
/// far off (a mistyped coordinate) would pose the template to a size no fit can hold.
const POINT_REACH: f32 = 1.0;

/// Whether `at` is a point on or near the picture that `mask` covers (see [`POINT_REACH`]).
fn on_the_picture(at: Vec2, mask: &CoverageMask) -> bool {
    let size = Vec2::new(mask.width as f32, mask.height as f32);
    at.cmpge(-POINT_REACH * size).all() && at.cmple((1.0 + POINT_REACH) * size).all()
}

/// Refuses joints and correspondences that are not numbers or lie far outside the picture.
fn points_on_the_picture(request: &FitRequest) -> Result<(), FitError> {
    let mask = &request.mask;
    let (width, height) = (mask.width, mask.height);
    if let Some((&joint, &at)) = request
        .joints
        .iter()
        .flatten()
        .find(|(_, at)| !on_the_picture(**at, mask))
    {
        return Err(FitError::JointOutsidePicture {
            joint,
            at,
            width,
            height,
        });
    }
    match request
        .correspondences
        .iter()
        .position(|c| !on_the_picture(c.picture, mask))
    {
        Some(index) => Err(FitError::CorrespondenceOutsidePicture {
            index,
            at: request.correspondences[index].picture,
            width,
            height,
        }),
        None => Ok(()),
    }
}

/// What the fit holds fixed while its correspondences move: the posed template in its view,
/// both loops and the mask.
#[derive(Clone, Copy)]
struct Frame<'a> {
    posed: &'a TemplateModel,
    view: &'a FittingView,
    contour: &'a ContourLoop,
    silhouette: &'a SilhouetteLoop,
    mask: &'a CoverageMask,
    projected: &'a [Vec3],
    rig: Option<&'a Rig>,
    part_pins: &'a PartPins,
    unfolding: &'a Unfolding,
}

/// The fitted shape: where the template's vertices and joints went.
struct Shape {
    /// Every vertex, in template space.
    positions: Vec<Vec3>,
    /// Every joint's rest transform, for a skinned template.
    joints: Option<Vec<Mat4>>,
    /// The silhouette vertices' places on the contour (pixels).
    targets: Vec<Vec2>,
    /// The correspondences as silhouette vertices and contour points.
    pinned: Vec<(u32, Vec2)>,
}

impl FitSession {
    /// Fits the template to the picture (every stage, the factorisations included) and keeps
    /// what a re-solve needs.
    pub fn start(request: &FitRequest) -> Result<FitSession, FitError> {
        let start = Instant::now();
        let mut timings = StageTimings::default();
        let setup = set_up(request, &mut timings)?;
        let stage = Instant::now();
        let arcs = fit_silhouette(
            &setup.outline,
            &setup.pairs,
            &setup.contour,
            request.options.spacing,
        );
        let targets = setup.contour.points_at(&arcs);
        timings.silhouette_fit = milliseconds(stage);
        let mesh = &setup.template.mesh;
        let projected: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|&p| setup.view.project(p))
            .collect();

        let template = &setup.template;
        let regions = setup
            .body
            .as_ref()
            .zip(template.skeleton.as_ref().zip(template.skin.as_ref()))
            .map(|(body, (skeleton, skin))| body.vertex_regions(skeleton, skin))
            .filter(|regions| regions.len() == mesh.positions.len());
        let stage = Instant::now();
        let parts = fit_parts(request, &setup, regions.as_deref())?;
        let flat: Vec<Vec2> = projected.iter().map(|p| p.truncate()).collect();
        let part_pins = PartPins::new(&parts, &setup.silhouette.vertices, &flat);
        let pinned = PartPins::after(&setup.silhouette.vertices, &part_pins.vertices);
        timings.silhouette += milliseconds(stage);
        let skin = HeldFit {
            mesh: skin_mesh(template, &projected),
            energy: request.options.energy,
            pinned: &pinned,
            mask: &request.mask,
            contour: &setup.contour,
            regions: regions.as_deref(),
        };
        let (skin, skin_positions) = skin.fit(
            None,
            &PartPins::after(&targets, &part_pins.targets),
            &mut timings,
        )?;

        // The skeleton's anchors, and the bones' distances to the outline for the thickness
        // stage, found once for the session.
        let stage = Instant::now();
        let rig = Rig::new(
            template,
            (&setup.view, setup.body.as_ref(), request.options.depth),
            &projected,
            (&pinned, &PartPins::after(&setup.outline, &part_pins.before)),
        );
        timings.skeleton = milliseconds(stage);
        let stage = Instant::now();
        let unfolding = Unfolding::new(&skin_mesh(template, &projected));
        let unfolding_ms = milliseconds(stage);
        let frame = Frame {
            posed: template,
            view: &setup.view,
            contour: &setup.contour,
            silhouette: &setup.silhouette,
            mask: &request.mask,
            projected: &projected,
            rig: rig.as_ref(),
            part_pins: &part_pins,
            unfolding: &unfolding,
        };
        let shape = frame.shape(skin_positions, &setup.pairs, &arcs, &mut timings);
        timings.unfold += unfolding_ms;
        let mut model = setup.template.clone();
        shape.apply_to(&mut model);
        in_front(&mut model, setup.body.as_ref(), regions.as_deref(), &parts);
        timings.total = milliseconds(start);
        let fitted = FittedCharacter {
            model,
            posed: setup.template,
            body: setup.body,
            view: setup.view,
            contour: setup.contour,
            silhouette: setup.silhouette,
            silhouette_targets: shape.targets,
            pinned: shape.pinned,
            parts,
            timings,
        };
        Ok(FitSession {
            mask: request.mask.clone(),
            spacing: request.options.spacing,
            energy: request.options.energy,
            regions,
            outline: setup.outline,
            places: setup.places,
            pairs: setup.pairs,
            first: setup.given,
            projected,
            pinned,
            part_pins,
            skin,
            rig,
            unfolding: Arc::new(unfolding),
            fitted,
        })
    }

    /// The fit as it now is.
    pub fn fitted(&self) -> &FittedCharacter {
        &self.fitted
    }

    /// The correspondences the session's first fit was given, as it used them: a vertex the
    /// pose took off the outline carried onto it, where the options asked that
    /// ([`OffOutline::Carry`]). Given back with the same template, pose and picture (and
    /// [`OffOutline::Refuse`]), they fit the same, bit for bit.
    pub fn first_correspondences(&self) -> &[Correspondence] {
        &self.first
    }

    /// The fit as it now is, the session given up.
    pub fn into_fitted(self) -> FittedCharacter {
        self.fitted
    }

    /// Moves correspondence `index` (of [`FittedCharacter::pinned`]) to the contour point
    /// nearest `picture` and fits again by re-solving. A drag that fails (the
    /// correspondences would cross, there is no such correspondence) changes nothing; the
    /// error says why. The timings are the drag's: no contour, silhouette loop or
    /// factorisation.
    pub fn drag(&mut self, index: usize, picture: Vec2) -> Result<&FittedCharacter, FitError> {
        let start = Instant::now();
        let mut pairs = self.pairs.clone();
        let Some(pair) = pairs.get_mut(index) else {
            return Err(FitError::NoSuchCorrespondence {
                index,
                count: self.pairs.len(),
            });
        };
        pair.contour = self.fitted.contour.arc_position(picture);
        self.refit(&pairs, Refit::Resolve, start)
    }

    /// Fits again to a new set of correspondences: by re-solving, as a drag does, or by
    /// fitting the skin afresh ([`Refit`]). The template, the picture and the outline stay.
    /// A set that cannot be used (a vertex off the silhouette, crossing pairs) changes
    /// nothing; the error says why.
    pub fn set_correspondences(
        &mut self,
        correspondences: &[Correspondence],
        how: Refit,
    ) -> Result<&FittedCharacter, FitError> {
        let start = Instant::now();
        if names_landmarks(correspondences) && self.places.is_empty() {
            // The first fit had no use for the body's places: found now, once.
            self.places = self.outline_places()?;
        }
        let pairs = self.placed(correspondences, &self.places)?;
        self.refit(&pairs, how, start)
    }

    /// Fits the skin afresh for the correspondences it now has ([`Refit::Settle`]): what
    /// ends a drag.
    pub fn settle(&mut self) -> Result<&FittedCharacter, FitError> {
        let pairs = self.pairs.clone();
        self.refit(&pairs, Refit::Settle, Instant::now())
    }

    /// Whether [`FitSession::set_correspondences`] could fit `correspondences`, found
    /// without fitting: the error it would give, if any. An editor asks before it moves a
    /// correspondence, so that a move that would cross another is refused as it is made.
    pub fn check(&self, correspondences: &[Correspondence]) -> Result<(), FitError> {
        let places = if names_landmarks(correspondences) && self.places.is_empty() {
            &self.outline_places()?
        } else {
            &self.places
        };
        let fitted = &self.fitted;
        validate(
            &self.placed(correspondences, places)?,
            &fitted.silhouette,
            &fitted.contour,
        )?;
        Ok(())
    }

    /// Where the places the template's body marks (landmarks, the sides of its limbs) lie
    /// on its outline, as positions in the silhouette loop: empty where the fit had no use
    /// for them (no joints and no landmark was given).
    pub fn places(&self) -> &TemplatePlaces {
        &self.places
    }

    /// `correspondences` placed on the fit's loops, a landmark where `places` marks it.
    fn placed(
        &self,
        correspondences: &[Correspondence],
        places: &TemplatePlaces,
    ) -> Result<Vec<LoopPair>, FitError> {
        let fitted = &self.fitted;
        Ok(pairs_from_correspondences(
            correspondences,
            &fitted.silhouette,
            places,
            &fitted.contour,
        )?)
    }

    /// The places the posed template's body marks on its outline.
    fn outline_places(&self) -> Result<TemplatePlaces, FitError> {
        let posed = &self.fitted.posed;
        let skeleton = posed.skeleton.as_ref().ok_or(FitError::LandmarksOnRigid)?;
        let body = match &self.fitted.body {
            Some(body) => body.clone(),
            None => Body::recognise(skeleton, posed.skin.as_ref())?,
        };
        Ok(body.outline_places(skeleton, &self.fitted.view, &self.outline))
    }

    /// Validates `pairs`, then the silhouette fit, the skin (one solve, or fitted afresh)
    /// and the stages after it, timed from `start` (when the pairs began to be placed).
    fn refit(
        &mut self,
        pairs: &[LoopPair],
        how: Refit,
        start: Instant,
    ) -> Result<&FittedCharacter, FitError> {
        let mut timings = StageTimings::default();
        let fitted = &self.fitted;
        let contour = &fitted.contour;
        let pairs = validate(pairs, &fitted.silhouette, contour)?;
        timings.correspond = milliseconds(start);
        let stage = Instant::now();
        let arcs = fit_silhouette(&self.outline, &pairs, contour, self.spacing);
        let targets = contour.points_at(&arcs);
        timings.silhouette_fit = milliseconds(stage);
        let skin_positions = match how {
            Refit::Resolve => {
                let stage = Instant::now();
                let pinned = PartPins::after(&targets, &self.part_pins.targets);
                let positions = self.skin.system.solve(&pinned, &self.skin.places)?;
                timings.solve = milliseconds(stage);
                positions
            }
            Refit::Settle => {
                let skin = HeldFit {
                    mesh: skin_mesh(&fitted.posed, &self.projected),
                    energy: self.energy,
                    pinned: &self.pinned,
                    mask: &self.mask,
                    contour,
                    regions: self.regions.as_deref(),
                };
                let pinned = PartPins::after(&targets, &self.part_pins.targets);
                let unheld = Arc::clone(&self.skin.unheld);
                let (skin, positions) = skin.fit(Some(unheld), &pinned, &mut timings)?;
                self.skin = skin;
                positions
            }
        };
        let frame = Frame {
            posed: &fitted.posed,
            view: &fitted.view,
            contour,
            silhouette: &fitted.silhouette,
            mask: &self.mask,
            projected: &self.projected,
            rig: self.rig.as_ref(),
            part_pins: &self.part_pins,
            unfolding: &self.unfolding,
        };
        let shape = frame.shape(skin_positions, &pairs, &arcs, &mut timings);
        self.pairs = pairs;
        let fitted = &mut self.fitted;
        shape.apply_to(&mut fitted.model);
        let regions = self.regions.as_deref();
        in_front(
            &mut fitted.model,
            fitted.body.as_ref(),
            regions,
            &fitted.parts,
        );
        fitted.silhouette_targets = shape.targets;
        fitted.pinned = shape.pinned;
        timings.total = milliseconds(start);
        fitted.timings = timings;
        Ok(fitted)
    }
}

/// How far a refit to new correspondences goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refit {
    /// One solve of the factored skin, its holds kept where they are: a drag's step, in
    /// milliseconds.
    Resolve,
    /// The skin fitted afresh from the system the first fit factored before holding
    /// anything, its holds chosen (and factored) anew: the fit a first fit of the same
    /// correspondences gives, bit for bit.
    Settle,
}

/// What the skin fit held inside the outline (§4.2) works on, which a session keeps.
struct HeldFit<'a> {
    mesh: SkinMesh<'a>,
    energy: SkinEnergy,
    /// The silhouette vertices, then the parts' pinned vertices.
    pinned: &'a [u32],
    mask: &'a CoverageMask,
    contour: &'a ContourLoop,
    regions: Option<&'a [Region]>,
}

impl HeldFit<'_> {
    /// The skin fitted with the pinned vertices at `targets`: its factored system and
    /// holds, and its positions; timed into `timings`. It starts from the `unheld` system
    /// where an earlier fit of the session factored it (nothing it depends on changes in a
    /// session), and factors it otherwise.
    fn fit(
        &self,
        unheld: Option<Arc<SkinSystem>>,
        targets: &[Vec2],
        timings: &mut StageTimings,
    ) -> Result<(HeldSkin, Vec<Vec2>), FitError> {
        let stage = Instant::now();
        let unheld = match unheld {
            Some(unheld) => unheld,
            None => Arc::new(SkinSystem::factor(&self.mesh, self.energy, self.pinned)?),
        };
        let mut skin = fit_inside(
            unheld,
            &self.mesh,
            self.pinned,
            targets,
            self.mask,
            self.contour,
            self.regions,
        )?;
        // The last solve of the fit is the re-solve a drag repeats.
        timings.factor = milliseconds(stage) - skin.solve_ms;
        timings.solve = skin.solve_ms;
        let positions = std::mem::take(&mut skin.fitted);
        Ok((skin, positions))
    }
}

/// Each of the request's parts drawn in front fitted to its own contour (§3), on the posed
/// template of `setup` whose vertices hang from `regions`.
fn fit_parts(
    request: &FitRequest,
    setup: &Setup,
    regions: Option<&[Region]>,
) -> Result<Vec<FittedPart>, FitError> {
    let mut fitted: Vec<FittedPart> = Vec::new();
    for part in &request.parts {
        let limb = part.limb;
        if fitted.iter().any(|f| f.limb == limb) {
            return Err(PartError::Twice(limb).into());
        }
        if limb == Limb::Torso {
            return Err(PartError::Trunk(limb).into());
        }
        let region = setup.body.as_ref().map(|body| body.limb_region(limb));
        let (Some(regions), Some(region)) = (regions, region) else {
            return Err(PartError::NotInTemplate(limb).into());
        };
        let mesh = (&setup.template.mesh, regions, region);
        let spacing = request.options.spacing;
        fitted.push(fit_part(part, &request.mask, mesh, &setup.view, spacing)?);
    }
    Ok(fitted)
}

/// The parts of the fitted `model` brought in front of its body (§3), where it has both.
/// After the thickness stage, which can thicken the body past a part drawn over it.
fn in_front(
    model: &mut TemplateModel,
    body: Option<&Body>,
    regions: Option<&[Region]>,
    parts: &[FittedPart],
) {
    if let (Some(body), Some(regions)) = (body, regions) {
        let limbs: Vec<Limb> = parts.iter().map(|part| part.limb).collect();
        bring_forward(model, body, regions, &limbs);
    }
}

/// The skin fit's view of `template` with its vertices `projected`.
fn skin_mesh<'a>(template: &'a TemplateModel, projected: &'a [Vec3]) -> SkinMesh<'a> {
    SkinMesh {
        positions: projected,
        triangles: &template.mesh.triangles,
        bridges: &template.mesh.bridges,
    }
}

impl Frame<'_> {
    /// From the skin fit's positions on: the folds undone, then the skeleton and thickness
    /// stages (§4.3–4.4). `pairs` are the correspondences and `arcs` the silhouette
    /// vertices' contour positions.
    fn shape(
        &self,
        mut skin_positions: Vec<Vec2>,
        pairs: &[LoopPair],
        arcs: &[f32],
        timings: &mut StageTimings,
    ) -> Shape {
        let stage = Instant::now();
        let targets = self.unfolding.unfold(
            &skin_mesh(self.posed, self.projected),
            &mut skin_positions,
            (self.silhouette, &self.part_pins.vertices),
            pairs,
            (self.contour, self.mask),
            arcs,
        );
        timings.unfold = milliseconds(stage);

        let mut positions: Vec<Vec3> = skin_positions
            .iter()
            .zip(self.projected)
            .map(|(xy, p)| xy.extend(p.z))
            .collect();
        let mut joints = None;
        if let (Some(rig), Some(skeleton), Some(skin)) =
            (self.rig, &self.posed.skeleton, &self.posed.skin)
        {
            let stage = Instant::now();
            let joints_after = skeleton::place_joints(
                &rig.anchors,
                &self.posed.mesh.triangles,
                &skin_positions,
                &rig.depths,
            );
            timings.skeleton += milliseconds(stage);

            let stage = Instant::now();
            let bones_after = thickness::bone_segments(&joints_after, &rig.parents);
            let after = thickness::silhouette_distances(
                &bones_after,
                &PartPins::after(&self.silhouette.vertices, &self.part_pins.vertices),
                &PartPins::after(&targets, &self.part_pins.targets),
                skin,
            );
            let ratios = thickness::width_ratios(&rig.bone_distances_before, &after);
            let scales = rig.depth.scales(&skin_positions, &bones_after, &ratios);
            let depths = thickness::adjust_thickness(&positions, skin, &bones_after, &scales);
            for (p, z) in positions.iter_mut().zip(depths) {
                p.z = z;
            }
            timings.thickness = milliseconds(stage);

            joints = Some(
                skeleton
                    .joints
                    .iter()
                    .zip(&joints_after)
                    .map(|(posed, &placed)| {
                        // The joint moves; its orientation (and any scale in its rest) stays.
                        let moved = self.view.unproject(placed);
                        Mat4::from_translation(moved - posed.rest.w_axis.truncate()) * posed.rest
                    })
                    .collect(),
            );
        }
        let pair_arcs: Vec<f32> = pairs.iter().map(|p| p.contour).collect();
        Shape {
            positions: positions.iter().map(|&p| self.view.unproject(p)).collect(),
            joints,
            targets,
            pinned: pairs
                .iter()
                .zip(self.contour.points_at(&pair_arcs))
                .map(|(p, at)| (self.silhouette.vertices[p.silhouette], at))
                .collect(),
        }
    }
}

impl Shape {
    /// Moves `model`'s vertices and joints (the posed template, or an earlier fit of it) to
    /// this shape.
    fn apply_to(&self, model: &mut TemplateModel) {
        model.mesh.positions.clone_from(&self.positions);
        if let (Some(skeleton), Some(rests)) = (model.skeleton.as_mut(), &self.joints) {
            for (joint, &rest) in skeleton.joints.iter_mut().zip(rests) {
                joint.rest = rest;
            }
        }
    }
}

/// What the skeleton and thickness stages (§4.3–4.4) need of the posed template, found once
/// per session: where each joint is anchored in the projected mesh, and each bone's distance
/// to the silhouette before the fit.
#[derive(Clone)]
struct Rig {
    parents: Vec<Option<usize>>,
    anchors: Vec<JointAnchor>,
    /// Each joint's depth in the view, which the fit keeps.
    depths: Vec<f32>,
    bone_distances_before: Vec<f32>,
    /// What the depth rule measures of the posed template.
    depth: DepthMeasures,
}

impl Rig {
    /// The rig of a skinned `template` (none for a rigid one), whose vertices are
    /// `projected` in `view` and whose pinned vertices (the silhouette's, then the parts')
    /// lie at `outline`. Its depth follows `rule`, by the parts of `body` (read here if the
    /// fit had no need of it before; by the paper's rule where it cannot be read).
    fn new(
        template: &TemplateModel,
        (view, body, rule): (&FittingView, Option<&Body>, DepthRule),
        projected: &[Vec3],
        (pinned, outline): (&[u32], &[Vec2]),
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
        let bones = thickness::bone_segments(&joints, &parents);
        let bone_distances_before = thickness::silhouette_distances(&bones, pinned, outline, skin);
        let read = body
            .is_none()
            .then(|| Body::recognise(skeleton, Some(skin)).ok())
            .flatten();
        let body = body.or(read.as_ref());
        let depth = DepthMeasures::new(rule, body, (skeleton, skin), projected, &bones);
        Some(Rig {
            depths: joints.iter().map(|p| p.z).collect(),
            parents,
            anchors,
            bone_distances_before,
            depth,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::raster::triangle_coverage;
    use crate::core::request::FitOptions;
    use crate::core::template::{TemplateOptions, load_template};
    use crate::defaults::paths;

    #[test]
    fn a_settle_starts_from_the_skin_system_the_first_fit_factored_before_holding() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let template = load_template(&root.join(paths::MANNEQUIN), &TemplateOptions::default())
            .expect("the mannequin");
        // The mannequin fitted to its own projection, 300 px tall.
        let view = FittingView {
            scale: 300.0 / 1.78,
            origin: Vec2::new(200.0, 330.0),
        };
        let mesh = &template.mesh;
        let at = |v: u32| view.project_xy(mesh.positions[v as usize]);
        let triangles: Vec<[Vec2; 3]> = mesh.triangles.iter().map(|t| t.map(at)).collect();
        let silhouette = silhouette_loop(mesh, &view).expect("a silhouette");
        let n = silhouette.vertices.len();
        let correspondences = (0..12)
            .map(|k| silhouette.vertices[k * n / 12])
            .map(|v| Correspondence::vertex(v, at(v)))
            .collect();
        let request = FitRequest {
            mask: triangle_coverage(400, 350, &triangles),
            template,
            correspondences,
            joints: None,
            pose: Default::default(),
            parts: Vec::new(),
            view: Some(view),
            options: FitOptions::default(),
        };
        let mut session = FitSession::start(&request).expect("the fit");
        let unheld = Arc::clone(&session.skin.unheld);
        let first = session.fitted().model.mesh.positions.clone();
        session.settle().expect("the settled fit");
        assert!(Arc::ptr_eq(&unheld, &session.skin.unheld));
        assert_eq!(session.fitted().model.mesh.positions, first);
    }
}
