//! Subdivision of a template: each edge split into equal parts and each triangle into the
//! triangles of the lattice they make, each new vertex placed and weighted by the blend of
//! the corners it lies between (an edge's two ends, or a triangle's three). A denser template follows a picture's outline more finely; the
//! benchmarks use it to time the fit from 72k to 1.16M vertices.

use super::template::{SkinWeights, TemplateModel, TriMesh};
use std::collections::HashMap;

/// The template with every edge split into `parts` (every triangle into parts², a vertex
/// count about parts² times the template's). The original vertices keep their indices (and
/// the bridges between them); skeleton and rest pose are unchanged. One part (or none)
/// gives the template as it is.
pub fn subdivide(model: &TemplateModel, parts: u32) -> TemplateModel {
    let k = parts.max(1);
    let mut lattice = Lattice {
        parts: k,
        positions: model.mesh.positions.clone(),
        skin: model.skin.clone(),
        on_edges: HashMap::new(),
    };
    let mut triangles = Vec::with_capacity(model.mesh.triangles.len() * (k * k) as usize);
    let mut points = Vec::new();
    for &corners in &model.mesh.triangles {
        // Lattice point (i, j) is a + i/k·(b − a) + j/k·(c − a), for i + j ≤ k: row j holds
        // k − j + 1 of them.
        points.clear();
        for j in 0..=k {
            for i in 0..=k - j {
                points.push(lattice.point(corners, i, j));
            }
        }
        let row_start = |j: u32| (j * (2 * k + 3 - j) / 2) as usize;
        let point = |i: u32, j: u32| points[row_start(j) + i as usize];
        for j in 0..k {
            for i in 0..k - j {
                triangles.push([point(i, j), point(i + 1, j), point(i, j + 1)]);
                if i + j + 2 <= k {
                    triangles.push([point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)]);
                }
            }
        }
    }
    TemplateModel {
        mesh: TriMesh {
            positions: lattice.positions,
            triangles,
            bridges: model.mesh.bridges.clone(),
        },
        skeleton: model.skeleton.clone(),
        skin: lattice.skin,
    }
}

/// The vertices of the subdivided template, as they are made.
struct Lattice {
    parts: u32,
    positions: Vec<bevy::math::Vec3>,
    skin: Option<SkinWeights>,
    /// The points made on edges, shared by the triangles on both sides: by the edge's ends
    /// (the lower index first) and the steps from the lower one.
    on_edges: HashMap<(u32, u32, u32), u32>,
}

impl Lattice {
    /// Lattice point (i, j) of the triangle `[a, b, c]`: a corner, a point on an edge or a
    /// point inside.
    fn point(&mut self, [a, b, c]: [u32; 3], i: u32, j: u32) -> u32 {
        match (self.parts - i - j, i, j) {
            (_, 0, 0) => a,
            (0, _, 0) => b,
            (0, 0, _) => c,
            (_, _, 0) => self.on_edge(a, b, i),
            (_, 0, _) => self.on_edge(a, c, j),
            (0, _, _) => self.on_edge(b, c, j),
            (from_a, _, _) => self.add(&[(a, from_a), (b, i), (c, j)]),
        }
    }

    /// The point `steps` parts along the edge from u to v.
    fn on_edge(&mut self, u: u32, v: u32, steps: u32) -> u32 {
        let key = if u < v {
            (u, v, steps)
        } else {
            (v, u, self.parts - steps)
        };
        if let Some(&made) = self.on_edges.get(&key) {
            return made;
        }
        let made = self.add(&[(key.0, self.parts - key.2), (key.1, key.2)]);
        self.on_edges.insert(key, made);
        made
    }

    /// A new vertex: the blend of corners, each with its share in parts.
    fn add(&mut self, corners: &[(u32, u32)]) -> u32 {
        let shares: Vec<(usize, f32)> = corners
            .iter()
            .map(|&(v, parts)| (v as usize, parts as f32 / self.parts as f32))
            .collect();
        let index = self.positions.len() as u32;
        let position = shares
            .iter()
            .map(|&(v, share)| self.positions[v] * share)
            .sum();
        self.positions.push(position);
        if let Some(skin) = &mut self.skin {
            let (joints, weights) = blend(skin, &shares);
            skin.joints.push(joints);
            skin.weights.push(weights);
        }
        index
    }
}

