//! Writing glTF binary (`.glb`) files with the `gltf` crate's JSON types.
//!
//! [`GlbModel`] is the plain description of one (optionally skinned) triangle mesh with its
//! material and joint hierarchy; [`write_glb`] lays it out as a single binary buffer and a
//! glTF 2.0 JSON document, and [`write_scene`] lays out several side by side, with a camera.
//! The output is deterministic: the same models give the same bytes.

use bevy::math::{Affine3A, Mat4, Quat, Vec2, Vec3};
use gltf::json::{
    self, Index,
    accessor::{ComponentType, GenericComponentType, Type},
    buffer::Target,
    validation::{Checked, USize64},
};
use std::collections::BTreeMap;
use thiserror::Error;

/// The glTF extensions that carry a material's reflectance, and that it is unlit.
const SPECULAR_EXTENSION: &str = "KHR_materials_specular";
const UNLIT_EXTENSION: &str = "KHR_materials_unlit";

/// A mesh, its material and (for a character) its skeleton and skin, ready to be written.
#[derive(Clone, Debug)]
pub struct GlbModel {
    /// The model's name: the scene's, written alone; its nodes' and errors' otherwise.
    pub name: String,
    pub mesh: GlbMesh,
    pub material: GlbMaterial,
    /// Joints and per-vertex influences; `None` for a rigid model.
    pub skin: Option<GlbSkin>,
    /// Motions of the skin's joints.
    pub animations: Vec<GlbAnimation>,
}

/// One motion of a skeleton: key times and, for some joints, their local rotation or
/// translation at each key (linearly interpolated).
#[derive(Clone, Debug, Default)]
pub struct GlbAnimation {
    pub name: String,
    /// Seconds, increasing.
    pub times: Vec<f32>,
    /// A joint (index in [`GlbSkin::joints`]) and its rotation at every key.
    pub rotations: Vec<(usize, Vec<Quat>)>,
    /// A joint and its translation at every key.
    pub translations: Vec<(usize, Vec<Vec3>)>,
}

/// Vertex and index data of one triangle mesh, in metres, Y up.
#[derive(Clone, Debug, Default)]
pub struct GlbMesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    /// Counter-clockwise triangles (glTF's front face).
    pub indices: Vec<u32>,
}

/// A metallic-roughness material, optionally with a base colour texture.
#[derive(Clone, Debug)]
pub struct GlbMaterial {
    pub name: String,
    /// Linear RGBA; multiplies the texture where there is one.
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    /// A PNG file's bytes, embedded and sampled with the mesh's UVs (sRGB colours).
    pub base_color_texture: Option<Vec<u8>>,
    /// How much light a dielectric surface reflects at normal incidence, in Bevy's terms (0.5
    /// is glTF's default 4%); written as `KHR_materials_specular`'s factor where given.
    pub reflectance: Option<f32>,
    /// Shown as its colours are, whatever the light (`KHR_materials_unlit`): a picture.
    pub unlit: bool,
}

/// A perspective camera and where it stands: it looks down its own −Z, +Y up (glTF 2.0
/// §3.10).
#[derive(Clone, Debug)]
pub struct GlbCamera {
    pub name: String,
    /// The vertical field of view (radians).
    pub yfov: f32,
    pub aspect_ratio: f32,
    pub znear: f32,
    pub zfar: f32,
    pub translation: Vec3,
    pub rotation: Quat,
}

