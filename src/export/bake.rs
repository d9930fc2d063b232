//! The well-seen colours baked into the file (issue 23). In the app, the character's
//! material shows a second set of texture coordinates where the picture's would stretch on
//! screen ([`crate::core::texture::grazing`]): the sides of the limbs and the body, which
//! the fitting view saw edge-on, take colours from inside the outline rather than the
//! outline's stroke drawn out into streaks. A glTF file has one set of coordinates, the same
//! from every side. So each triangle the fitting view saw at a grazing angle takes the
//! well-seen coordinates for good, and the others keep the picture's: any viewer then shows
//! the sides as the app does, and the front as the picture everywhere but on those
//! triangles, which the front sees edge-on (a pixel or so along the outline). A vertex that
//! triangles of both kinds share is split in two, with the same position, normal and skin,
//! so that the surface and its shading stay whole.

use crate::core::template::{SkinWeights, TemplateModel};
use crate::core::texture::CharacterTexture;
use bevy::math::{Vec2, Vec3};

/// A triangle takes the well-seen coordinates when its unit normal points towards the
/// fitting view by at most this: the front sees it at most this share of its area.
pub const BAKED_GRAZING: f32 = 0.15;

/// A model's mesh as it is written: each vertex's position (in `model`), normal and texture
/// coordinates, the vertices that triangles of both kinds share split in two.
#[derive(Clone, Debug)]
pub struct BakedMesh {
    pub model: TemplateModel,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
}

/// `model`'s mesh with `texture`'s well-seen coordinates baked in.
pub fn bake(model: &TemplateModel, texture: &CharacterTexture) -> BakedMesh {
    let mesh = &model.mesh;
    let normals = mesh.vertex_normals();
    let (uvs, well_seen) = (&texture.uvs, &texture.well_seen_uvs);
    let grazing: Vec<bool> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            let facing = (b - a).cross(c - a).normalize_or_zero().z.abs();
            facing <= BAKED_GRAZING && t.iter().any(|&v| well_seen[v as usize] != uvs[v as usize])
        })
        .collect();
    let mut on_square = vec![false; mesh.positions.len()];
    for (t, _) in mesh.triangles.iter().zip(&grazing).filter(|(_, g)| !**g) {
        for &v in t {
            on_square[v as usize] = true;
        }
    }
    let mut baked = BakedMesh {
        model: model.clone(),
        normals,
        uvs: uvs.clone(),
    };
    let mut split: Vec<Option<u32>> = vec![None; mesh.positions.len()];
    let mut triangles = mesh.triangles.clone();
    for (triangle, _) in triangles.iter_mut().zip(&grazing).filter(|(_, g)| **g) {
        for corner in triangle.iter_mut() {
            let v = *corner as usize;
            if !on_square[v] {
                baked.uvs[v] = well_seen[v];
            } else if well_seen[v] != uvs[v] {
                *corner = *split[v].get_or_insert_with(|| baked.copy_vertex(v, well_seen[v]));
            }
        }
    }
    baked.model.mesh.triangles = triangles;
    baked
}

impl BakedMesh {
    /// A copy of vertex `v` with the texture coordinates `uv`: its index.
    fn copy_vertex(&mut self, v: usize, uv: Vec2) -> u32 {
        let mesh = &mut self.model.mesh;
        mesh.positions.push(mesh.positions[v]);
        self.normals.push(self.normals[v]);
        self.uvs.push(uv);
        if let Some(SkinWeights { joints, weights }) = self.model.skin.as_mut() {
            joints.push(joints[v]);
            weights.push(weights[v]);
        }
        (mesh.positions.len() - 1) as u32
    }
}
