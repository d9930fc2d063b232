//! Rasterising projected triangles into a coverage mask, with sub-pixel samples: the
//! template's silhouette in the fitting view, and the fitted mesh for the metrics.

use super::geometry::twice_signed_area;
use super::mask::CoverageMask;
use bevy::math::Vec2;

/// Samples per pixel along each axis for [`triangle_coverage`] (a 4×4 grid).
const SAMPLES: u32 = 4;

/// The fraction of each pixel's samples covered by the union of `triangles` (pixel
/// coordinates, either winding), on a `width` × `height` picture. A sample on a triangle's
/// edge counts as covered.
pub fn triangle_coverage(width: u32, height: u32, triangles: &[[Vec2; 3]]) -> CoverageMask {
    sampled_coverage(width, height, triangles, SAMPLES)
}

/// Whether each pixel's centre is covered, row by row: a sixteenth of the work of
/// [`triangle_coverage`], for outlines that only have to be found, not measured.
pub fn centre_bitmap(width: u32, height: u32, triangles: &[[Vec2; 3]]) -> Vec<bool> {
    let mut covered = vec![false; (width * height) as usize];
    sample_spans(width, height, triangles, 1, |_, row, first, last| {
        let line = (row * width) as usize;
        covered[line + first as usize..=line + last as usize].fill(true);
    });
    covered
}

/// Coverage on `n` × `n` samples a pixel (at most 4: the bits of a `u16`).
fn sampled_coverage(width: u32, height: u32, triangles: &[[Vec2; 3]], n: u32) -> CoverageMask {
    let mut bits = vec![0u16; (width * height) as usize];
    sample_spans(width, height, triangles, n, |_, row, first, last| {
        let shift = (row % n) * n;
        let line = (row / n * width) as usize;
        for x in first / n..=last / n {
            let from = if x == first / n { first % n } else { 0 };
            let to = if x == last / n { last % n } else { n - 1 };
            let run = ((1u16 << (to - from + 1)) - 1) << from;
            bits[line + x as usize] |= run << shift;
        }
    });
    let full = (n * n) as f32;
    CoverageMask::from_values(
        width,
        height,
        bits.into_iter()
            .map(|b| b.count_ones() as f32 / full)
            .collect(),
    )
}

/// Every run of samples each triangle covers, on a grid of `n` × `n` samples a pixel over a
/// `width` × `height` picture: `span(triangle, sample row, first sample column, last)`.
/// Sample (column c, row r) sits at ((c + ½)/n, (r + ½)/n); one on an edge is covered.
///
/// Each triangle is filled one sample row at a time: the row's covered span is where the
/// three edges' half-planes overlap.
pub fn sample_spans(
    width: u32,
    height: u32,
    triangles: &[[Vec2; 3]],
    n: u32,
    mut span: impl FnMut(usize, u32, u32, u32),
) {
    let size = Vec2::new(width as f32, height as f32);
    let samples = n as f32;
    for (t, &[a, b, c]) in triangles.iter().enumerate() {
        let area = twice_signed_area([a, b, c]);
        if !area.is_finite() || area == 0.0 {
            continue;
        }
        let lo = a.min(b).min(c).floor().max(Vec2::ZERO);
        let hi = a.max(b).max(c).ceil().min(size);
        if lo.x >= hi.x || lo.y >= hi.y {
            continue;
        }
        // Inside edge p→q is one side of the line x = p.x + (y − p.y)·slope through it
        // (its slope found once, not a division per row): with the edge's rise and run
        // signed by the winding, x at least that where the rise is negative, at most that
        // where it is positive; a level edge leaves a row all in (run·(y − p.y) ≥ 0) or out.
        let sign = area.signum();
        let edges = [(a, b), (b, c), (c, a)].map(|(p, q)| {
            let rise = q.y - p.y;
            (p, (q.x - p.x) / rise, sign * rise, sign * (q.x - p.x))
        });
        for row in lo.y as u32 * n..hi.y as u32 * n {
            let y = (row as f32 + 0.5) / samples;
            let (mut x0, mut x1) = (lo.x, hi.x);
            let mut empty = false;
            for &(p, slope, rise, run) in &edges {
                if rise < 0.0 {
                    x0 = x0.max(p.x + (y - p.y) * slope);
                } else if rise > 0.0 {
                    x1 = x1.min(p.x + (y - p.y) * slope);
                } else if run * (y - p.y) < 0.0 {
                    empty = true;
                }
            }
            // The sample columns whose centres (column + ½)/n lie in [x0, x1].
            let first = (x0 * samples - 0.5).ceil().max(0.0);
            let last = (x1 * samples - 0.5).floor().min((width * n) as f32 - 1.0);
            if !empty && first <= last {
                span(t, row, first as u32, last as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_triangles_cover_their_union_once() {
        let square = [
            [
                Vec2::new(2.0, 2.0),
                Vec2::new(10.0, 2.0),
                Vec2::new(10.0, 10.0),
            ],
            [
                Vec2::new(2.0, 2.0),
                Vec2::new(10.0, 10.0),
                Vec2::new(2.0, 10.0),
            ],
            // The same square again, wound the other way.
            [
                Vec2::new(2.0, 2.0),
                Vec2::new(2.0, 10.0),
                Vec2::new(10.0, 10.0),
            ],
        ];
        let coverage = triangle_coverage(12, 12, &square);
        let total: f32 = (0..12)
            .flat_map(|y| (0..12).map(move |x| (x, y)))
            .map(|(x, y)| coverage.get(x, y))
            .sum();
        assert!((total - 64.0).abs() < 1e-3, "{total}");
        let half = triangle_coverage(
            4,
            4,
            &[[Vec2::ZERO, Vec2::new(4.0, 0.0), Vec2::new(0.0, 4.0)]],
        );
        assert!(
            (half.get(1, 2) - 0.5).abs() < 0.2,
            "a pixel on the diagonal is partly covered"
        );
    }

    #[test]
    fn centre_bitmap_marks_covered_pixel_centres() {
        // The triangle's hypotenuse runs through the centres of the diagonal pixels.
        let covered = centre_bitmap(
            4,
            4,
            &[[Vec2::ZERO, Vec2::new(4.0, 0.0), Vec2::new(0.0, 4.0)]],
        );
        let at = |x: usize, y: usize| covered[y * 4 + x];
        assert!(at(0, 0) && at(2, 0) && at(1, 2));
        assert!(!at(3, 3) && !at(2, 2));
    }
}