/// One joint of a skeleton, in its rest (bind) pose relative to its parent.
#[derive(Clone, Debug)]
pub struct GlbJoint {
    pub name: String,
    /// Index of the parent joint in [`GlbSkin::joints`]; parents come before children.
    pub parent: Option<usize>,
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

/// A skeleton and the influences of its joints on each vertex of the mesh.
#[derive(Clone, Debug)]
pub struct GlbSkin {
    pub joints: Vec<GlbJoint>,
    /// Up to four joint indices per vertex (`JOINTS_0`).
    pub joint_indices: Vec<[u16; 4]>,
    /// The matching weights, summing to one (`WEIGHTS_0`).
    pub weights: Vec<[f32; 4]>,
}

impl GlbSkin {
    /// Each joint's rest transform in model space, parents before children.
    pub fn global_rest_transforms(&self) -> Vec<Mat4> {
        let mut globals: Vec<Mat4> = Vec::with_capacity(self.joints.len());
        for joint in &self.joints {
            let local = Mat4::from_scale_rotation_translation(
                joint.scale,
                joint.rotation,
                joint.translation,
            );
            let global = match joint.parent {
                Some(parent) => globals[parent] * local,
                None => local,
            };
            globals.push(global);
        }
        globals
    }
}

/// Why a model could not be written.
#[derive(Debug, Error)]
pub enum GlbExportError {
    #[error(
        "mesh '{mesh}' has {positions} positions but {other} {attribute}: every vertex attribute needs one value per vertex"
    )]
    AttributeLength {
        mesh: String,
        attribute: &'static str,
        positions: usize,
        other: usize,
    },
    #[error("mesh '{mesh}' has an index {index} past its {vertices} vertices")]
    IndexOutOfRange {
        mesh: String,
        index: u32,
        vertices: usize,
    },
    #[error(
        "joint {joint} of '{model}' names parent {parent}, which does not come before it: list parents first"
    )]
    JointOrder {
        model: String,
        joint: usize,
        parent: usize,
    },
    #[error(
        "animation '{animation}' of '{model}' has {keys} keys for joint {joint} but {times} key times, or names a joint the skin lacks"
    )]
    AnimationKeys {
        model: String,
        animation: String,
        joint: usize,
        keys: usize,
        times: usize,
    },
    #[error("animation '{animation}' of '{model}' needs increasing key times and a skin to move")]
    AnimationTimes { model: String, animation: String },
    #[error("could not encode the glTF document: {0}")]
    Encode(String),
    #[error("the file could not be extended: {0}")]
    Read(String),
}

/// Lays `model` out as a `.glb` file.
pub fn write_glb(model: &GlbModel) -> Result<Vec<u8>, GlbExportError> {
    write_scene(&model.name, &[(model, Mat4::IDENTITY)], None)
}

/// Lays `models` out as one `.glb` file's scene named `name`, each with its own nodes (its
/// mesh, and its skeleton where it has one) placed by its transform, with `camera` where
/// given.
pub fn write_scene(
    name: &str,
    models: &[(&GlbModel, Mat4)],
    camera: Option<&GlbCamera>,
) -> Result<Vec<u8>, GlbExportError> {
    for (model, _) in models {
        validate(model)?;
    }
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(concat!("bevy_picture_character ", env!("CARGO_PKG_VERSION")).into()),
            version: "2.0".into(),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = BinaryChunk::default();
    let mut scene_nodes = Vec::new();
    for (model, placed) in models {
        scene_nodes.extend(push_model(&mut root, &mut bin, model, *placed));
    }
    let materials = || models.iter().map(|(model, _)| &model.material);
    if materials().any(|material| material.reflectance.is_some()) {
        root.extensions_used.push(SPECULAR_EXTENSION.into());
    }
    if materials().any(|material| material.unlit) {
        root.extensions_used.push(UNLIT_EXTENSION.into());
    }
    if let Some(camera) = camera {
        scene_nodes.push(push_camera(&mut root, camera));
    }
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(name.into()),
        nodes: scene_nodes,
    });
    root.scene = Some(scene);

    root.push(json::Buffer {
        byte_length: USize64::from(bin.bytes.len()),
        extensions: None,
        extras: Default::default(),
        name: None,
        uri: None,
    });
    glb_bytes(&root, bin)
}

