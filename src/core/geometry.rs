//! The small facts about triangles in the picture plane that every stage asks: which way a
//! triangle faces, where a point lies in it, a mesh's edges, and which triangles a fit
//! turned over.
//!
//! Picture coordinates have y down, so a triangle that faces the viewer (counter-clockwise
//! in the template) has a negative signed area here.

use super::buckets::Buckets;
use bevy::math::{Vec2, Vec3};

/// Twice the signed area of the triangle `a, b, c`: negative where it faces the viewer in
/// picture coordinates.
pub fn twice_signed_area([a, b, c]: [Vec2; 3]) -> f32 {
    (b - a).perp_dot(c - a)
}

/// [`twice_signed_area`] of the triangle whose corners are `positions[t]`.
pub fn twice_signed_area_of(positions: &[Vec2], triangle: [u32; 3]) -> f32 {
    twice_signed_area(triangle.map(|v| positions[v as usize]))
}

/// The barycentric coordinates of `p` in the triangle (each corner's weight, summing to
/// one), or `None` for a triangle without area.
pub fn barycentric(triangle: [Vec2; 3], p: Vec2) -> Option<Vec3> {
    let area = twice_signed_area(triangle);
    if area.abs() < 1e-9 {
        return None;
    }
    let [a, b, c] = triangle;
    let wa = (b - p).perp_dot(c - p) / area;
    let wb = (c - p).perp_dot(a - p) / area;
    Some(Vec3::new(wa, wb, 1.0 - wa - wb))
}

/// Each edge of the `triangles` over `vertex_count` vertices once, as [low end, high end],
/// ordered by low end and then high end.
pub fn mesh_edges(triangles: &[[u32; 3]], vertex_count: usize) -> Vec<[u32; 2]> {
    let sides: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    let by_low_end = Buckets::of(vertex_count, &sides);
    (0..vertex_count)
        .flat_map(|low| by_low_end.distinct(low).map(move |high| [low as u32, high]))
        .collect()
}

/// The triangles that face the viewer with their corners at `before`, and those of them
/// that face away with their corners at `after`: what a fit turned over.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Folds {
    /// Indices of the triangles facing the viewer before.
    pub front: Vec<usize>,
    /// Indices of the front triangles facing away after.
    pub folded: Vec<usize>,
}

impl Folds {
    pub fn between(before: &[Vec2], after: &[Vec2], triangles: &[[u32; 3]]) -> Folds {
        let front: Vec<usize> = (0..triangles.len())
            .filter(|&t| twice_signed_area_of(before, triangles[t]) < 0.0)
            .collect();
        let folded = front
            .iter()
            .copied()
            .filter(|&t| twice_signed_area_of(after, triangles[t]) > 0.0)
            .collect();
        Folds { front, folded }
    }

    /// The share of the front triangles that were turned over (0 where none faced the
    /// viewer).
    pub fn fraction(&self) -> f64 {
        self.folded.len() as f64 / self.front.len().max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_counter_clockwise_triangle_faces_the_viewer_with_y_down() {
        // On screen (y down) this runs clockwise: counter-clockwise in a y-up template.
        let t = [Vec2::ZERO, Vec2::new(0.0, 2.0), Vec2::new(3.0, 0.0)];
        assert_eq!(twice_signed_area(t), -6.0);
        assert_eq!(twice_signed_area([t[0], t[2], t[1]]), 6.0);
    }

    #[test]
    fn barycentric_weights_rebuild_the_point() {
        let t = [Vec2::ZERO, Vec2::new(4.0, 0.0), Vec2::new(0.0, 4.0)];
        let p = Vec2::new(1.0, 2.0);
        let w = barycentric(t, p).expect("a triangle with area");
        assert!((w.x + w.y + w.z - 1.0).abs() < 1e-6);
        let rebuilt = t[0] * w.x + t[1] * w.y + t[2] * w.z;
        assert!(rebuilt.distance(p) < 1e-5, "{rebuilt}");
        assert_eq!(barycentric([Vec2::ZERO, Vec2::X, Vec2::X * 2.0], p), None);
    }

    #[test]
    fn each_edge_is_listed_once() {
        let edges = mesh_edges(&[[0, 1, 2], [2, 1, 3]], 4);
        assert_eq!(edges, vec![[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]);
    }

    #[test]
    fn a_turned_over_triangle_is_folded() {
        let before = [Vec2::ZERO, Vec2::new(0.0, 1.0), Vec2::X, Vec2::ONE];
        // Triangle 1 faces away already; triangle 0 is turned over by moving vertex 1.
        let triangles = [[0, 1, 2], [0, 2, 1]];
        let mut after = before;
        after[1] = Vec2::new(0.0, -1.0);
        let folds = Folds::between(&before, &after, &triangles);
        assert_eq!(folds.front, vec![0]);
        assert_eq!(folds.folded, vec![0]);
        assert_eq!(folds.fraction(), 1.0);
    }
}
