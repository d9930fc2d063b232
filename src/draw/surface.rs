//! The material of a composed picture's room (its floor, wall and the ground around them):
//! the picture's own colours, unlit, darkened where a shadow falls ([`CaughtShadows`]), so
//! that the room seen through the matching camera is the picture, and the models' shadows
//! fall on it.

use crate::core::room::ProjectedSurface;
use bevy::{
    asset::{Asset, Handle, RenderAssetUsages},
    color::Color,
    image::Image,
    mesh::{Indices, Mesh, PrimitiveTopology},
    pbr::{ExtendedMaterial, MaterialExtension, StandardMaterial},
    reflect::Reflect,
    render::render_resource::AsBindGroup,
    shader::ShaderRef,
};

/// The shader, embedded in the crate by [`super::CharacterMaterialPlugin`].
const SHADER: &str = "embedded://bevy_picture_character/draw/surface.wgsl";

/// A room surface's material: the base colour (and its texture) as they are, with shadows.
pub type PictureSurfaceMaterial = ExtendedMaterial<StandardMaterial, CaughtShadows>;

/// How a shadow shows on a surface that keeps its own colours: a fully shadowed fragment
/// keeps `1 − darkness` of its colour.
#[derive(Asset, AsBindGroup, Reflect, Debug, Clone, Copy)]
pub struct CaughtShadows {
    #[uniform(100)]
    pub darkness: f32,
}

/// The share of the colour a shadow takes away where it falls: a sunlit room's floor in the
/// shade is about half as bright as in the sun.
pub const SHADOW_DARKNESS: f32 = 0.45;

impl MaterialExtension for CaughtShadows {
    fn fragment_shader() -> ShaderRef {
        SHADER.into()
    }
}

/// The material of a room surface showing `picture` (or, without one, of plain `colour`).
pub fn picture_surface(picture: Option<Handle<Image>>, colour: Color) -> PictureSurfaceMaterial {
    ExtendedMaterial {
        base: StandardMaterial {
            base_color: colour,
            base_color_texture: picture,
            ..StandardMaterial::default()
        },
        extension: CaughtShadows {
            darkness: SHADOW_DARKNESS,
        },
    }
}

/// The mesh of a room surface: its positions, its one normal and its coordinates in the
/// picture.
pub fn surface_mesh(surface: &ProjectedSurface) -> Mesh {
    let arrays =
        |points: &[bevy::math::Vec3]| points.iter().map(|p| p.to_array()).collect::<Vec<_>>();
    Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::all())
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, arrays(&surface.positions))
        .with_inserted_attribute(
            Mesh::ATTRIBUTE_NORMAL,
            vec![surface.normal.to_array(); surface.positions.len()],
        )
        .with_inserted_attribute(
            Mesh::ATTRIBUTE_UV_0,
            surface
                .uvs
                .iter()
                .map(|uv| uv.to_array())
                .collect::<Vec<_>>(),
        )
        .with_inserted_indices(Indices::U32(
            surface.triangles.iter().flatten().copied().collect(),
        ))
}