/// Adds `model`'s mesh, material, skin and animations to `root`, placed by `placed`;
/// returns its root nodes.
fn push_model(
    root: &mut json::Root,
    bin: &mut BinaryChunk,
    model: &GlbModel,
    placed: Mat4,
) -> Vec<Index<json::Node>> {
    let mesh = &model.mesh;
    let mut attributes = BTreeMap::new();
    let (min, max) = bounds(&mesh.positions);
    let position = bin.push_accessor(
        root,
        Array::floats(&mesh.positions, Type::Vec3, |p| p.to_array()),
        Some(Target::ArrayBuffer),
        Some((min.to_array().into(), max.to_array().into())),
    );
    attributes.insert(Checked::Valid(json::mesh::Semantic::Positions), position);
    let normal = bin.push_accessor(
        root,
        Array::floats(&mesh.normals, Type::Vec3, |n| n.to_array()),
        Some(Target::ArrayBuffer),
        None,
    );
    attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), normal);
    let uv = bin.push_accessor(
        root,
        Array::floats(&mesh.uvs, Type::Vec2, |uv| uv.to_array()),
        Some(Target::ArrayBuffer),
        None,
    );
    attributes.insert(Checked::Valid(json::mesh::Semantic::TexCoords(0)), uv);

    if let Some(skin) = &model.skin {
        let joints = bin.push_accessor(
            root,
            Array::joints(&skin.joint_indices),
            Some(Target::ArrayBuffer),
            None,
        );
        attributes.insert(Checked::Valid(json::mesh::Semantic::Joints(0)), joints);
        let weights = bin.push_accessor(
            root,
            Array::floats(&skin.weights, Type::Vec4, |w| *w),
            Some(Target::ArrayBuffer),
            None,
        );
        attributes.insert(Checked::Valid(json::mesh::Semantic::Weights(0)), weights);
    }

    let indices = bin.push_accessor(
        root,
        Array::indices(&mesh.indices),
        Some(Target::ElementArrayBuffer),
        None,
    );

    let texture = model
        .material
        .base_color_texture
        .as_ref()
        .map(|png| push_texture(root, bin, png));
    let material = root.push(material_json(&model.material, texture));
    let mesh_index = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some(mesh.name.clone()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material: Some(material),
            mode: Checked::Valid(json::mesh::Mode::Triangles),
            targets: None,
        }],
        weights: None,
    });

    let mut model_nodes = Vec::new();
    let mut mesh_node = json::Node {
        mesh: Some(mesh_index),
        name: Some(mesh.name.clone()),
        ..Default::default()
    };
    let (scale, rotation, translation) = placed.to_scale_rotation_translation();
    let place = |node: &mut json::Node| {
        node.translation = Some(translation.to_array());
        node.rotation = Some(json::scene::UnitQuaternion(rotation.normalize().to_array()));
        node.scale = Some(scale.to_array());
    };
    if let Some(skin) = &model.skin {
        let (skin_index, skeleton_roots, first_joint) = push_skin(root, bin, skin);
        mesh_node.skin = Some(skin_index);
        if placed == Mat4::IDENTITY {
            model_nodes.extend(skeleton_roots);
        } else {
            // A skinned mesh goes where its joints go: the skeleton is placed, under a node
            // of its own.
            let mut placement = json::Node {
                name: Some(format!("{}_placement", model.name)),
                children: Some(skeleton_roots),
                ..Default::default()
            };
            place(&mut placement);
            model_nodes.push(root.push(placement));
        }
        let nodes: Vec<u32> = (0..skin.joints.len() as u32)
            .map(|j| first_joint + j)
            .collect();
        for animation in &model.animations {
            push_animation(root, bin, animation, &nodes);
        }
    }
    if model.skin.is_none() && placed != Mat4::IDENTITY {
        place(&mut mesh_node);
    }
    // The mesh and the skeleton are the scene's roots: a skinned mesh's parents would move
    // nothing (glTF 2.0 §3.7.3.3), so the validator asks that it have none.
    model_nodes.insert(0, root.push(mesh_node));
    model_nodes
}

