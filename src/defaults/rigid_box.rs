//! The default rigid template: a unit box standing on the ground, each face a grid so that the
//! fit can bend its outline (a stack of books is rarely a perfect rectangle).

use crate::export::glb::{GlbMaterial, GlbMesh, GlbModel};
use bevy::math::{Vec2, Vec3};

/// Quads along each edge of a face.
const DIVISIONS: u32 = 8;

/// A 1 m box, bottom face on y = 0, centred on the Y axis. Faces have their own vertices (sharp
/// normals); a fit welds coincident vertices.
pub fn rigid_box() -> GlbModel {
    let mut mesh = GlbMesh {
        name: "Box".into(),
        ..Default::default()
    };
    // Each face: its outward normal and two in-face axes with `u × v = normal`.
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    ];
    let n = DIVISIONS + 1;
    for (normal, u, v) in faces {
        let first = mesh.positions.len() as u32;
        for j in 0..n {
            for i in 0..n {
                let s = i as f32 / DIVISIONS as f32;
                let t = j as f32 / DIVISIONS as f32;
                let p = normal * 0.5 + u * (s - 0.5) + v * (t - 0.5) + Vec3::Y * 0.5;
                mesh.positions.push(p);
                mesh.normals.push(normal);
                mesh.uvs.push(Vec2::new(s, 1.0 - t));
            }
        }
        for j in 0..DIVISIONS {
            for i in 0..DIVISIONS {
                let a = first + j * n + i;
                let (b, c, d) = (a + 1, a + n + 1, a + n);
                mesh.indices.extend([a, b, c, a, c, d]);
            }
        }
    }
    GlbModel {
        name: "Box".into(),
        mesh,
        material: GlbMaterial {
            name: "Cardboard".into(),
            base_color: [0.55, 0.42, 0.28, 1.0],
            metallic: 0.0,
            roughness: 0.8,
            base_color_texture: None,
            reflectance: None,
            unlit: false,
        },
        skin: None,
        animations: Vec::new(),
    }
}
