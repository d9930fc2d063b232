//! A fitted character (or any template) as a [`GlbModel`]: its mesh with smooth normals, the
//! texture's coordinates and image, and its skeleton and skin in the fitted rest pose, so that
//! any engine that reads glTF binds the fitted mesh to the fitted joints.

use super::glb::{GlbAnimation, GlbJoint, GlbMaterial, GlbMesh, GlbModel, GlbSkin};
use crate::core::template::{Skeleton, TemplateModel};
use crate::core::texture::CharacterTexture;
use crate::motion::clip::JointCurves;
use crate::motion::retarget::Retargeted;
use bevy::math::Vec2;
use image::ImageEncoder;
use thiserror::Error;

/// Why a character could not be laid out for export.
#[derive(Debug, Error)]
pub enum CharacterExportError {
    #[error("the texture could not be encoded as PNG: {0}")]
    Texture(String),
    #[error(
        "the texture has coordinates for {uvs} vertices but the mesh has {vertices}; make the texture from this fit"
    )]
    TextureMismatch { uvs: usize, vertices: usize },
}

/// A motion retargeted onto `skeleton` as a glTF animation named `name`: the same key frames
/// as the Bevy clip of it ([`crate::motion::clip::clip_for_template`]).
pub fn motion_animation(name: &str, moved: &Retargeted, skeleton: &Skeleton) -> GlbAnimation {
    let curves = JointCurves::of(moved, skeleton);
    GlbAnimation {
        name: name.into(),
        times: curves.times,
        rotations: curves.rotations,
        translations: vec![curves.hips],
    }
}

/// `model` named `name`, textured with `texture` when given (and a plain matte material
/// otherwise); add motions to its `animations` with [`motion_animation`].
pub fn character_model(
    name: &str,
    model: &TemplateModel,
    texture: Option<&CharacterTexture>,
) -> Result<GlbModel, CharacterExportError> {
    let mesh = &model.mesh;
    let uvs = match texture {
        Some(texture) if texture.uvs.len() != mesh.positions.len() => {
            return Err(CharacterExportError::TextureMismatch {
                uvs: texture.uvs.len(),
                vertices: mesh.positions.len(),
            });
        }
        Some(texture) => texture.uvs.clone(),
        None => vec![Vec2::ZERO; mesh.positions.len()],
    };
    let base_color_texture = texture.map(|t| png(&t.image)).transpose()?;
    let skin = match (&model.skeleton, &model.skin) {
        (Some(skeleton), Some(skin)) => {
            let joints = skeleton
                .joints
                .iter()
                .map(|joint| {
                    // glTF keeps each joint's transform relative to its parent.
                    let local = match joint.parent {
                        Some(p) => skeleton.joints[p].rest.inverse() * joint.rest,
                        None => joint.rest,
                    };
                    let (scale, rotation, translation) = local.to_scale_rotation_translation();
                    GlbJoint {
                        name: joint.name.clone(),
                        parent: joint.parent,
                        translation,
                        rotation: rotation.normalize(),
                        scale,
                    }
                })
                .collect();
            Some(GlbSkin {
                joints,
                joint_indices: skin.joints.clone(),
                weights: skin.weights.clone(),
            })
        }
        _ => None,
    };
    Ok(GlbModel {
        name: name.into(),
        mesh: GlbMesh {
            name: format!("{name}_mesh"),
            positions: mesh.positions.clone(),
            normals: mesh.vertex_normals(),
            uvs,
            indices: mesh.triangles.iter().flatten().copied().collect(),
        },
        material: GlbMaterial {
            name: format!("{name}_material"),
            // The texture's own colours, lit as matte paint (as the in-app material).
            base_color: [1.0; 4],
            metallic: 0.0,
            roughness: 0.9,
            base_color_texture,
        },
        skin,
        animations: Vec::new(),
    })
}

fn png(image: &image::RgbaImage) -> Result<Vec<u8>, CharacterExportError> {
    png_bytes(image).map_err(|e| CharacterExportError::Texture(e.to_string()))
}

/// `image` encoded as a PNG file's bytes.
pub fn png_bytes(image: &image::RgbaImage) -> Result<Vec<u8>, image::ImageError> {
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes).write_image(
        image.as_raw(),
        image.width(),
        image.height(),
        image::ExtendedColorType::Rgba8,
    )?;
    Ok(bytes)
}