/// The blend of vertices' influences, each vertex with its share: the four strongest,
/// summing to one.
fn blend(skin: &SkinWeights, shares: &[(usize, f32)]) -> ([u16; 4], [f32; 4]) {
    let mut influences: Vec<(u16, f32)> = Vec::with_capacity(12);
    for &(v, share) in shares {
        for (&joint, &weight) in skin.joints[v].iter().zip(&skin.weights[v]) {
            match influences.iter_mut().find(|(j, _)| *j == joint) {
                Some((_, w)) => *w += share * weight,
                None => influences.push((joint, share * weight)),
            }
        }
    }
    influences.sort_by(|x, y| y.1.total_cmp(&x.1));
    influences.truncate(4);
    let total: f32 = influences.iter().map(|(_, w)| w).sum();
    let mut joints = [0u16; 4];
    let mut weights = [0.0f32; 4];
    for (k, (joint, weight)) in influences.into_iter().enumerate() {
        joints[k] = joint;
        weights[k] = if total > 0.0 { weight / total } else { 0.0 };
    }
    (joints, weights)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::geometry::twice_signed_area;
    use bevy::math::Vec3;

    /// Two triangles making the unit square, each corner weighted to one joint.
    fn square() -> TemplateModel {
        TemplateModel {
            mesh: TriMesh {
                positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
                triangles: vec![[0, 1, 2], [1, 3, 2]],
                bridges: Vec::new(),
            },
            skeleton: None,
            skin: Some(SkinWeights {
                joints: vec![[0, 0, 0, 0], [1, 0, 0, 0], [2, 0, 0, 0], [1, 0, 0, 0]],
                weights: vec![[1.0, 0.0, 0.0, 0.0]; 4],
            }),
        }
    }

    /// Twice the signed area of a triangle in the xy plane.
    fn twice_area(mesh: &TriMesh, [a, b, c]: [u32; 3]) -> f32 {
        twice_signed_area([a, b, c].map(|v| mesh.positions[v as usize].truncate()))
    }

    #[test]
    fn a_split_triangle_has_four_children_sharing_midpoints() {
        let fine = subdivide(&square(), 2);
        // 4 corners and 5 edges (the shared one counted once).
        assert_eq!(fine.mesh.positions.len(), 9);
        assert_eq!(fine.mesh.triangles.len(), 8);
        let skin = fine.skin.unwrap();
        let middle = fine
            .mesh
            .positions
            .iter()
            .position(|&p| p == Vec3::new(0.5, 0.0, 0.0))
            .unwrap();
        assert_eq!(skin.joints[middle][..2], [0, 1]);
        assert_eq!(skin.weights[middle][..2], [0.5, 0.5]);
        for w in &skin.weights {
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn a_triangle_split_in_thirds_covers_it_with_nine_shared_points() {
        let model = square();
        let fine = subdivide(&model, 3);
        // 4 corners, 2 points on each of 5 edges, one point inside each triangle.
        assert_eq!(fine.mesh.positions.len(), 4 + 10 + 2);
        assert_eq!(fine.mesh.triangles.len(), 18);
        // The children keep their parent's orientation and cover it.
        for &t in &fine.mesh.triangles {
            assert!(
                (twice_area(&fine.mesh, t) - 2.0 / 18.0).abs() < 1e-6,
                "{t:?}"
            );
        }
        // The first triangle's inner point is its centroid, weighted a third to each corner.
        let centroid = Vec3::new(1.0 / 3.0, 1.0 / 3.0, 0.0);
        let inner = fine
            .mesh
            .positions
            .iter()
            .position(|&p| (p - centroid).length() < 1e-6)
            .unwrap();
        let skin = fine.skin.unwrap();
        let mut influences: Vec<(u16, f32)> = skin.joints[inner]
            .iter()
            .copied()
            .zip(skin.weights[inner])
            .filter(|(_, w)| *w > 0.0)
            .collect();
        influences.sort_by_key(|(j, _)| *j);
        assert_eq!(influences.len(), 3);
        for (k, (joint, weight)) in influences.into_iter().enumerate() {
            assert_eq!(joint, k as u16);
            assert!((weight - 1.0 / 3.0).abs() < 1e-6);
        }
    }

    #[test]
    fn a_closed_surface_stays_closed() {
        // A tetrahedron: 4 vertices, 6 edges, 4 faces, split into 5 parts an edge.
        let model = TemplateModel {
            mesh: TriMesh {
                positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
                triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
                bridges: Vec::new(),
            },
            skeleton: None,
            skin: None,
        };
        let k = 5;
        let fine = subdivide(&model, k);
        assert_eq!(
            fine.mesh.positions.len() as u32,
            4 + 6 * (k - 1) + 4 * (k - 1) * (k - 2) / 2
        );
        // Every edge is shared by two triangles, once in each direction.
        let mut edges = std::collections::HashMap::new();
        for &[a, b, c] in &fine.mesh.triangles {
            for edge in [(a, b), (b, c), (c, a)] {
                *edges.entry(edge).or_insert(0) += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1, "{a} → {b}");
            assert_eq!(edges.get(&(b, a)), Some(&1), "{b} → {a}");
        }
    }
}
