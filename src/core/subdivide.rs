//! Midpoint subdivision of a template: each triangle split in four at its edges' midpoints,
//! each new vertex weighted by the blend of its edge's two ends. A denser template follows a
//! picture's outline more finely; the benchmarks use it to time the fit at 100k and 1M
//! vertices.

use super::template::{SkinWeights, TemplateModel, TriMesh};
use std::collections::HashMap;

/// The template with every triangle split in four. The original vertices keep their indices
/// (and the bridges between them); skeleton and rest pose are unchanged.
pub fn subdivide(model: &TemplateModel) -> TemplateModel {
    let mesh = &model.mesh;
    let mut positions = mesh.positions.clone();
    let mut skin = model.skin.clone();
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
    let mut midpoint = |a: u32, b: u32| {
        *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let index = positions.len() as u32;
            positions.push((positions[a as usize] + positions[b as usize]) * 0.5);
            if let Some(skin) = &mut skin {
                let (joints, weights) = blend(skin, a as usize, b as usize);
                skin.joints.push(joints);
                skin.weights.push(weights);
            }
            index
        })
    };
    let mut triangles = Vec::with_capacity(mesh.triangles.len() * 4);
    for &[a, b, c] in &mesh.triangles {
        let (ab, bc, ca) = (midpoint(a, b), midpoint(b, c), midpoint(c, a));
        triangles.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    TemplateModel {
        mesh: TriMesh {
            positions,
            triangles,
            bridges: mesh.bridges.clone(),
        },
        skeleton: model.skeleton.clone(),
        skin,
    }
}

/// The half-and-half blend of two vertices' influences: the four strongest, summing to one.
fn blend(skin: &SkinWeights, a: usize, b: usize) -> ([u16; 4], [f32; 4]) {
    let mut influences: Vec<(u16, f32)> = Vec::with_capacity(8);
    for v in [a, b] {
        for (&joint, &weight) in skin.joints[v].iter().zip(&skin.weights[v]) {
            match influences.iter_mut().find(|(j, _)| *j == joint) {
                Some((_, w)) => *w += 0.5 * weight,
                None => influences.push((joint, 0.5 * weight)),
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
    use bevy::math::Vec3;

    #[test]
    fn a_split_triangle_has_four_children_sharing_midpoints() {
        let model = TemplateModel {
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
        };
        let fine = subdivide(&model);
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
}
