//! Silhouette fitting (§4.1): each silhouette vertex gets its place on the contour loop. The
//! pinned vertices go where their correspondences put them; the vertices between two pinned
//! ones are spread along the contour between them with equal arc length,
//! |s_i s_i+1| = |s_p(j) s_p(j+1)| / (p(j+1) − p(j)), as the paper does — or, as an option,
//! in the proportions of arc length they have on the template's own outline, which gives a
//! template back exactly when the picture is its own silhouette.

use crate::core::contour::ContourLoop;
use crate::core::correspond::LoopPair;
use bevy::math::Vec2;

/// How the silhouette vertices between two pinned ones are spread along the contour.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SilhouetteSpacing {
    /// Equal arc length between consecutive vertices (§4.1).
    #[default]
    EqualArc,
    /// The arc-length proportions the vertices have on the template's outline.
    AsTemplate,
}

/// The contour position of every silhouette vertex (its arc length along the contour loop
/// from the loop's first point), in silhouette order, given the silhouette vertices' own
/// places (`outline`, pixels). `pairs` must be validated (sorted along the silhouette, same
/// cyclic order on the contour).
pub fn fit_silhouette(
    outline: &[Vec2],
    pairs: &[LoopPair],
    contour: &ContourLoop,
    spacing: SilhouetteSpacing,
) -> Vec<f32> {
    let silhouette_len = outline.len();
    let perimeter = contour.perimeter();
    let mut targets = vec![0.0; silhouette_len];
    for (j, from) in pairs.iter().enumerate() {
        let to = pairs[(j + 1) % pairs.len()];
        // Steps along the silhouette and arc length along the contour to the next pin, both
        // taken forward round the loops.
        let steps = (to.silhouette + silhouette_len - from.silhouette - 1) % silhouette_len + 1;
        let mut arc = (to.contour - from.contour).rem_euclid(perimeter);
        if pairs.len() == 1 || arc == 0.0 {
            arc = perimeter;
        }
        // Each vertex's fraction of the way from this pin to the next.
        let mut along: Vec<f32> = (0..=steps).map(|k| k as f32).collect();
        if spacing == SilhouetteSpacing::AsTemplate {
            for k in 0..steps {
                let a = outline[(from.silhouette + k) % silhouette_len];
                let b = outline[(from.silhouette + k + 1) % silhouette_len];
                along[k + 1] = along[k] + a.distance(b);
            }
        }
        let total = along[steps].max(f32::MIN_POSITIVE);
        for k in 0..steps {
            let s = from.contour + arc * along[k] / total;
            targets[(from.silhouette + k) % silhouette_len] = s.rem_euclid(perimeter);
        }
    }
    targets
}

#[cfg(test)]
mod tests {
    use super::*;

    fn places(contour: &ContourLoop, arcs: Vec<f32>) -> Vec<Vec2> {
        contour.points_at(&arcs)
    }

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
        let outline = vec![Vec2::ZERO; 10];
        let targets = places(
            &contour,
            fit_silhouette(&outline, &pairs, &contour, SilhouetteSpacing::EqualArc),
        );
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

    #[test]
    fn template_spacing_keeps_the_outlines_proportions() {
        let contour = square();
        let pairs = [
            LoopPair {
                silhouette: 0,
                contour: 0.0,
            },
            LoopPair {
                silhouette: 3,
                contour: 40.0,
            },
        ];
        // On the template, vertex 1 is a quarter and vertex 2 three quarters of the way.
        let mut outline = vec![Vec2::ZERO; 6];
        outline[1] = Vec2::new(1.0, 0.0);
        outline[2] = Vec2::new(3.0, 0.0);
        outline[3] = Vec2::new(4.0, 0.0);
        let targets = places(
            &contour,
            fit_silhouette(&outline, &pairs, &contour, SilhouetteSpacing::AsTemplate),
        );
        assert!(
            targets[1].distance(Vec2::new(0.0, 10.0)) < 1e-4,
            "{}",
            targets[1]
        );
        assert!(
            targets[2].distance(Vec2::new(0.0, 30.0)) < 1e-4,
            "{}",
            targets[2]
        );
    }
}