/// Adds `camera` and the node that places it; returns the node.
fn push_camera(root: &mut json::Root, camera: &GlbCamera) -> Index<json::Node> {
    let index = root.push(json::Camera {
        name: Some(camera.name.clone()),
        orthographic: None,
        perspective: Some(json::camera::Perspective {
            aspect_ratio: Some(camera.aspect_ratio),
            yfov: camera.yfov,
            zfar: Some(camera.zfar),
            znear: camera.znear,
            extensions: None,
            extras: Default::default(),
        }),
        type_: Checked::Valid(json::camera::Type::Perspective),
        extensions: None,
        extras: Default::default(),
    });
    root.push(json::Node {
        camera: Some(index),
        name: Some(camera.name.clone()),
        translation: Some(camera.translation.to_array()),
        rotation: Some(json::scene::UnitQuaternion(
            camera.rotation.normalize().to_array(),
        )),
        ..Default::default()
    })
}

/// Adds `animation` to the `.glb` file `bytes`, its joint `j` animating node `nodes[j]` of
/// the file; everything else in the file stays as it was.
pub fn append_animation(
    bytes: &[u8],
    animation: &GlbAnimation,
    nodes: &[u32],
) -> Result<Vec<u8>, GlbExportError> {
    let gltf = crate::core::template::parse_gltf(bytes)
        .map_err(|e| GlbExportError::Read(e.to_string()))?;
    let blob = gltf.blob.clone();
    let mut root = gltf.document.into_json();
    // The binary chunk must be the file's first buffer, to append to (glTF 2.0 §4.4.3.2).
    let (Some(blob), Some(json::Buffer { uri: None, .. })) = (blob, root.buffers.first()) else {
        return Err(GlbExportError::Read(
            "its data is not in the file's binary chunk; give a self-contained .glb".into(),
        ));
    };
    if let Some(&node) = nodes.iter().find(|&&n| n as usize >= root.nodes.len()) {
        return Err(GlbExportError::Read(format!(
            "the animation names node {node}, which the file does not have"
        )));
    }
    let name = root
        .scenes
        .first()
        .and_then(|s| s.name.clone())
        .unwrap_or_default();
    check_animation(&name, animation, nodes.len())?;
    let mut bin = BinaryChunk { bytes: blob };
    push_animation(&mut root, &mut bin, animation, nodes);
    root.buffers[0].byte_length = USize64::from(bin.bytes.len());
    glb_bytes(&root, bin)
}

/// Refuses an animation of `model` (with `joints` joints) whose key times do not increase,
/// or whose keys do not match its times or name a joint there is not.
fn check_animation(
    model: &str,
    animation: &GlbAnimation,
    joints: usize,
) -> Result<(), GlbExportError> {
    let increasing = animation.times.windows(2).all(|w| w[0] < w[1]);
    if animation.times.is_empty() || !increasing || joints == 0 {
        return Err(GlbExportError::AnimationTimes {
            model: model.into(),
            animation: animation.name.clone(),
        });
    }
    let rotations = animation.rotations.iter().map(|(j, k)| (*j, k.len()));
    let translations = animation.translations.iter().map(|(j, k)| (*j, k.len()));
    if let Some((joint, keys)) = rotations
        .chain(translations)
        .find(|&(j, n)| j >= joints || n != animation.times.len())
    {
        return Err(GlbExportError::AnimationKeys {
            model: model.into(),
            animation: animation.name.clone(),
            joint,
            keys,
            times: animation.times.len(),
        });
    }
    Ok(())
}

/// `root` and its binary chunk as a `.glb` file.
fn glb_bytes(root: &json::Root, bin: BinaryChunk) -> Result<Vec<u8>, GlbExportError> {
    let json_bytes =
        json::serialize::to_vec(root).map_err(|e| GlbExportError::Encode(e.to_string()))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            // `to_vec` computes the real length.
            length: 0,
        },
        json: json_bytes.into(),
        bin: Some(bin.bytes.into()),
    };
    glb.to_vec()
        .map_err(|e| GlbExportError::Encode(e.to_string()))
}

