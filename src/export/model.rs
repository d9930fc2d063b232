//! A fitted character (or any template) as a [`GlbModel`]: its mesh with smooth normals, the
//! texture's coordinates and image, and its skeleton and skin in the fitted rest pose, so that
//! any engine that reads glTF binds the fitted mesh to the fitted joints.
//!
//! glTF has no texture that changes with the view: the well-seen coordinates that
//! [`crate::draw::CharacterMaterial`] shows on the surfaces seen edge-on are baked in for
//! good on the triangles the fitting view saw at a grazing angle ([`super::bake`]).

use super::bake::bake;
use super::glb::{
    GlbAnimation, GlbCamera, GlbExportError, GlbJoint, GlbMaterial, GlbMesh, GlbModel, GlbSkin,
    append_animation, write_glb, write_scene,
};
use crate::core::FittedCharacter;
use crate::core::compose::{SceneModel, ScenePlacements};
use crate::core::job::{Backdrop, FinishedJob};
use crate::core::room::Room;
use crate::core::template::{
    Skeleton, TemplateError, TemplateModel, TemplateOptions, choose_skin, template_from_slice,
    world_transforms,
};
use crate::core::texture::CharacterTexture;
use crate::draw::PAINT_REFLECTANCE;
use crate::motion::bvh::Motion;
use crate::motion::clip::{ClipError, JointCurves, retarget_onto};
use crate::motion::mapping::JointMapOverrides;
use crate::motion::retarget::Retargeted;
use bevy::color::{Color, ColorToComponents};
use bevy::math::{Mat4, Vec2, Vec3};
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
    #[error(transparent)]
    Glb(#[from] GlbExportError),
}

/// A finished job's character as a `.glb` file's bytes, named `name`: the fitted mesh with
/// its texture, skeleton and skin, and each retargeted motion as an animation of its name.
pub fn character_glb(name: &str, job: &FinishedJob) -> Result<Vec<u8>, CharacterExportError> {
    let character = character_with_motions(name, job.fitted(), &job.texture, &job.motions)?;
    Ok(write_glb(&character)?)
}

/// A finished job's whole scene as a `.glb` file's bytes, named `name`: the character and
/// its companions with their motions, and its props, each where `placements` stand it
/// ([`FinishedJob::placed_models`]), and, where the job laid its
/// room out, the room (the picture's wall and floor, and the plain wall and ground around
/// them, unlit: the picture as drawn) and the matching camera that sees it all as the
/// picture.
pub fn scene_glb(
    name: &str,
    job: &FinishedJob,
    placements: &ScenePlacements,
) -> Result<Vec<u8>, CharacterExportError> {
    let mut models = Vec::new();
    for (model, _, at) in job.placed_models(placements) {
        let glb = match model {
            SceneModel::Character => {
                character_with_motions(name, job.fitted(), &job.texture, &job.motions)?
            }
            SceneModel::Companion(i) => {
                let companion = &job.companions[i];
                let name = format!("{name}_companion_{i}");
                character_with_motions(
                    &name,
                    &companion.fitted,
                    &companion.texture,
                    &companion.motions,
                )?
            }
            SceneModel::Prop(i) => {
                let prop = &job.props[i];
                let name = format!("{name}_prop_{i}");
                character_model(&name, &prop.prop.placed, Some(&prop.texture))?
            }
        };
        models.push((glb, at));
    }
    let camera = match &job.backdrop {
        Some(backdrop) => {
            let room = room_models(name, backdrop)?;
            models.extend(room.into_iter().map(|model| (model, Mat4::IDENTITY)));
            Some(matching_camera(name, &backdrop.room))
        }
        None => None,
    };
    let models: Vec<(&GlbModel, Mat4)> = models.iter().map(|(m, at)| (m, *at)).collect();
    Ok(write_scene(name, &models, camera.as_ref())?)
}

/// A fitted character with its texture, and each retargeted motion as an animation of its
/// name.
fn character_with_motions(
    name: &str,
    fitted: &FittedCharacter,
    texture: &CharacterTexture,
    motions: &[(String, Retargeted)],
) -> Result<GlbModel, CharacterExportError> {
    let model = &fitted.model;
    let mut glb = character_model(name, model, Some(texture))?;
    if let Some(skeleton) = &model.skeleton {
        glb.animations.extend(
            motions
                .iter()
                .map(|(motion, moved)| motion_animation(motion, moved, skeleton)),
        );
    }
    Ok(glb)
}

