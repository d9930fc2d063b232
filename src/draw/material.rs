//! The character's material: the picture as the base colour, lit as matte paint, through
//! Bevy's standard PBR shader extended ([`WellSeenColours`]) so that a surface the fitting
//! view saw at a grazing angle shows colours from inside the outline rather than the
//! outline's stroke stretched across it ([`crate::core::texture::grazing`]).

use bevy::{
    asset::{Asset, Handle, embedded_asset},
    image::Image,
    math::{UVec2, Vec2},
    pbr::{ExtendedMaterial, MaterialExtension, MaterialPlugin, StandardMaterial},
    prelude::{App, Plugin},
    reflect::Reflect,
    render::render_resource::AsBindGroup,
    shader::ShaderRef,
};

use super::surface::PictureSurfaceMaterial;

/// How much light a character's paint reflects at normal incidence (Bevy's reflectance; 0.5
/// is a plain dielectric's 4%): a drawing has little sheen.
pub const PAINT_REFLECTANCE: f32 = 0.2;

/// The shader, embedded in the crate by [`CharacterMaterialPlugin`].
const SHADER: &str = "embedded://bevy_picture_character/draw/material.wgsl";

/// A fitted character's material.
pub type CharacterMaterial = ExtendedMaterial<StandardMaterial, WellSeenColours>;

/// Where the texture is read from the well-seen coordinates (the mesh's `UV_1`) instead of
/// the picture's own (`UV_0`): by how stretched the texture is on screen, as the ratio of the
/// greatest to the least stretch of its texels across the screen's pixels (1 in the fitting
/// view; a side the fitting view saw at 75° and this view sees squarely, about 4).
#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct WellSeenColours {
    /// The texture's width and height in texels (the texture keeps its size: a new one needs
    /// a new material).
    #[uniform(100)]
    pub texture_size: Vec2,
    /// The stretch at which the well-seen coordinates begin to be taken.
    #[uniform(100)]
    pub stretch_from: f32,
    /// The stretch from which only they are.
    #[uniform(100)]
    pub stretch_to: f32,
}

impl WellSeenColours {
    /// For a texture of `size` texels: the well-seen coordinates taken in from a stretch of
    /// 1.5 (a square surface seen at 48° from its normal) to 3.
    pub fn new(size: UVec2) -> Self {
        Self {
            texture_size: size.as_vec2(),
            stretch_from: 1.5,
            stretch_to: 3.0,
        }
    }
}

impl MaterialExtension for WellSeenColours {
    fn fragment_shader() -> ShaderRef {
        SHADER.into()
    }

    fn deferred_fragment_shader() -> ShaderRef {
        SHADER.into()
    }
}

/// The material of a textured character whose texture (`texture`, `size` texels) the
/// fitting made: the picture as its base colour, lit as matte paint (a drawing has no sheen).
pub fn character_material(texture: Handle<Image>, size: UVec2) -> CharacterMaterial {
    ExtendedMaterial {
        base: StandardMaterial {
            base_color_texture: Some(texture),
            perceptual_roughness: 0.9,
            metallic: 0.0,
            reflectance: PAINT_REFLECTANCE,
            ..StandardMaterial::default()
        },
        extension: WellSeenColours::new(size),
    }
}

/// Renders [`CharacterMaterial`] and the room's [`PictureSurfaceMaterial`]: their shaders
/// and Bevy's material plugins for them. The
/// [`crate::PictureCharacterPlugins`] add it; add it yourself to show a character without
/// them. Adding it again (the headless renderer adds it too) changes nothing.
pub struct CharacterMaterialPlugin;

impl Plugin for CharacterMaterialPlugin {
    fn build(&self, app: &mut App) {
        if app.is_plugin_added::<MaterialPlugin<CharacterMaterial>>() {
            return;
        }
        embedded_asset!(app, "material.wgsl");
        embedded_asset!(app, "surface.wgsl");
        app.add_plugins((
            MaterialPlugin::<CharacterMaterial>::default(),
            MaterialPlugin::<PictureSurfaceMaterial>::default(),
        ));
    }

    fn is_unique(&self) -> bool {
        false
    }
}