fn validate(model: &GlbModel) -> Result<(), GlbExportError> {
    let mesh = &model.mesh;
    let vertices = mesh.positions.len();
    let mut lengths = vec![("normals", mesh.normals.len()), ("UVs", mesh.uvs.len())];
    if let Some(skin) = &model.skin {
        lengths.push(("joint indices", skin.joint_indices.len()));
        lengths.push(("weights", skin.weights.len()));
        for (joint_index, joint) in skin.joints.iter().enumerate() {
            if let Some(parent) = joint.parent.filter(|&p| p >= joint_index) {
                return Err(GlbExportError::JointOrder {
                    model: model.name.clone(),
                    joint: joint_index,
                    parent,
                });
            }
        }
    }
    if let Some((attribute, other)) = lengths.into_iter().find(|&(_, n)| n != vertices) {
        return Err(GlbExportError::AttributeLength {
            mesh: mesh.name.clone(),
            attribute,
            positions: vertices,
            other,
        });
    }
    let joints = model.skin.as_ref().map_or(0, |skin| skin.joints.len());
    for animation in &model.animations {
        check_animation(&model.name, animation, joints)?;
    }
    if let Some(&index) = mesh.indices.iter().find(|&&i| i as usize >= vertices) {
        return Err(GlbExportError::IndexOutOfRange {
            mesh: mesh.name.clone(),
            index,
            vertices,
        });
    }
    Ok(())
}

/// Adds the joint nodes and the skin; returns the skin, the skeleton's root nodes and the
/// first joint's node (joint `j` is node `first + j`).
fn push_skin(
    root: &mut json::Root,
    bin: &mut BinaryChunk,
    skin: &GlbSkin,
) -> (Index<json::Skin>, Vec<Index<json::Node>>, u32) {
    // Nodes are pushed in joint order, so joint `j` is node `first + j`.
    let first = root.nodes.len() as u32;
    for (joint_index, joint) in skin.joints.iter().enumerate() {
        let children: Vec<Index<json::Node>> = skin
            .joints
            .iter()
            .enumerate()
            .filter(|(_, child)| child.parent == Some(joint_index))
            .map(|(child_index, _)| Index::new(first + child_index as u32))
            .collect();
        root.push(json::Node {
            name: Some(joint.name.clone()),
            translation: Some(joint.translation.to_array()),
            rotation: (joint.rotation != Quat::IDENTITY)
                .then(|| json::scene::UnitQuaternion(joint.rotation.to_array())),
            scale: (joint.scale != Vec3::ONE).then(|| joint.scale.to_array()),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }
    // Inverted as affine transforms, so that their last rows are exactly (0, 0, 0, 1), as
    // glTF requires (a general inverse leaves rounding there, which validators refuse).
    let inverse_binds: Vec<Mat4> = skin
        .global_rest_transforms()
        .iter()
        .map(|rest| Mat4::from(Affine3A::from_mat4(*rest).inverse()))
        .collect();
    let inverse_bind_matrices = bin.push_accessor(
        root,
        Array::floats(&inverse_binds, Type::Mat4, |m| m.to_cols_array()),
        None,
        None,
    );
    let joints: Vec<Index<json::Node>> = (0..skin.joints.len() as u32)
        .map(|j| Index::new(first + j))
        .collect();
    let roots: Vec<Index<json::Node>> = skin
        .joints
        .iter()
        .enumerate()
        .filter(|(_, joint)| joint.parent.is_none())
        .map(|(j, _)| Index::new(first + j as u32))
        .collect();
    let skin_index = root.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(inverse_bind_matrices),
        joints,
        name: Some("Armature".into()),
        skeleton: roots.first().copied(),
    });
    (skin_index, roots, first)
}

