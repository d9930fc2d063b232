//! Rigid props (paper Fig. 6): a box, or any template without a skin, fitted to an object in
//! the picture by the same silhouette and skin fit as a character (§4.1–4.2, without the
//! skeleton and thickness stages), then placed in the character's space so that the two
//! stand together as they do in the picture.
//!
//! A rigid template has no body landmarks, so its correspondences are found from shape: the
//! four silhouette vertices nearest the corners of the object's bounding box go to the
//! contour points nearest the same corners, which is what a person would pin on a box.

use super::contour::{DEFAULT_SPACING, contour_loop};
use super::fitted::{FitError, FittedCharacter};
use super::mask::CoverageMask;
use super::pose::PoseTurns;
use super::request::{Correspondence, FitOptions, FitRequest};
use super::session::fit;
use super::silhouette::silhouette_loop;
use super::template::TemplateModel;
use super::view::FittingView;
use bevy::math::{Vec2, Vec3};

/// A prop fitted to its object.
#[derive(Clone, Debug)]
pub struct FittedProp {
    /// The fit in the prop's own view (its texture is made from this).
    pub fitted: FittedCharacter,
    /// The fitted prop in the scene's space: the space of the view the prop was placed in.
    pub placed: TemplateModel,
}

/// Correspondences for a rigid template over the object whose coverage is `mask`, in `view`:
/// the template's outline corners to the object's.
pub fn corner_correspondences(
    template: &TemplateModel,
    mask: &CoverageMask,
    view: &FittingView,
) -> Result<Vec<Correspondence>, FitError> {
    let contour = contour_loop(mask, DEFAULT_SPACING)?;
    let silhouette = silhouette_loop(&template.mesh, view)?;
    let (lo, hi) = contour.bounds();
    let corners = [
        Vec2::new(lo.x, lo.y),
        Vec2::new(lo.x, hi.y),
        Vec2::new(hi.x, hi.y),
        Vec2::new(hi.x, lo.y),
    ];
    let outline: Vec<(u32, Vec2)> = silhouette
        .vertices
        .iter()
        .map(|&v| (v, view.project_xy(template.mesh.positions[v as usize])))
        .collect();
    let nearest = |points: &mut dyn Iterator<Item = (u32, Vec2)>, to: Vec2| {
        points
            .min_by(|a, b| a.1.distance(to).total_cmp(&b.1.distance(to)))
            .expect("a contour and a silhouette loop are never empty")
    };
    Ok(corners
        .iter()
        .map(|&corner| {
            let (vertex, _) = nearest(&mut outline.iter().copied(), corner);
            let (_, picture) = nearest(&mut contour.points.iter().map(|&p| (0, p)), corner);
            Correspondence::vertex(vertex, picture)
        })
        .collect())
}

/// Fits the rigid `template` to the object covering `mask`, by its corners, and places the
/// result in the space of `scene` (the character's fitting view, so that both project onto
/// the picture where they were drawn). The prop keeps its proportions in depth: it is as deep,
/// relative to its width, as the template.
pub fn fit_prop(
    template: &TemplateModel,
    mask: &CoverageMask,
    scene: &FittingView,
) -> Result<FittedProp, FitError> {
    let contour = contour_loop(mask, DEFAULT_SPACING)?;
    let view = FittingView::over_contour(contour.bounds(), template.mesh.bounds());
    let correspondences = corner_correspondences(template, mask, &view)?;
    let fitted = fit(&FitRequest {
        template: template.clone(),
        mask: mask.clone(),
        correspondences,
        joints: None,
        pose: PoseTurns::default(),
        parts: Vec::new(),
        view: Some(view),
        options: FitOptions::default(),
    })?;
    let placed = placed_in(&fitted, scene);
    Ok(FittedProp { fitted, placed })
}

/// The fitted prop in the space of `scene`. Both views are orthographic with the same axes:
/// picture pixels, depth included, are the common ground between the two spaces.
fn placed_in(fitted: &FittedCharacter, scene: &FittingView) -> TemplateModel {
    let mut placed = fitted.model.clone();
    for p in &mut placed.mesh.positions {
        *p = scene.unproject(fitted.view.project(*p));
    }
    placed
}

/// How far down from the prop's top (a fraction of its height) the drawn top face may reach:
/// feet below that stand in front of the prop.
const TOP_BAND: f32 = 0.25;

/// How far above the prop's top (pixels) feet may be and still stand on it.
const STANDING_TOLERANCE: f32 = 3.0;

/// How deep (a fraction of the prop's depth) the rise at the back of a carrying prop's top
/// is: the rest of the top is flat (where the template has vertices there to bend: the
/// default box's faces are grids).
const BACK_RISE: f32 = 0.15;

impl FittedProp {
    /// Whether feet at `feet` (in `scene`'s space) stand on the prop, as the picture shows
    /// them: over it, and in the band of its drawn top (feet lower than that stand in front
    /// of it).
    pub fn is_under(&self, feet: Vec3, scene: &FittingView) -> bool {
        let view = self.fitted.view;
        let feet = view.unproject(scene.project(feet));
        let (lo, hi) = self.fitted.model.mesh.bounds();
        let height = hi.y - lo.y;
        (lo.x..=hi.x).contains(&feet.x)
            && (hi.y - TOP_BAND * height..=hi.y + STANDING_TOLERANCE / view.scale).contains(&feet.y)
    }

    /// Lets the prop carry a character whose lowest point, `feet` (in `scene`'s space), is
    /// over it. A box drawn a little from above shows its top face as a band above its front,
    /// and the feet stand inside that band; the fitted box's top, level with the band's back
    /// edge, would bury them. So the top comes down to the feet and stays flat there, where
    /// the character walks, rising only along its back edge to the drawn band's top: seen
    /// through the fitting view the prop still covers the drawn object (its outline
    /// unchanged, its texture taken through the same view), and in 3D the character stands on
    /// it. Returns whether the feet were over the prop.
    pub fn carry(&mut self, feet: Vec3, scene: &FittingView) -> bool {
        let over = self.is_under(feet, scene);
        let view = self.fitted.view;
        let feet = view.unproject(scene.project(feet));
        let (lo, hi) = self.fitted.model.mesh.bounds();
        let rise = BACK_RISE * (hi.z - lo.z);
        if !over || feet.y >= hi.y || rise <= f32::EPSILON {
            return over;
        }
        for p in &mut self.fitted.model.mesh.positions {
            // 1 at the back edge, 0 from the end of the rise to the front. What the fit left
            // above the feet comes down to them (the fitted top sags a little between its
            // edges, so it is brought to their level, not scaled toward it); what is below
            // stays.
            let back = ((lo.z + rise - p.z) / rise).clamp(0.0, 1.0);
            if p.y > feet.y {
                p.y = feet.y + (p.y - feet.y) * back;
            }
        }
        self.placed = placed_in(&self.fitted, scene);
        true
    }
}