/// The room's models: its wall and floor in one mesh, textured by the completed picture,
/// and the plain wall and ground in their colours.
fn room_models(name: &str, backdrop: &Backdrop) -> Result<Vec<GlbModel>, CharacterExportError> {
    let room = &backdrop.room;
    let (wall, floor) = (room.wall(), room.floor());
    let offset = wall.positions.len() as u32;
    let drawn = GlbMesh {
        name: format!("{name}_room_mesh"),
        positions: [&wall.positions[..], &floor.positions].concat(),
        normals: (wall.positions.iter().map(|_| wall.normal))
            .chain(floor.positions.iter().map(|_| floor.normal))
            .collect(),
        uvs: [&wall.uvs[..], &floor.uvs].concat(),
        indices: (wall.triangles.iter().flatten().copied())
            .chain(floor.triangles.iter().flatten().map(|i| i + offset))
            .collect(),
    };
    let [wall_colour, ground_colour] = backdrop.plain_colours;
    Ok(vec![
        unlit_model(
            format!("{name}_room"),
            drawn,
            WHITE,
            Some(png(&backdrop.picture)?),
        ),
        unlit_model(
            format!("{name}_plain_wall"),
            plain_quad(
                format!("{name}_plain_wall_mesh"),
                room.plain_wall(),
                Facing::Front,
            ),
            linear(wall_colour),
            None,
        ),
        unlit_model(
            format!("{name}_ground"),
            plain_quad(format!("{name}_ground_mesh"), room.ground(), Facing::Up),
            linear(ground_colour),
            None,
        ),
    ])
}

const WHITE: [f32; 4] = [1.0; 4];

/// An sRGB colour as glTF's linear base colour factor.
fn linear(image::Rgba([r, g, b, _]): image::Rgba<u8>) -> [f32; 4] {
    Color::srgb_u8(r, g, b).to_linear().to_f32_array()
}

/// A model named `name` showing `mesh` in `colour` (times the `texture`'s where given),
/// whatever the light.
fn unlit_model(
    name: String,
    mesh: GlbMesh,
    colour: [f32; 4],
    texture: Option<Vec<u8>>,
) -> GlbModel {
    GlbModel {
        material: GlbMaterial {
            name: format!("{name}_material"),
            base_color: colour,
            metallic: 0.0,
            roughness: 1.0,
            base_color_texture: texture,
            reflectance: None,
            unlit: true,
        },
        name,
        mesh,
        skin: None,
        animations: Vec::new(),
    }
}

/// Which way a plain rectangle faces.
#[derive(Clone, Copy)]
enum Facing {
    /// Lying, facing up: its size along x and z.
    Up,
    /// Standing, facing +Z (the picture's viewer): its size along x and y.
    Front,
}

