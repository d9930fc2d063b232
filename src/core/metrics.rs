//! How well a fit matches the picture: silhouette IoU, the IoU its silhouette loop could
//! reach, folded triangles, joints inside the mask, and joint error against annotations.

use super::annotation::BodyPoints;
use super::body::{Body, humanoid::BodyJoint};
use super::fitted::FittedCharacter;
use super::geometry::Folds;
use super::mask::CoverageMask;
use super::raster::{polygon_coverage, triangle_coverage};
use super::template::TemplateModel;
use bevy::math::{Vec2, Vec3};

/// The figures of one fit against its picture's mask (and annotated joints, where given).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitFigures {
    /// The fitted mesh's projection against the mask.
    pub iou: f64,
    /// The fitted silhouette loop's polygon against the mask: what the skin fit could reach.
    pub bound_iou: f64,
    /// Front-facing triangles whose projected orientation flipped, and their fraction.
    pub folded_triangles: usize,
    pub folded_fraction: f64,
    /// The fraction of the body's joints inside the mask (`None` for a rigid template or one
    /// whose body parts were not recognised).
    pub joints_inside: Option<f64>,
    /// Mean distance of the shoulders, elbows, hands, hips, knees and feet from the annotated
    /// ones, over the character's height (`None` without annotations).
    pub joint_error: Option<f64>,
}

impl FitFigures {
    /// Measures `fitted` against `mask` and, where given, the annotated `joints`.
    pub fn measure(
        fitted: &FittedCharacter,
        mask: &CoverageMask,
        joints: Option<&BodyPoints>,
    ) -> FitFigures {
        let view = fitted.view;
        let project = |model: &TemplateModel| view.project_all_xy(&model.mesh.positions);
        let after = project(&fitted.model);
        let triangles = &fitted.model.mesh.triangles;
        let (folded_triangles, folded_fraction) =
            folded_triangles(&project(&fitted.posed), &after, triangles);
        let placed: Option<Vec<Vec3>> = fitted.model.skeleton.as_ref().map(|skeleton| {
            skeleton
                .rest_positions()
                .iter()
                .map(|&p| view.project(p))
                .collect()
        });
        let humanoid = fitted.body.as_ref().map(Body::humanoid);
        let body = humanoid.zip(placed.as_ref());
        // Every joint of the body, not the helpers and fingertips past the outline.
        let joints_inside = body.map(|(humanoid, placed)| {
            let body: Vec<Vec3> = humanoid.parts().iter().map(|&(_, j)| placed[j]).collect();
            joints_inside_mask(mask, &body)
        });
        let (lo, hi) = fitted.contour.bounds();
        let joint_error = body.zip(joints).map(|((humanoid, placed), joints)| {
            let pairs: Vec<(Vec2, Vec2)> = BodyJoint::limb_joints()
                .into_iter()
                .filter_map(|part| {
                    Some((placed[humanoid.get(part)?].truncate(), *joints.get(&part)?))
                })
                .collect();
            joint_error(&pairs, hi.y - lo.y)
        });
        // The two coverages, each over a frame holding the picture on 4 × 4 samples a pixel,
        // on two threads.
        let (iou, bound_iou) = rayon::join(
            || silhouette_iou(mask, &after, triangles),
            || polygon_iou(mask, &fitted.silhouette_targets),
        );
        FitFigures {
            iou,
            bound_iou,
            folded_triangles,
            folded_fraction,
            joints_inside,
            joint_error,
        }
    }
}

/// The frame that holds the mask and `points` (pixels): the shift that brings everything to
/// non-negative coordinates, and the frame's size. A fit gone wrong can throw points far
/// away; the frame stops at twice the mask's size past each edge (what lies beyond counts
/// as outside the mask all the same) and ignores points that are not finite.
fn frame_holding(mask: &CoverageMask, points: impl Iterator<Item = Vec2>) -> (Vec2, Vec2) {
    let size = Vec2::new(mask.width as f32, mask.height as f32);
    let (lo, hi) = points
        .filter(|p| p.is_finite())
        .fold((Vec2::ZERO, size), |(lo, hi), p| (lo.min(p), hi.max(p)));
    let (lo, hi) = (lo.max(-2.0 * size), hi.min(3.0 * size));
    let shift = (-lo).max(Vec2::ZERO).ceil();
    (shift, (hi + shift).ceil())
}

