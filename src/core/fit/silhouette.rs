//! Silhouette fitting (§4.1): each silhouette vertex gets its place on the contour loop. The
//! pinned vertices go where their correspondences put them; the vertices between two pinned
//! ones are spread along the contour between them with equal arc length,
//! |s_i s_i+1| = |s_p(j) s_p(j+1)| / (p(j+1) − p(j)).

use crate::core::contour::ContourLoop;
use crate::core::correspond::LoopPair;
use bevy::math::Vec2;

/// The contour position (pixels) of every silhouette vertex, in silhouette order.
/// `pairs` must be validated (sorted along the silhouette, same cyclic order on the contour).
pub fn fit_silhouette(
    silhouette_len: usize,
    pairs: &[LoopPair],
    contour: &ContourLoop,
) -> Vec<Vec2> {
    let perimeter = contour.perimeter();
    let mut targets = vec![Vec2::ZERO; silhouette_len];
    for (j, from) in pairs.iter().enumerate() {
        let to = pairs[(j + 1) % pairs.len()];
        // Steps along the silhouette and arc length along the contour to the next pin, both
        // taken forward round the loops.
        let steps = (to.silhouette + silhouette_len - from.silhouette - 1) % silhouette_len + 1;
        let mut arc = (to.contour - from.contour).rem_euclid(perimeter);
        if pairs.len() == 1 || arc == 0.0 {
            arc = perimeter;
        }
        for k in 0..steps {
            let s = from.contour + arc * k as f32 / steps as f32;
            targets[(from.silhouette + k) % silhouette_len] = contour.point_at(s);
        }
    }
    targets
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> ContourLoop {
        // 40 px a side, counter-clockwise on screen (y down): left, down, right, up.
        ContourLoop {
            points: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(0.0, 40.0),
                Vec2::new(40.0, 40.0),
                Vec2::new(40.0, 0.0),
            ],
        }
    }

    #[test]
    fn free_vertices_spread_evenly_between_pins() {
        let contour = square();
        let pairs = [
            LoopPair {
                silhouette: 0,
                contour: 0.0,
            },
            LoopPair {
                silhouette: 4,
                contour: 40.0,
            },
            LoopPair {
                silhouette: 6,
                contour: 80.0,
            },
        ];
        let targets = fit_silhouette(10, &pairs, &contour);
        assert_eq!(targets[0], Vec2::new(0.0, 0.0));
        assert_eq!(targets[2], Vec2::new(0.0, 20.0));
        assert_eq!(targets[4], Vec2::new(0.0, 40.0));
        assert_eq!(targets[5], Vec2::new(20.0, 40.0));
        assert_eq!(targets[6], Vec2::new(40.0, 40.0));
        // From pin 6 back round to pin 0: 80 px in 4 steps.
        assert_eq!(targets[7], Vec2::new(40.0, 20.0));
        assert_eq!(targets[8], Vec2::new(40.0, 0.0));
        assert_eq!(targets[9], Vec2::new(20.0, 0.0));
    }
}
