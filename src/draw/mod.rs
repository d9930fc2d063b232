//! Bevy assets from a fitted character: its mesh (positions, smooth normals, its two sets of
//! texture coordinates, and joint indices and weights where it has a skin), its texture as an
//! `Image` and the material that shows it ([`material`]); the material of a composed
//! picture's room ([`surface`]).

pub mod material;
pub mod surface;

pub use material::{
    CharacterMaterial, CharacterMaterialPlugin, PAINT_REFLECTANCE, WellSeenColours,
    character_material,
};
pub use surface::{CaughtShadows, PictureSurfaceMaterial, picture_surface, surface_mesh};

use crate::core::template::TemplateModel;
use crate::core::texture::CharacterTexture;
use bevy::{
    asset::RenderAssetUsages,
    image::Image,
    math::Vec2,
    mesh::{Indices, Mesh, PrimitiveTopology, VertexAttributeValues},
};

/// The still mesh of `model` (a fitted character, or any template), with `texture`'s
/// coordinates when given (its well-seen ones as the second set, `UV_1`). Kept in the main
/// world too, so it can be read and deformed later.
pub fn character_mesh(model: &TemplateModel, texture: Option<&CharacterTexture>) -> Mesh {
    let mesh = &model.mesh;
    let normals: Vec<[f32; 3]> = mesh.vertex_normals().iter().map(|n| n.to_array()).collect();
    let mut built = Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::all())
        .with_inserted_attribute(
            Mesh::ATTRIBUTE_POSITION,
            mesh.positions
                .iter()
                .map(|p| p.to_array())
                .collect::<Vec<_>>(),
        )
        .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
        .with_inserted_indices(Indices::U32(
            mesh.triangles.iter().flatten().copied().collect(),
        ));
    if let Some(texture) = texture {
        let arrays = |uvs: &[Vec2]| uvs.iter().map(|uv| uv.to_array()).collect::<Vec<_>>();
        built.insert_attribute(Mesh::ATTRIBUTE_UV_0, arrays(&texture.uvs));
        built.insert_attribute(Mesh::ATTRIBUTE_UV_1, arrays(&texture.well_seen_uvs));
    }
    built
}

/// As [`character_mesh`], with the skin's joint indices and weights where `model` has one:
/// the entity that draws it needs a `SkinnedMesh` (Bevy's pipelines for a mesh with joints
/// expect one).
pub fn skinned_character_mesh(model: &TemplateModel, texture: Option<&CharacterTexture>) -> Mesh {
    let mut built = character_mesh(model, texture);
    if let Some(skin) = &model.skin {
        built.insert_attribute(
            Mesh::ATTRIBUTE_JOINT_INDEX,
            VertexAttributeValues::Uint16x4(skin.joints.clone()),
        );
        built.insert_attribute(Mesh::ATTRIBUTE_JOINT_WEIGHT, skin.weights.clone());
    }
    built
}

/// The texture as a Bevy image (sRGB colours).
pub fn texture_image(texture: &CharacterTexture) -> Image {
    Image::from_dynamic(texture.image.clone().into(), true, RenderAssetUsages::all())
}