/// Intersection over union of `coverage(x, y)` (in the shifted frame) against the mask.
fn iou_in_frame(
    mask: &CoverageMask,
    shift: Vec2,
    size: Vec2,
    coverage: impl Fn(i64, i64) -> f32,
) -> f64 {
    let (sx, sy) = (shift.x as i64, shift.y as i64);
    let (mut intersection, mut union) = (0.0f64, 0.0f64);
    for y in 0..size.y as i64 {
        for x in 0..size.x as i64 {
            let a = coverage(x, y) as f64;
            let b = mask.get(x - sx, y - sy) as f64;
            intersection += a.min(b);
            union += a.max(b);
        }
    }
    if union == 0.0 {
        0.0
    } else {
        intersection / union
    }
}

/// Intersection over union of the union of `triangles` (picture pixels, possibly past the
/// picture's edges) against the mask, on a frame that holds both.
pub fn coverage_iou(mask: &CoverageMask, triangles: &[[Vec2; 3]]) -> f64 {
    let (shift, size) = frame_holding(mask, triangles.iter().flatten().copied());
    let moved: Vec<[Vec2; 3]> = triangles.iter().map(|t| t.map(|p| p + shift)).collect();
    let shape = triangle_coverage(size.x as u32, size.y as u32, &moved);
    iou_in_frame(mask, shift, size, |x, y| shape.get(x, y))
}

/// The silhouette IoU: the fitted mesh's projection (`projected` vertex positions, pixels)
/// against the mask.
pub fn silhouette_iou(mask: &CoverageMask, projected: &[Vec2], triangles: &[[u32; 3]]) -> f64 {
    let tris: Vec<[Vec2; 3]> = triangles
        .iter()
        .map(|t| t.map(|v| projected[v as usize]))
        .collect();
    coverage_iou(mask, &tris)
}

/// The bound IoU: the polygon of the fitted silhouette loop against the mask, what the skin
/// fit could reach at best. The polygon is filled by the even-odd rule on 4×4 samples a
/// pixel, so concave outlines are right.
pub fn polygon_iou(mask: &CoverageMask, polygon: &[Vec2]) -> f64 {
    let (shift, size) = frame_holding(mask, polygon.iter().copied());
    let shape = polygon_coverage(size.x as u32, size.y as u32, polygon, shift);
    iou_in_frame(mask, shift, size, |x, y| shape.get(x, y))
}

/// Front-facing triangles (in the template's view) whose projected orientation flipped in the
/// fit: the count and the fraction of front-facing triangles.
pub fn folded_triangles(before: &[Vec2], after: &[Vec2], triangles: &[[u32; 3]]) -> (usize, f64) {
    let folds = Folds::between(before, after, triangles);
    (folds.folded.len(), folds.fraction())
}

/// The fraction of joints (picture positions) on covered pixels of the mask.
pub fn joints_inside_mask(mask: &CoverageMask, joints: &[Vec3]) -> f64 {
    let inside = joints
        .iter()
        .filter(|p| mask.get(p.x.floor() as i64, p.y.floor() as i64) >= 0.5)
        .count();
    inside as f64 / joints.len().max(1) as f64
}

/// Mean distance between fitted and annotated joint positions, over the character's height
/// (pixels).
pub fn joint_error(pairs: &[(Vec2, Vec2)], height: f32) -> f64 {
    let total: f64 = pairs.iter().map(|(a, b)| a.distance(*b) as f64).sum();
    total / pairs.len().max(1) as f64 / height as f64
}
