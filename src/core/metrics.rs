//! How well a fit matches the picture: silhouette IoU, the IoU its silhouette loop could
//! reach, folded triangles, joints inside the mask, and joint error against annotations.

use super::contour::CoverageMask;
use super::raster::triangle_coverage;
use bevy::math::{Vec2, Vec3};

/// Intersection over union of two coverages on a canvas that holds both: `shape`'s triangles
/// (picture pixels, possibly past the picture's edges) against the mask.
pub fn coverage_iou(mask: &CoverageMask, triangles: &[[Vec2; 3]]) -> f64 {
    let (lo, hi) = triangles.iter().flatten().fold(
        (Vec2::ZERO, Vec2::new(mask.width as f32, mask.height as f32)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    // Shift so that nothing falls off the canvas.
    let shift = (-lo).max(Vec2::ZERO).ceil();
    let size = (hi + shift).ceil();
    let moved: Vec<[Vec2; 3]> = triangles.iter().map(|t| t.map(|p| p + shift)).collect();
    let shape = triangle_coverage(size.x as u32, size.y as u32, &moved);
    let (sx, sy) = (shift.x as i64, shift.y as i64);
    let (mut intersection, mut union) = (0.0f64, 0.0f64);
    for y in 0..size.y as i64 {
        for x in 0..size.x as i64 {
            let a = shape.get(x, y) as f64;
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
    let (lo, hi) = polygon.iter().fold(
        (Vec2::ZERO, Vec2::new(mask.width as f32, mask.height as f32)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let shift = (-lo).max(Vec2::ZERO).ceil();
    let size = (hi + shift).ceil();
    let (sx, sy) = (shift.x as i64, shift.y as i64);
    let samples = 4;
    let (mut intersection, mut union) = (0.0f64, 0.0f64);
    let n = polygon.len();
    for y in 0..size.y as i64 {
        // Crossings of each sub-row with the polygon's edges.
        let mut rows: Vec<Vec<f32>> = Vec::with_capacity(samples);
        for s in 0..samples {
            let py = y as f32 + (s as f32 + 0.5) / samples as f32 - shift.y;
            let mut xs: Vec<f32> = (0..n)
                .filter_map(|i| {
                    let (a, b) = (polygon[i], polygon[(i + 1) % n]);
                    ((a.y > py) != (b.y > py))
                        .then(|| a.x + (py - a.y) / (b.y - a.y) * (b.x - a.x) + shift.x)
                })
                .collect();
            xs.sort_by(f32::total_cmp);
            rows.push(xs);
        }
        for x in 0..size.x as i64 {
            let mut covered = 0;
            for xs in &rows {
                for s in 0..samples {
                    let px = x as f32 + (s as f32 + 0.5) / samples as f32;
                    covered += (xs.iter().filter(|&&c| c < px).count() % 2) as u32;
                }
            }
            let a = covered as f64 / (samples * samples) as f64;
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

/// Front-facing triangles (in the template's view) whose projected orientation flipped in the
/// fit: the count and the fraction of front-facing triangles.
pub fn folded_triangles(before: &[Vec2], after: &[Vec2], triangles: &[[u32; 3]]) -> (usize, f64) {
    let signed = |p: &[Vec2], t: &[u32; 3]| {
        let [a, b, c] = t.map(|v| p[v as usize]);
        (b - a).perp_dot(c - a)
    };
    // In picture coordinates (y down) a triangle facing the viewer has negative area.
    let front: Vec<&[u32; 3]> = triangles
        .iter()
        .filter(|t| signed(before, t) < 0.0)
        .collect();
    let folded = front.iter().filter(|t| signed(after, t) > 0.0).count();
    (folded, folded as f64 / front.len().max(1) as f64)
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