/// A rectangle at `centre` of `size`, facing `facing`, counter-clockwise seen from the side
/// it faces.
fn plain_quad(name: String, (centre, size): (Vec3, Vec2), facing: Facing) -> GlbMesh {
    let across = Vec3::X * size.x / 2.0;
    let (up, normal) = match facing {
        Facing::Up => (Vec3::NEG_Z * size.y / 2.0, Vec3::Y),
        Facing::Front => (Vec3::Y * size.y / 2.0, Vec3::Z),
    };
    GlbMesh {
        name,
        positions: vec![
            centre - across - up,
            centre + across - up,
            centre + across + up,
            centre - across + up,
        ],
        normals: vec![normal; 4],
        uvs: vec![Vec2::ZERO; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
    }
}

/// The room's matching camera as glTF's.
fn matching_camera(name: &str, room: &Room) -> GlbCamera {
    let (width, height) = room.camera.picture_size;
    let (znear, zfar) = room.depth_range();
    GlbCamera {
        name: format!("{name}_camera"),
        yfov: room.camera.vertical_fov(),
        aspect_ratio: width as f32 / height as f32,
        znear,
        zfar,
        translation: room.camera.eye,
        rotation: room.camera.rotation(),
    }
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
    let (model, normals, uvs) = match texture {
        Some(texture) if texture.uvs.len() != model.mesh.positions.len() => {
            return Err(CharacterExportError::TextureMismatch {
                uvs: texture.uvs.len(),
                vertices: model.mesh.positions.len(),
            });
        }
        Some(texture) => {
            let baked = bake(model, texture);
            (baked.model, baked.normals, baked.uvs)
        }
        None => (
            model.clone(),
            model.mesh.vertex_normals(),
            vec![Vec2::ZERO; model.mesh.positions.len()],
        ),
    };
    let mesh = &model.mesh;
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
            normals,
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
            reflectance: Some(PAINT_REFLECTANCE),
            unlit: false,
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

/// Why a motion could not be added to a character's file.
#[derive(Debug, Error)]
pub enum AddMotionError {
    #[error(transparent)]
    Template(#[from] TemplateError),
    #[error(transparent)]
    Clip(#[from] ClipError),
    #[error(
        "the joint `{0}` hangs below nodes that are not joints; motions are added to files whose joints are each other's children"
    )]
    NodesBetweenJoints(String),
    #[error(transparent)]
    Glb(#[from] GlbExportError),
}

/// The character file `bytes` (a skinned `.glb`; `file` names it in errors) with `motion`
/// added as the animation `name`: retargeted onto its skeleton, its joints' rotations keyed
/// on their nodes, and the hips' path brought from the template's space (Y-up metres) into
/// the file's, under whatever nodes the skeleton hangs from. Nothing else in the file changes.
pub fn add_motion(
    bytes: &[u8],
    file: &str,
    name: &str,
    motion: &Motion,
) -> Result<Vec<u8>, AddMotionError> {
    let template = template_from_slice(file, bytes, &TemplateOptions::default())?;
    let skeleton = template.skeleton.as_ref().ok_or(ClipError::Rigid)?;
    let moved = retarget_onto(motion, &template, &JointMapOverrides::default())?;
    let mut curves = JointCurves::of(&moved, skeleton);

    // The file's nodes: each joint's (the chosen skin's joints, in the skeleton's order), each
    // node's parent, and every node's rest transform in the file.
    let gltf = crate::core::template::parse_gltf(bytes).map_err(|source| TemplateError::Gltf {
        path: file.into(),
        source,
    })?;
    let document = &gltf.document;
    let options = TemplateOptions::default();
    let skin = choose_skin(file, document, &options)?.ok_or(ClipError::Rigid)?;
    let nodes: Vec<usize> = skin.joints().map(|node| node.index()).collect();
    let mut parents = vec![None; document.nodes().count()];
    for node in document.nodes() {
        for child in node.children() {
            parents[child.index()] = Some(node.index());
        }
    }
    // A joint's rotation is keyed relative to its parent joint: its node must hang right
    // below that joint's node (the hips' own pose is brought into its node's frame below).
    for (j, (joint, &node)) in skeleton.joints.iter().zip(&nodes).enumerate() {
        if let Some(p) = joint.parent
            && j != curves.hips.0
            && parents[node] != Some(nodes[p])
        {
            return Err(AddMotionError::NodesBetweenJoints(joint.name.clone()));
        }
    }
    let globals = world_transforms(file, document)?;

    // The loader's normalisation (file space to template space) from the hips at rest, and
    // the transform that takes the hips' template-space pose to its node's local one.
    let (hips, translations) = &mut curves.hips;
    let hips_node = nodes[*hips];
    let to_template = skeleton.joints[*hips].rest * globals[hips_node].inverse();
    let above = parents[hips_node].map_or(Mat4::IDENTITY, |p| globals[p]);
    let to_local = (to_template * above).inverse();
    let parent_rest = skeleton.joints[*hips]
        .parent
        .map_or(Mat4::IDENTITY, |p| skeleton.joints[p].rest);
    if let Some((_, rotations)) = curves.rotations.iter_mut().find(|(j, _)| j == hips) {
        for (rotation, translation) in rotations.iter_mut().zip(translations.iter_mut()) {
            let pose = parent_rest * Mat4::from_rotation_translation(*rotation, *translation);
            let (_, r, t) = (to_local * pose).to_scale_rotation_translation();
            (*rotation, *translation) = (r.normalize(), t);
        }
    }
    let animation = GlbAnimation {
        name: name.into(),
        times: curves.times,
        rotations: curves.rotations,
        translations: vec![curves.hips],
    };
    let nodes: Vec<u32> = nodes.iter().map(|&n| n as u32).collect();
    Ok(append_animation(bytes, &animation, &nodes)?)
}
