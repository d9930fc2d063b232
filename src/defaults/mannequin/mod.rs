//! The default humanoid template: a smooth closed body polygonised from an implicit surface
//! of blended capsules and ellipsoids, on a 22-joint skeleton in a T-pose, with smooth skin
//! weights. Metres, Y up, facing +Z, feet on the ground (y = 0).

mod implicit;
pub mod skeleton;
mod skin_weights;
mod surface_nets;

use crate::export::glb::{GlbJoint, GlbMaterial, GlbMesh, GlbModel, GlbSkin};
use bevy::math::{Quat, UVec3, Vec2, Vec3};
use skeleton::JOINTS;
use surface_nets::Grid;

pub use skin_weights::REACH as SKIN_WEIGHT_REACH;

/// Grid spacing of the polygonisation (metres); about 13k vertices.
const SPACING: f32 = 0.0115;

/// Builds the mannequin.
pub fn mannequin() -> GlbModel {
    let body = implicit::mannequin_body();
    let lower = Vec3::new(-0.93, -0.04, -0.18);
    let upper = Vec3::new(0.93, 1.82, 0.26);
    let size = ((upper - lower) / SPACING).ceil().as_uvec3() + UVec3::ONE;
    let grid = Grid {
        origin: lower,
        spacing: SPACING,
        size,
    };
    let surface = surface_nets::polygonise(grid, |p| body.distance(p), |p| body.gradient(p), 3);

    let normals: Vec<Vec3> = surface
        .positions
        .iter()
        .map(|&p| body.gradient(p).normalize_or(Vec3::Y))
        .collect();
    let (lo, hi) = surface.positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    // A front-view planar projection: the back shares the front's texels, as the paper's
    // mirrored back texture does (§4.5).
    let uvs: Vec<Vec2> = surface
        .positions
        .iter()
        .map(|p| Vec2::new((p.x - lo.x) / (hi.x - lo.x), (hi.y - p.y) / (hi.y - lo.y)))
        .collect();
    let (joint_indices, weights) = surface
        .positions
        .iter()
        .map(|&p| skin_weights::skin_weights(&body, p))
        .unzip();

    let joints = JOINTS
        .iter()
        .enumerate()
        .map(|(j, joint)| GlbJoint {
            name: joint.name.to_string(),
            parent: joint.parent,
            translation: skeleton::local_offset(j),
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        })
        .collect();

    GlbModel {
        name: "Mannequin".into(),
        mesh: GlbMesh {
            name: "MannequinBody".into(),
            positions: surface.positions,
            normals,
            uvs,
            indices: surface.triangles.into_iter().flatten().collect(),
        },
        material: GlbMaterial {
            name: "Clay".into(),
            base_color: [0.62, 0.36, 0.22, 1.0],
            metallic: 0.0,
            roughness: 0.65,
            base_color_texture: None,
            reflectance: None,
            unlit: false,
        },
        skin: Some(GlbSkin {
            joints,
            joint_indices,
            weights,
        }),
        animations: Vec::new(),
    }
}