/// Adds `animation` to `root`, its joint `j` animating node `nodes[j]`: one key-time
/// accessor, and an output accessor, a linear sampler and a channel for each animated path.
fn push_animation(
    root: &mut json::Root,
    bin: &mut BinaryChunk,
    animation: &GlbAnimation,
    nodes: &[u32],
) {
    use json::animation::{Channel, Interpolation, Property, Sampler, Target as Animated};
    let (lo, hi) = (
        animation.times[0],
        animation.times[animation.times.len() - 1],
    );
    // Key times need their bounds (glTF 2.0 §5.1: an animation sampler's input).
    let input = bin.push_accessor(
        root,
        Array::floats(&animation.times, Type::Scalar, |&t| [t]),
        None,
        Some((vec![lo].into(), vec![hi].into())),
    );
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let paths = animation
        .rotations
        .iter()
        .map(|(j, keys)| {
            (
                *j,
                Property::Rotation,
                Array::floats(keys, Type::Vec4, |q| q.to_array()),
            )
        })
        .chain(animation.translations.iter().map(|(j, keys)| {
            (
                *j,
                Property::Translation,
                Array::floats(keys, Type::Vec3, |p| p.to_array()),
            )
        }));
    for (joint, property, keys) in paths.collect::<Vec<_>>() {
        let output = bin.push_accessor(root, keys, None, None);
        channels.push(Channel {
            sampler: Index::new(samplers.len() as u32),
            target: Animated {
                node: Index::new(nodes[joint]),
                path: Checked::Valid(property),
                extensions: None,
                extras: Default::default(),
            },
            extensions: None,
            extras: Default::default(),
        });
        samplers.push(Sampler {
            input,
            interpolation: Checked::Valid(Interpolation::Linear),
            output,
            extensions: None,
            extras: Default::default(),
        });
    }
    root.push(json::Animation {
        name: Some(animation.name.clone()),
        channels,
        samplers,
        extensions: None,
        extras: Default::default(),
    });
}

