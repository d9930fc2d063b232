//! Rasterising projected triangles into a coverage mask, with sub-pixel samples: the
//! template's silhouette in the fitting view, and the fitted mesh for the metrics.

use super::contour::CoverageMask;
use bevy::math::Vec2;

/// Samples per pixel along each axis (a 4×4 grid).
const SAMPLES: u32 = 4;

/// The fraction of each pixel's samples covered by the union of `triangles` (pixel
/// coordinates, either winding), on a `width` × `height` picture.
pub fn triangle_coverage(width: u32, height: u32, triangles: &[[Vec2; 3]]) -> CoverageMask {
    let mut bits = vec![0u16; (width * height) as usize];
    let size = Vec2::new(width as f32, height as f32);
    for &[a, b, c] in triangles {
        let area = (b - a).perp_dot(c - a);
        if !area.is_finite() || area == 0.0 {
            continue;
        }
        let lo = a.min(b).min(c).floor().max(Vec2::ZERO);
        let hi = a.max(b).max(c).ceil().min(size);
        if lo.x >= hi.x || lo.y >= hi.y {
            continue;
        }
        let sign = area.signum();
        let edge = |p: Vec2, q: Vec2, r: Vec2| (q - p).perp_dot(r - p) * sign;
        for y in lo.y as u32..hi.y as u32 {
            for x in lo.x as u32..hi.x as u32 {
                let mut mask = 0u16;
                for sy in 0..SAMPLES {
                    for sx in 0..SAMPLES {
                        let p = Vec2::new(
                            x as f32 + (sx as f32 + 0.5) / SAMPLES as f32,
                            y as f32 + (sy as f32 + 0.5) / SAMPLES as f32,
                        );
                        if edge(a, b, p) >= 0.0 && edge(b, c, p) >= 0.0 && edge(c, a, p) >= 0.0 {
                            mask |= 1 << (sy * SAMPLES + sx);
                        }
                    }
                }
                bits[(y * width + x) as usize] |= mask;
            }
        }
    }
    let full = (SAMPLES * SAMPLES) as f32;
    CoverageMask::from_values(
        width,
        height,
        bits.into_iter()
            .map(|b| b.count_ones() as f32 / full)
            .collect(),
    )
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
}