/// Embeds a PNG in the binary chunk as an image, with a texture that samples it smoothly
/// and clamps at its edges (the character's texture is padded, not tiled).
fn push_texture(root: &mut json::Root, bin: &mut BinaryChunk, png: &[u8]) -> Index<json::Texture> {
    let view = bin.push_view(root, png, None);
    let image = root.push(json::Image {
        buffer_view: Some(view),
        mime_type: Some(json::image::MimeType("image/png".into())),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    use json::texture::{MagFilter, MinFilter, WrappingMode};
    let sampler = root.push(json::texture::Sampler {
        mag_filter: Some(Checked::Valid(MagFilter::Linear)),
        min_filter: Some(Checked::Valid(MinFilter::LinearMipmapLinear)),
        wrap_s: Checked::Valid(WrappingMode::ClampToEdge),
        wrap_t: Checked::Valid(WrappingMode::ClampToEdge),
        name: None,
        extensions: None,
        extras: Default::default(),
    });
    root.push(json::Texture {
        sampler: Some(sampler),
        source: image,
        name: None,
        extensions: None,
        extras: Default::default(),
    })
}

fn material_json(material: &GlbMaterial, texture: Option<Index<json::Texture>>) -> json::Material {
    // KHR_materials_specular scales the dielectric F0 of 4%, which is Bevy's reflectance 0.5.
    let mut others = serde_json::Map::new();
    if let Some(reflectance) = material.reflectance {
        others.insert(
            SPECULAR_EXTENSION.into(),
            serde_json::json!({ "specularFactor": reflectance / 0.5 }),
        );
    }
    if material.unlit {
        others.insert(UNLIT_EXTENSION.into(), serde_json::json!({}));
    }
    let extensions = (!others.is_empty()).then(|| json::extensions::material::Material {
        others,
        ..Default::default()
    });
    json::Material {
        extensions,
        name: Some(material.name.clone()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(material.base_color),
            base_color_texture: texture.map(|index| json::texture::Info {
                index,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            metallic_factor: json::material::StrengthFactor(material.metallic),
            roughness_factor: json::material::StrengthFactor(material.roughness),
            ..Default::default()
        },
        ..Default::default()
    }
}

fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// One array of vertex, index or matrix data, as little-endian bytes.
struct Array {
    bytes: Vec<u8>,
    count: usize,
    component_type: ComponentType,
    type_: Type,
}

impl Array {
    /// The `N` floats that `components` gives for each item.
    fn floats<T, const N: usize>(
        items: &[T],
        type_: Type,
        components: impl Fn(&T) -> [f32; N],
    ) -> Self {
        Array {
            bytes: items
                .iter()
                .flat_map(|item| components(item).into_iter().flat_map(f32::to_le_bytes))
                .collect(),
            count: items.len(),
            component_type: ComponentType::F32,
            type_,
        }
    }

    fn joints(joints: &[[u16; 4]]) -> Self {
        Array {
            bytes: joints
                .iter()
                .flatten()
                .flat_map(|i| i.to_le_bytes())
                .collect(),
            count: joints.len(),
            component_type: ComponentType::U16,
            type_: Type::Vec4,
        }
    }

    fn indices(indices: &[u32]) -> Self {
        Array {
            bytes: indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
            count: indices.len(),
            component_type: ComponentType::U32,
            type_: Type::Scalar,
        }
    }
}

/// The GLB's one binary chunk, with a buffer view and an accessor for each array.
#[derive(Default)]
struct BinaryChunk {
    bytes: Vec<u8>,
}

impl BinaryChunk {
    /// Appends `bytes` as a buffer view, starting on a 4-byte boundary (glTF 2.0 §3.6.2.4:
    /// every accessor's data must).
    fn push_view(
        &mut self,
        root: &mut json::Root,
        bytes: &[u8],
        target: Option<Target>,
    ) -> Index<json::buffer::View> {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        let view = root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(self.bytes.len())),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: Default::default(),
        });
        self.bytes.extend_from_slice(bytes);
        view
    }

    fn push_accessor(
        &mut self,
        root: &mut json::Root,
        array: Array,
        target: Option<Target>,
        min_max: Option<(json::Value, json::Value)>,
    ) -> Index<json::Accessor> {
        let view = self.push_view(root, &array.bytes, target);
        let (min, max) = min_max.unzip();
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(array.count),
            component_type: Checked::Valid(GenericComponentType(array.component_type)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(array.type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Vec4;

    fn triangle() -> GlbModel {
        GlbModel {
            name: "Triangle".into(),
            mesh: GlbMesh {
                name: "Tri".into(),
                positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
                normals: vec![Vec3::Z; 3],
                uvs: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
                indices: vec![0, 1, 2],
            },
            material: GlbMaterial {
                name: "Plain".into(),
                base_color: [1.0, 0.5, 0.25, 1.0],
                metallic: 0.0,
                roughness: 0.5,
                base_color_texture: None,
                reflectance: None,
                unlit: false,
            },
            skin: Some(GlbSkin {
                joints: vec![
                    GlbJoint {
                        name: "Root".into(),
                        parent: None,
                        translation: Vec3::new(0.0, 1.0, 0.0),
                        rotation: Quat::IDENTITY,
                        scale: Vec3::ONE,
                    },
                    GlbJoint {
                        name: "Tip".into(),
                        parent: Some(0),
                        translation: Vec3::new(0.5, 0.0, 0.0),
                        rotation: Quat::from_rotation_z(0.3),
                        scale: Vec3::ONE,
                    },
                ],
                joint_indices: vec![[0, 0, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0]],
                weights: vec![
                    [1.0, 0.0, 0.0, 0.0],
                    [0.5, 0.5, 0.0, 0.0],
                    [1.0, 0.0, 0.0, 0.0],
                ],
            }),
            animations: Vec::new(),
        }
    }

    /// glTF asks an inverse bind matrix's last row to be (0, 0, 0, 1) exactly; a general
    /// inverse of rest poses turned every way (as a four-legged template's, turned side-on)
    /// leaves 1 ± 1e-7 there.
    #[test]
    fn inverse_binds_are_exactly_affine() {
        let mut model = triangle();
        let skin = model.skin.as_mut().unwrap();
        // A chain of joints turned every way, as a turned template's are.
        skin.joints = (0..64usize)
            .map(|k| GlbJoint {
                name: format!("Joint{k}"),
                parent: k.checked_sub(1),
                translation: Vec3::new(0.13, -0.27, 0.43) * (k % 5) as f32,
                rotation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_2)
                    * Quat::from_rotation_x(0.7 * k as f32),
                scale: Vec3::ONE,
            })
            .collect();
        let bytes = write_glb(&model).unwrap();
        let (document, buffers, _) = gltf::import_slice(&bytes).unwrap();
        let skin = document.skins().next().unwrap();
        let reader = skin.reader(|b| Some(&buffers[b.index()]));
        for inverse_bind in reader.read_inverse_bind_matrices().unwrap() {
            assert_eq!(Mat4::from_cols_array_2d(&inverse_bind).row(3), Vec4::W);
        }
    }

    #[test]
    fn written_model_reads_back() {
        let bytes = write_glb(&triangle()).unwrap();
        let (document, buffers, _) = gltf::import_slice(&bytes).unwrap();
        let skin = document.skins().next().unwrap();
        let names: Vec<_> = skin
            .joints()
            .map(|j| j.name().unwrap().to_string())
            .collect();
        assert_eq!(names, ["Root", "Tip"]);
        let reader = skin.reader(|b| Some(&buffers[b.index()]));
        let inverse_binds: Vec<Mat4> = reader
            .read_inverse_bind_matrices()
            .unwrap()
            .map(|m| Mat4::from_cols_array_2d(&m))
            .collect();
        // The inverse bind matrix undoes the joint's rest transform.
        let tip_rest = Mat4::from_translation(Vec3::Y)
            * Mat4::from_rotation_translation(Quat::from_rotation_z(0.3), Vec3::new(0.5, 0.0, 0.0));
        assert!((inverse_binds[1] * tip_rest).abs_diff_eq(Mat4::IDENTITY, 1e-5));
        for inverse_bind in &inverse_binds {
            assert_eq!(inverse_bind.row(3), Vec4::W);
        }
        let primitive = document
            .meshes()
            .next()
            .unwrap()
            .primitives()
            .next()
            .unwrap();
        let reader = primitive.reader(|b| Some(&buffers[b.index()]));
        let weights: Vec<[f32; 4]> = reader.read_weights(0).unwrap().into_f32().collect();
        assert_eq!(weights[1], [0.5, 0.5, 0.0, 0.0]);
        assert_eq!(write_glb(&triangle()).unwrap(), bytes, "deterministic");
    }

    #[test]
    fn mismatched_attributes_are_refused_with_the_reason() {
        let mut model = triangle();
        model.mesh.uvs.pop();
        let error = write_glb(&model).unwrap_err();
        assert!(matches!(
            error,
            GlbExportError::AttributeLength {
                attribute: "UVs",
                ..
            }
        ));
        assert!(
            error.to_string().contains("3 positions but 2 UVs"),
            "{error}"
        );

        let mut model = triangle();
        model.mesh.indices[2] = 7;
        assert!(matches!(
            write_glb(&model),
            Err(GlbExportError::IndexOutOfRange { index: 7, .. })
        ));

        let mut model = triangle();
        model.skin.as_mut().unwrap().joints[0].parent = Some(1);
        assert!(matches!(
            write_glb(&model),
            Err(GlbExportError::JointOrder { joint: 0, .. })
        ));
    }
}
