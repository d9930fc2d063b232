//! Template characters: a triangle mesh, its skeleton and skin weights, read from glTF with
//! the `gltf` crate.
//!
//! A template is taken as it stands in its scene's rest pose: each vertex is skinned once with
//! the joints' rest transforms (so a hierarchy above the skin, such as the Khronos models'
//! `Z_UP` node, is applied), then the whole model is brought to Y-up metres. Coincident
//! vertices are welded, and pieces that only touch (a mannequin made of separate closed parts)
//! are tied together by bridge edges, so that the fit deforms the model as one surface.

use bevy::math::{Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};
use serde::{Deserialize, Serialize};
// Bevy's hash map (foldhash): the weld and the bridges look up a cell for every vertex, many
// times over, where the standard SipHash took a third of loading a template.
use bevy::platform::collections::HashMap;
use std::path::Path;
use thiserror::Error;

/// The most joints a Bevy skin can have.
pub const MAX_JOINTS: usize = 256;

/// A triangle mesh with welded vertices.
#[derive(Clone, Debug, Default)]
pub struct TriMesh {
    pub positions: Vec<Vec3>,
    /// Counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Extra edges tying together pieces of the mesh that touch without sharing vertices.
    pub bridges: Vec<[u32; 2]>,
}

impl TriMesh {
    /// The least and greatest corners of the vertices' bounding box.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        bounds(&self.positions)
    }

    /// Smooth unit normals: each vertex's triangles' normals weighted by their areas.
    pub fn vertex_normals(&self) -> Vec<Vec3> {
        let mut normals = vec![Vec3::ZERO; self.positions.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|v| self.positions[v as usize]);
            // Twice the area, along the normal: larger triangles weigh more.
            let n = (b - a).cross(c - a);
            for &v in t {
                normals[v as usize] += n;
            }
        }
        normals
            .into_iter()
            .map(|n| n.normalize_or(Vec3::Y))
            .collect()
    }
}

/// One joint of a template's skeleton.
#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    /// The nearest ancestor that is also a joint of the skin.
    pub parent: Option<usize>,
    /// Rest transform in model space (Y-up metres), the inverse of its new bind matrix.
    pub rest: Mat4,
}

/// A skeleton: joints in the skin's order.
#[derive(Clone, Debug, Default)]
pub struct Skeleton {
    pub joints: Vec<Joint>,
}

impl Skeleton {
    /// The rest position of each joint in model space.
    pub fn rest_positions(&self) -> Vec<Vec3> {
        self.joints
            .iter()
            .map(|j| j.rest.w_axis.truncate())
            .collect()
    }

    /// How many ancestors joint `j` has (the root has none).
    pub fn depth(&self, mut j: usize) -> usize {
        let mut depth = 0;
        while let Some(p) = self.joints[j].parent {
            j = p;
            depth += 1;
        }
        depth
    }

    /// Index of the joint called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}

/// Up to four joint influences per vertex, weights summing to one.
#[derive(Clone, Debug, Default)]
pub struct SkinWeights {
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<[f32; 4]>,
}

impl SkinWeights {
    /// The joint each vertex is weighted to most.
    pub fn dominant_joints(&self) -> impl Iterator<Item = u16> + '_ {
        self.joints
            .iter()
            .zip(&self.weights)
            .map(|(joints, weights)| {
                let most = (0..4)
                    .max_by(|&a, &b| weights[a].total_cmp(&weights[b]))
                    .expect("four influences");
                joints[most]
            })
    }
}

/// A template model: a rigged character, or a rigid object (no skeleton).
#[derive(Clone, Debug)]
pub struct TemplateModel {
    pub mesh: TriMesh,
    /// `None` for a rigid template.
    pub skeleton: Option<Skeleton>,
    /// One entry per mesh vertex; `None` for a rigid template.
    pub skin: Option<SkinWeights>,
}

/// Which way is up in the file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum UpAxis {
    /// Y up, as glTF specifies (a Z-up model under a rotating root node, as the Khronos
    /// samples are, is Y-up once its hierarchy is applied).
    #[default]
    Y,
    /// Z up: for files exported without the conversion to glTF's convention.
    Z,
}

/// The file's unit of length.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Units {
    /// Metres, unless the model is taller than [`CENTIMETRE_GUESS`] units: then centimetres.
    #[default]
    Auto,
    Metres,
    Centimetres,
}

/// A model taller than this many units is taken to be in centimetres.
pub const CENTIMETRE_GUESS: f32 = 20.0;

/// How to read a template (also the settings of the plugin's template assets).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TemplateOptions {
    /// Which skin to use, by name, where the file has several.
    pub skin: Option<String>,
    pub up: UpAxis,
    pub units: Units,
    /// The most vertices the template's meshes may have together, [`MAX_TEMPLATE_VERTICES`]
    /// unless raised.
    #[serde(default = "max_template_vertices")]
    pub max_vertices: usize,
}

impl Default for TemplateOptions {
    fn default() -> Self {
        TemplateOptions {
            skin: None,
            up: UpAxis::default(),
            units: Units::default(),
            max_vertices: MAX_TEMPLATE_VERTICES,
        }
    }
}

/// The most vertices a template may have by default: ten times a detailed game
/// character's. The skin fit's time grows with them (its factorisation faster than their
/// number), and a drawing's outline needs far fewer.
pub const MAX_TEMPLATE_VERTICES: usize = 500_000;

fn max_template_vertices() -> usize {
    MAX_TEMPLATE_VERTICES
}

/// What was wrong with a template file.
#[derive(Debug, Error)]
pub enum TemplateError {
    #[error("{path}: could not read it as glTF: {source}")]
    Gltf { path: String, source: gltf::Error },
    #[error("{path}: could not read it: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "{path}: the file is {size} bytes, more than a template may be ({MAX_TEMPLATE_BYTES}); a character's model takes a few megabytes: simplify its mesh or drop what the template does not need (animations, morph targets, other models)"
    )]
    TooLarge { path: String, size: u64 },
    #[error(
        "{path}: its meshes have {count} vertices or more, over the {max} a template may have; decimate the model in your modelling tool, or raise TemplateOptions::max_vertices"
    )]
    TooManyVertices {
        path: String,
        count: usize,
        max: usize,
    },
    #[error("{path}: has no triangle mesh; a template needs at least one mesh of triangles")]
    NoMesh { path: String },
    #[error(
        "{path}: has {count} skins ({names}) and none was chosen; name one in TemplateOptions::skin"
    )]
    SeveralSkins {
        path: String,
        count: usize,
        names: String,
    },
    #[error("{path}: has no skin named '{name}'; its skins are {names}")]
    NoSuchSkin {
        path: String,
        name: String,
        names: String,
    },
    #[error(
        "{path}: skin '{skin}' has {count} joints, but Bevy skins at most {MAX_JOINTS}; remove unused bones in your modelling tool"
    )]
    TooManyJoints {
        path: String,
        skin: String,
        count: usize,
    },
    #[error("{path}: mesh '{mesh}' is skinned but lacks {attribute}; export it with skin weights")]
    MissingSkinAttribute {
        path: String,
        mesh: String,
        attribute: &'static str,
    },
    #[error(
        "{path}: vertex {vertex} of mesh '{mesh}' has skin weights summing to {sum}, not 1; normalise the weights in your modelling tool"
    )]
    WeightsDoNotSumToOne {
        path: String,
        mesh: String,
        vertex: usize,
        sum: f32,
    },
    #[error(
        "{path}: buffer {buffer} is at '{uri}', not a file in the file's folder or below it; keep a .gltf's buffers beside it (or in a folder below it), or pack them into a .glb"
    )]
    BufferOutsideFolder {
        path: String,
        buffer: usize,
        uri: String,
    },
    #[error(
        "{path}: buffer {buffer} is in a file of its own, which a template read from bytes (an asset, a .glb) cannot reach; pack the buffers into the .glb"
    )]
    ExternalBuffer { path: String, buffer: usize },
    #[error(
        "{path}: the mesh is in {pieces} separate pieces, more than the {MAX_TEMPLATE_PIECES} a template may have (each is tied to its nearest neighbour); merge them, or delete loose vertices and parts, in your modelling tool"
    )]
    TooManyPieces { path: String, pieces: usize },
    #[error(
        "{path}: it has {count} nodes, more than the {MAX_TEMPLATE_NODES} a template may have; drop what the template does not need in your modelling tool"
    )]
    TooManyNodes { path: String, count: usize },
    #[error(
        "{path}: node {node} {fault}; a glTF file's nodes must form trees (each node has one parent at most and is not its own ancestor): fix its hierarchy in your modelling tool"
    )]
    NodeGraph {
        path: String,
        node: usize,
        fault: &'static str,
    },
    #[error(
        "{path}: {what} is at {at}, not a finite position within {MAX_COORDINATE} units of the origin (its node's and its skin's transforms applied); fix the model in your modelling tool"
    )]
    OutOfRange {
        path: String,
        what: String,
        at: String,
    },
    #[error(
        "{path}: accessor {accessor} ({what}) {fault}; the file is broken: export it again from your modelling tool"
    )]
    Accessor {
        path: String,
        accessor: usize,
        what: &'static str,
        fault: String,
    },
    #[error("{path}: mesh '{mesh}' refers to joint {joint}, but its skin has only {count}")]
    JointOutOfRange {
        path: String,
        mesh: String,
        joint: u16,
        count: usize,
    },
}

/// The largest template file read: 256 MiB, fifty times a detailed game character's.
pub const MAX_TEMPLATE_BYTES: u64 = 256 << 20;

/// The most nodes a template may have: a scene of a few characters has hundreds. Each
/// joint's ancestors are walked for its rest pose, so a chain of a million nodes would take
/// long.
pub const MAX_TEMPLATE_NODES: usize = 65_536;

/// The most separate pieces a template's mesh may have: a character has dozens (eyes, teeth,
/// clothes). Each is tied to its nearest neighbour one at a time, so a cloud of loose
/// vertices would keep the reader busy for good.
pub const MAX_TEMPLATE_PIECES: usize = 500;

/// The most triangle corners a template may have for each vertex it may have: a closed
/// mesh has six, a mesh whose corners are not shared three.
pub const MAX_INDICES_PER_VERTEX: usize = 12;

/// The farthest a template's vertex or joint may be from the origin, in the file's units:
/// a kilometre in millimetres. Beyond it (or not a number at all) the file is broken, and
/// the sizes the fit derives from it would overflow.
pub const MAX_COORDINATE: f32 = 1e6;

/// Whether `p` is a position a template may have.
fn in_range(p: Vec3) -> bool {
    p.is_finite() && p.abs().max_element() <= MAX_COORDINATE
}

/// Weights may be off by this much before they are an error; within it they are normalised.
const WEIGHT_SUM_TOLERANCE: f32 = 0.01;

/// Reads a template from a `.glb` or `.gltf` file (with its buffers beside it).
pub fn load_template(
    path: &Path,
    options: &TemplateOptions,
) -> Result<TemplateModel, TemplateError> {
    let shown = path.display().to_string();
    let io = |source| TemplateError::Io {
        path: shown.clone(),
        source,
    };
    let size = std::fs::metadata(path).map_err(io)?.len();
    if size > MAX_TEMPLATE_BYTES {
        return Err(TemplateError::TooLarge { path: shown, size });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    let gltf = parse_gltf(&bytes).map_err(|source| TemplateError::Gltf {
        path: shown.clone(),
        source,
    })?;
    check_buffer_files(
        &shown,
        &gltf.document,
        path.parent().unwrap_or(Path::new(".")),
    )?;
    let buffers = gltf::import_buffers(&gltf.document, path.parent(), gltf.blob.clone()).map_err(
        |source| TemplateError::Gltf {
            path: shown.clone(),
            source,
        },
    )?;
    read_template(&shown, &gltf.document, &buffers, options)
}

/// Parses glTF `bytes` (a `.glb`, or a `.gltf`'s JSON) and validates it. What gltf-json 1.4's
/// validation indexes without checking (a primitive's `POSITION` accessor, which it panics
/// on where there is no such accessor) is checked first.
pub(crate) fn parse_gltf(bytes: &[u8]) -> Result<gltf::Gltf, gltf::Error> {
    use gltf::json::{Path as JsonPath, mesh::Semantic, validation};
    // A `.glb` whose header claims less than the header itself: gltf subtracts the header's
    // size from that length unchecked.
    if let Some(length) = bytes.strip_prefix(b"glTF").and_then(|rest| rest.get(4..8)) {
        let length = u32::from_le_bytes(length.try_into().expect("four bytes"));
        if length < 12 {
            return Err(gltf::Error::Binary(gltf::binary::Error::Length {
                length,
                length_read: bytes.len(),
            }));
        }
    }
    let gltf::Gltf { document, blob } = gltf::Gltf::from_slice_without_validation(bytes)?;
    let json = document.into_json();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = validation::Checked::Valid(Semantic::Positions);
            if let Some(accessor) = primitive.attributes.get(&position)
                && accessor.value() >= json.accessors.len()
            {
                let at = JsonPath::new()
                    .field("meshes")
                    .index(m)
                    .field("primitives")
                    .index(p)
                    .field("attributes")
                    .key("POSITION");
                return Err(gltf::Error::Validation(vec![(
                    at,
                    validation::Error::IndexOutOfBounds,
                )]));
            }
        }
    }
    Ok(gltf::Gltf {
        document: gltf::Document::from_json(json)?,
        blob,
    })
}

/// Checks the files a `.gltf` in `folder` names for its buffers before any is read: each
/// must be a regular file in the folder or below it (by its name — not an absolute path,
/// another scheme or a way up, however percent-encoded — and by where it really is, links
/// followed), and together they must be within [`MAX_TEMPLATE_BYTES`].
fn check_buffer_files(
    path: &str,
    document: &gltf::Document,
    folder: &Path,
) -> Result<(), TemplateError> {
    let inside = folder.canonicalize().ok();
    let mut total = 0u64;
    for (buffer, uri) in buffer_files(document) {
        let outside = || TemplateError::BufferOutsideFolder {
            path: path.into(),
            buffer: buffer.index(),
            uri: uri.into(),
        };
        // Decoded as gltf will decode it, where gltf would not panic doing so (it unwraps
        // the decoding, which fails on escapes that are not UTF-8).
        let name = urlencoding::decode(uri).map_err(|_| outside())?;
        let leaves = name.starts_with(['/', '\\'])
            || name.contains(':')
            || name.split(['/', '\\']).any(|part| part == "..");
        if leaves {
            return Err(outside());
        }
        // A file that is not there is gltf's to report, by name.
        let Ok(real) = folder.join(name.as_ref()).canonicalize() else {
            continue;
        };
        let metadata = std::fs::metadata(&real).ok();
        if inside
            .as_ref()
            .is_none_or(|inside| !real.starts_with(inside))
            || metadata.as_ref().is_none_or(|m| !m.is_file())
        {
            return Err(outside());
        }
        total += metadata.map_or(0, |m| m.len());
        if total > MAX_TEMPLATE_BYTES {
            return Err(TemplateError::TooLarge {
                path: path.into(),
                size: total,
            });
        }
    }
    Ok(())
}

/// The buffers a document keeps in files of their own (not in the `.glb`, not in a data
/// URI), each with its URI.
fn buffer_files(document: &gltf::Document) -> impl Iterator<Item = (gltf::Buffer<'_>, &str)> {
    document
        .buffers()
        .filter_map(|buffer| match buffer.source() {
            gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => Some((buffer, uri)),
            _ => None,
        })
}

/// Reads a template from the bytes of a `.glb` (or a self-contained `.gltf`); `name` is how
/// errors refer to it.
pub fn template_from_slice(
    name: &str,
    bytes: &[u8],
    options: &TemplateOptions,
) -> Result<TemplateModel, TemplateError> {
    if bytes.len() as u64 > MAX_TEMPLATE_BYTES {
        return Err(TemplateError::TooLarge {
            path: name.into(),
            size: bytes.len() as u64,
        });
    }
    let gltf = parse_gltf(bytes).map_err(|source| TemplateError::Gltf {
        path: name.into(),
        source,
    })?;
    // Bytes have no folder: a buffer in a file of its own cannot be read from them.
    if let Some((buffer, _)) = buffer_files(&gltf.document).next() {
        return Err(TemplateError::ExternalBuffer {
            path: name.into(),
            buffer: buffer.index(),
        });
    }
    let buffers =
        gltf::import_buffers(&gltf.document, None, gltf.blob.clone()).map_err(|source| {
            TemplateError::Gltf {
                path: name.into(),
                source,
            }
        })?;
    read_template(name, &gltf.document, &buffers, options)
}

/// A mesh-carrying node found in the scene, with its world transform.
struct MeshInstance<'a> {
    node: gltf::Node<'a>,
    world: Mat4,
}

fn read_template(
    path: &str,
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    options: &TemplateOptions,
) -> Result<TemplateModel, TemplateError> {
    let nodes = document.nodes().count();
    if nodes > MAX_TEMPLATE_NODES {
        return Err(TemplateError::TooManyNodes {
            path: path.into(),
            count: nodes,
        });
    }
    let world = world_transforms(path, document)?;
    let skin = choose_skin(path, document, options)?;
    let instances: Vec<MeshInstance> = document
        .nodes()
        .filter(|n| n.mesh().is_some())
        .filter(|n| match &skin {
            Some(skin) => n.skin().is_some_and(|s| s.index() == skin.index()),
            None => true,
        })
        .map(|node| MeshInstance {
            world: world[node.index()],
            node,
        })
        .collect();

    let skeleton = skin
        .as_ref()
        .map(|skin| read_skeleton(document, skin, &world));
    if let Some(joint) = skeleton
        .iter()
        .flat_map(|s| &s.joints)
        .find(|j| !j.rest.is_finite() || !in_range(j.rest.w_axis.truncate()))
    {
        return Err(TemplateError::OutOfRange {
            path: path.into(),
            what: format!("joint '{}'", joint.name),
            at: format!("{}", joint.rest.w_axis.truncate()),
        });
    }
    if let Some(skin) = &skin
        && let Some(accessor) = skin.inverse_bind_matrices()
    {
        check_accessor(
            path,
            &accessor,
            &INVERSE_BINDS,
            skin.joints().count(),
            buffers,
        )?;
    }
    let mut corners = 0usize;
    let skinning: Option<Vec<Mat4>> = skin.as_ref().map(|skin| {
        let inverse_binds: Vec<Mat4> = skin
            .reader(|b| Some(&buffers[b.index()]))
            .read_inverse_bind_matrices()
            .map(|m| m.map(|m| Mat4::from_cols_array_2d(&m)).collect())
            .unwrap_or_else(|| vec![Mat4::IDENTITY; skin.joints().count()]);
        skin.joints()
            .zip(inverse_binds)
            .map(|(joint, inverse_bind)| world[joint.index()] * inverse_bind)
            .collect()
    });

    let mut soup = TriangleSoup::default();
    for instance in &instances {
        let mesh = instance.node.mesh().expect("filtered to mesh nodes");
        let mesh_name = mesh.name().unwrap_or("unnamed").to_string();
        for primitive in mesh.primitives().filter(|p| p.mode() == Mode::Triangles) {
            let vertices = primitive.get(&Semantic::Positions).map_or(0, |a| a.count());
            let count = soup.positions.len().saturating_add(vertices);
            if count > options.max_vertices {
                return Err(TemplateError::TooManyVertices {
                    path: path.into(),
                    count,
                    max: options.max_vertices,
                });
            }
            let attributes = [
                Some((Semantic::Positions, &POSITIONS)),
                skinning.as_ref().map(|_| (Semantic::Joints(0), &JOINTS)),
                skinning.as_ref().map(|_| (Semantic::Weights(0), &WEIGHTS)),
            ];
            for (semantic, kind) in attributes.into_iter().flatten() {
                if let Some(accessor) = primitive.get(&semantic) {
                    check_accessor(path, &accessor, kind, vertices, buffers)?;
                }
            }
            // The corners of every primitive together: one index accessor may serve many.
            if let Some(accessor) = primitive.indices() {
                let allowed = MAX_INDICES_PER_VERTEX.saturating_mul(options.max_vertices);
                check_accessor(
                    path,
                    &accessor,
                    &INDICES,
                    allowed - corners.min(allowed),
                    buffers,
                )?;
                corners += accessor.count();
            }
            let reader = primitive.reader(|b| Some(&buffers[b.index()]));
            let Some(positions) = reader.read_positions() else {
                continue;
            };
            let positions: Vec<Vec3> = positions.map(Vec3::from).collect();
            let first = soup.positions.len() as u32;
            match &skinning {
                Some(joint_matrices) => {
                    let influences = read_influences(
                        path,
                        &mesh_name,
                        &reader,
                        positions.len(),
                        joint_matrices.len(),
                    )?;
                    for (p, (joints, weights)) in positions.iter().zip(influences) {
                        let skinned: Mat4 = joints
                            .iter()
                            .zip(weights)
                            .filter(|(_, w)| *w > 0.0)
                            .map(|(&j, w)| joint_matrices[j as usize] * w)
                            .fold(Mat4::ZERO, |a, b| a + b);
                        soup.positions.push(skinned.transform_point3(*p));
                        soup.joints.push(joints);
                        soup.weights.push(weights);
                    }
                }
                None => soup.positions.extend(
                    positions
                        .iter()
                        .map(|p| instance.world.transform_point3(*p)),
                ),
            }
            if let Some(&p) = soup.positions[first as usize..]
                .iter()
                .find(|&&p| !in_range(p))
            {
                return Err(TemplateError::OutOfRange {
                    path: path.into(),
                    what: format!("a vertex of mesh '{mesh_name}'"),
                    at: format!("{p}"),
                });
            }
            let count = positions.len() as u32;
            let indices: Vec<u32> = match reader.read_indices() {
                Some(indices) => indices.into_u32().collect(),
                None => (0..count).collect(),
            };
            // A mirrored instance flips the winding; restore counter-clockwise.
            let flip = skinning.is_none() && instance.world.determinant() < 0.0;
            for t in indices.chunks_exact(3) {
                if t.iter().any(|&i| i >= count) {
                    continue;
                }
                let tri = [first + t[0], first + t[1], first + t[2]];
                soup.triangles
                    .push(if flip { [tri[0], tri[2], tri[1]] } else { tri });
            }
        }
    }
    if soup.triangles.is_empty() {
        return Err(TemplateError::NoMesh { path: path.into() });
    }

    let normalise = normalisation(&soup.positions, options);
    for p in &mut soup.positions {
        *p = normalise.transform_point3(*p);
    }
    let skeleton = skeleton.map(|mut skeleton| {
        for joint in &mut skeleton.joints {
            joint.rest = normalise * joint.rest;
        }
        skeleton
    });
    let (mesh, welded_from) = soup.weld().map_err(|pieces| TemplateError::TooManyPieces {
        path: path.into(),
        pieces,
    })?;
    let skin = skeleton.as_ref().map(|_| SkinWeights {
        joints: welded_from.iter().map(|&i| soup.joints[i]).collect(),
        weights: welded_from.iter().map(|&i| soup.weights[i]).collect(),
    });
    Ok(TemplateModel {
        mesh,
        skeleton,
        skin,
    })
}

/// What an attribute's accessor may hold: its name, and the element types glTF 2.0 allows
/// it (§3.7.2.1's table; §3.7.3 for skins).
struct AccessorKind {
    what: &'static str,
    types: &'static [(Dimensions, DataType)],
}

const POSITIONS: AccessorKind = AccessorKind {
    what: "POSITION",
    types: &[(Dimensions::Vec3, DataType::F32)],
};
const JOINTS: AccessorKind = AccessorKind {
    what: "JOINTS_0",
    types: &[
        (Dimensions::Vec4, DataType::U8),
        (Dimensions::Vec4, DataType::U16),
    ],
};
const WEIGHTS: AccessorKind = AccessorKind {
    what: "WEIGHTS_0",
    types: &[
        (Dimensions::Vec4, DataType::F32),
        (Dimensions::Vec4, DataType::U8),
        (Dimensions::Vec4, DataType::U16),
    ],
};
const INDICES: AccessorKind = AccessorKind {
    what: "indices",
    types: &[
        (Dimensions::Scalar, DataType::U8),
        (Dimensions::Scalar, DataType::U16),
        (Dimensions::Scalar, DataType::U32),
    ],
};
const INVERSE_BINDS: AccessorKind = AccessorKind {
    what: "inverseBindMatrices",
    types: &[(Dimensions::Mat4, DataType::F32)],
};

/// Checks that `accessor` holds what its attribute allows, no more than `max_count` of it,
/// and that its data (and its sparse substitutes') lie inside their buffer. gltf 1.4's
/// reader takes all three for granted — it panics on joints, weights or indices of another
/// type (and misreads positions), allocates for any count, and its offsets overflow or
/// slice past the data — and its validation checks none.
fn check_accessor(
    path: &str,
    accessor: &gltf::Accessor,
    kind: &AccessorKind,
    max_count: usize,
    buffers: &[gltf::buffer::Data],
) -> Result<(), TemplateError> {
    let fault = |fault: String| TemplateError::Accessor {
        path: path.into(),
        accessor: accessor.index(),
        what: kind.what,
        fault,
    };
    // gltf's reader allocates for the count before it reads (a sparse accessor without a
    // view has no data to bound it by).
    if accessor.count() > max_count {
        return Err(fault(format!(
            "holds {} elements, more than the {max_count} it may here",
            accessor.count()
        )));
    }
    let element_type = (accessor.dimensions(), accessor.data_type());
    if !kind.types.contains(&element_type) {
        return Err(fault(format!(
            "holds {:?} of {:?}, which {} cannot",
            element_type.0, element_type.1, kind.what
        )));
    }
    let element = accessor.size();
    let spans = [
        accessor
            .view()
            .map(|view| (view, accessor.offset(), accessor.count(), element)),
        accessor.sparse().map(|sparse| {
            let indices = sparse.indices();
            (
                indices.view(),
                indices.offset(),
                sparse.count(),
                indices.index_type().size(),
            )
        }),
        accessor.sparse().map(|sparse| {
            let values = sparse.values();
            (values.view(), values.offset(), sparse.count(), element)
        }),
    ];
    for (view, offset, count, element) in spans.into_iter().flatten() {
        // glTF asks for one element at least (§5.1.5, §5.2.1); the reader subtracts one.
        if count == 0 {
            return Err(fault("holds no elements".into()));
        }
        let stride = view.stride().unwrap_or(element);
        let buffer = buffers.get(view.buffer().index()).map_or(0, |b| b.len());
        let view_end = view.offset().checked_add(view.length());
        let data_end = stride
            .checked_mul(count - 1)
            .and_then(|s| s.checked_add(offset))
            .and_then(|s| s.checked_add(element));
        if stride < element {
            return Err(fault(format!(
                "has a stride of {stride} bytes, less than its {element}-byte elements"
            )));
        }
        if view_end.is_none_or(|end| end > buffer) || data_end.is_none_or(|end| end > view.length())
        {
            return Err(fault(format!(
                "reads {count} elements past the end of buffer view {} (or of its buffer)",
                view.index()
            )));
        }
    }
    Ok(())
}

/// Every node's transform in the scene's world space, parents applied.
/// Every node's world transform. The nodes must form trees, as glTF asks: a node with two
/// parents, or one that is its own ancestor, is refused (walking such a graph never ends),
/// naming the file `path` and the node.
pub(crate) fn world_transforms(
    path: &str,
    document: &gltf::Document,
) -> Result<Vec<Mat4>, TemplateError> {
    let count = document.nodes().count();
    let mut parent: Vec<Option<usize>> = vec![None; count];
    for node in document.nodes() {
        for child in node.children() {
            if parent[child.index()].replace(node.index()).is_some() {
                return Err(TemplateError::NodeGraph {
                    path: path.into(),
                    node: child.index(),
                    fault: "has two parents",
                });
            }
        }
    }
    let mut world: Vec<Option<Mat4>> = vec![None; count];
    // Down each tree from its root, parents before their children (no recursion: a deep
    // chain of nodes does not overflow the stack).
    let mut pending: Vec<(gltf::Node, Mat4)> = document
        .nodes()
        .filter(|n| parent[n.index()].is_none())
        .map(|n| (n, Mat4::IDENTITY))
        .collect();
    while let Some((node, above)) = pending.pop() {
        let global = above * Mat4::from_cols_array_2d(&node.transform().matrix());
        world[node.index()] = Some(global);
        pending.extend(node.children().map(|child| (child, global)));
    }
    // With one parent each, the nodes no root reaches are those on a loop.
    world
        .into_iter()
        .enumerate()
        .map(|(node, global)| {
            global.ok_or_else(|| TemplateError::NodeGraph {
                path: path.into(),
                node,
                fault: "is its own ancestor",
            })
        })
        .collect()
}

pub(crate) fn choose_skin<'a>(
    path: &str,
    document: &'a gltf::Document,
    options: &TemplateOptions,
) -> Result<Option<gltf::Skin<'a>>, TemplateError> {
    let skins: Vec<gltf::Skin> = document.skins().collect();
    let names = || {
        skins
            .iter()
            .map(|s| format!("'{}'", s.name().unwrap_or("unnamed")))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let skin = match (&options.skin, skins.len()) {
        (Some(name), _) => Some(
            skins
                .iter()
                .find(|s| s.name() == Some(name.as_str()))
                .cloned()
                .ok_or_else(|| TemplateError::NoSuchSkin {
                    path: path.into(),
                    name: name.clone(),
                    names: names(),
                })?,
        ),
        (None, 0) => None,
        (None, 1) => Some(skins[0].clone()),
        (None, count) => {
            return Err(TemplateError::SeveralSkins {
                path: path.into(),
                count,
                names: names(),
            });
        }
    };
    if let Some(skin) = &skin {
        let count = skin.joints().count();
        if count > MAX_JOINTS {
            return Err(TemplateError::TooManyJoints {
                path: path.into(),
                skin: skin.name().unwrap_or("unnamed").into(),
                count,
            });
        }
    }
    Ok(skin)
}

fn read_skeleton(document: &gltf::Document, skin: &gltf::Skin, world: &[Mat4]) -> Skeleton {
    let mut parent_of = vec![None; world.len()];
    for node in document.nodes() {
        for child in node.children() {
            parent_of[child.index()] = Some(node.index());
        }
    }
    let joint_of_node: HashMap<usize, usize> = skin
        .joints()
        .enumerate()
        .map(|(j, n)| (n.index(), j))
        .collect();
    let joints = skin
        .joints()
        .map(|node| {
            // The nearest ancestor that is a joint: nodes between joints are skipped.
            let mut up = parent_of[node.index()];
            let parent = loop {
                match up {
                    None => break None,
                    Some(n) => match joint_of_node.get(&n) {
                        Some(&joint) => break Some(joint),
                        None => up = parent_of[n],
                    },
                }
            };
            Joint {
                name: node
                    .name()
                    .map(str::to_string)
                    .unwrap_or_else(|| format!("joint{}", node.index())),
                parent,
                rest: world[node.index()],
            }
        })
        .collect();
    Skeleton { joints }
}

/// One vertex's joints and their weights.
type Influences = ([u16; 4], [f32; 4]);

/// Each vertex's joints and weights, checked and normalised.
fn read_influences<'a, 's, F>(
    path: &str,
    mesh: &str,
    reader: &gltf::mesh::Reader<'a, 's, F>,
    vertices: usize,
    joint_count: usize,
) -> Result<Vec<Influences>, TemplateError>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let missing = |attribute| TemplateError::MissingSkinAttribute {
        path: path.into(),
        mesh: mesh.into(),
        attribute,
    };
    let joints: Vec<[u16; 4]> = reader
        .read_joints(0)
        .ok_or_else(|| missing("JOINTS_0"))?
        .into_u16()
        .collect();
    let weights: Vec<[f32; 4]> = reader
        .read_weights(0)
        .ok_or_else(|| missing("WEIGHTS_0"))?
        .into_f32()
        .collect();
    if joints.len() < vertices {
        return Err(missing("JOINTS_0 for every vertex"));
    }
    if weights.len() < vertices {
        return Err(missing("WEIGHTS_0 for every vertex"));
    }
    (0..vertices)
        .map(|vertex| {
            let (j, w) = (joints[vertex], weights[vertex]);
            if let Some(&joint) = j
                .iter()
                .zip(&w)
                .find(|(j, w)| **w > 0.0 && **j as usize >= joint_count)
                .map(|(j, _)| j)
            {
                return Err(TemplateError::JointOutOfRange {
                    path: path.into(),
                    mesh: mesh.into(),
                    joint,
                    count: joint_count,
                });
            }
            let sum: f32 = w.iter().sum();
            // Written so that a weight that is not a number fails too.
            if !((sum - 1.0).abs() <= WEIGHT_SUM_TOLERANCE && w.iter().all(|&x| x >= 0.0)) {
                return Err(TemplateError::WeightsDoNotSumToOne {
                    path: path.into(),
                    mesh: mesh.into(),
                    vertex,
                    sum,
                });
            }
            Ok((j, w.map(|x| x / sum)))
        })
        .collect()
}

/// The rotation and scale that bring the model to Y-up metres.
fn normalisation(positions: &[Vec3], options: &TemplateOptions) -> Mat4 {
    let (lo, hi) = bounds(positions);
    let extent = hi - lo;
    let z_up = options.up == UpAxis::Z;
    let rotation = if z_up {
        Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2)
    } else {
        Mat4::IDENTITY
    };
    let height = if z_up { extent.z } else { extent.y };
    let scale = match options.units {
        Units::Metres => 1.0,
        Units::Centimetres => 0.01,
        Units::Auto if height > CENTIMETRE_GUESS => 0.01,
        Units::Auto => 1.0,
    };
    Mat4::from_scale(Vec3::splat(scale)) * rotation
}

fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// All primitives' triangles before welding.
#[derive(Default)]
struct TriangleSoup {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    joints: Vec<[u16; 4]>,
    weights: Vec<[f32; 4]>,
}

/// Vertices closer than this fraction of the model's size are one vertex.
const WELD_TOLERANCE: f32 = 1e-5;
/// Pieces closer than this fraction of the model's size touch, and are bridged.
const TOUCH_TOLERANCE: f32 = 2e-3;

impl TriangleSoup {
    /// Merges coincident vertices, drops triangles that collapse, and bridges touching pieces.
    /// Returns the mesh and, for each welded vertex, the soup vertex it was taken from; or
    /// the number of pieces, where more than [`MAX_TEMPLATE_PIECES`] are left to tie.
    fn weld(&self) -> Result<(TriMesh, Vec<usize>), usize> {
        let (lo, hi) = bounds(&self.positions);
        let size = (hi - lo).length().max(f32::MIN_POSITIVE);
        let cell = size * WELD_TOLERANCE;
        let mut welded_of_key: HashMap<[i64; 3], u32> = HashMap::new();
        let mut welded_from = Vec::new();
        let mut positions = Vec::new();
        let remap: Vec<u32> = self
            .positions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let key = ((*p - lo) / cell).round().as_i64vec3().to_array();
                *welded_of_key.entry(key).or_insert_with(|| {
                    welded_from.push(i);
                    positions.push(*p);
                    positions.len() as u32 - 1
                })
            })
            .collect();
        let triangles: Vec<[u32; 3]> = self
            .triangles
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .filter(|[a, b, c]| a != b && b != c && a != c)
            .collect();
        let mut bridges = bridges(&positions, &triangles, size * TOUCH_TOLERANCE);
        tie_remaining_pieces(&positions, &triangles, &mut bridges)?;
        Ok((
            TriMesh {
                positions,
                triangles,
                bridges,
            },
            welded_from,
        ))
    }
}

/// Edges between the nearest vertices of different connected pieces that come within `reach`
/// of each other.
fn bridges(positions: &[Vec3], triangles: &[[u32; 3]], reach: f32) -> Vec<[u32; 2]> {
    let piece = connected_pieces(positions.len(), triangles);
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let key = |p: Vec3| (p / reach).floor().as_i64vec3().to_array();
    for (i, p) in positions.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(i as u32);
    }
    let mut bridges = Vec::new();
    for (i, p) in positions.iter().enumerate() {
        let [x, y, z] = key(*p);
        let mut nearest: Option<(f32, u32)> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &j in grid.get(&[x + dx, y + dy, z + dz]).into_iter().flatten() {
                        // Each pair once, from its lower index, and only across pieces.
                        if j as usize <= i || piece[j as usize] == piece[i] {
                            continue;
                        }
                        let d = p.distance(positions[j as usize]);
                        if d <= reach && nearest.is_none_or(|(best, _)| d < best) {
                            nearest = Some((d, j));
                        }
                    }
                }
            }
        }
        if let Some((_, j)) = nearest {
            bridges.push([i as u32, j]);
        }
    }
    bridges
}

/// Ties pieces that still float apart (parts a little apart, eyes inside a head) to their
/// nearest neighbour: the smallest piece gets an edge from its vertex nearest another piece,
/// until the mesh is one piece. More than [`MAX_TEMPLATE_PIECES`] to tie is an error (the
/// number of them): each tie takes a pass over the mesh.
fn tie_remaining_pieces(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    bridges: &mut Vec<[u32; 2]>,
) -> Result<(), usize> {
    let mut first = true;
    loop {
        let mut linked = triangles.to_vec();
        linked.extend(bridges.iter().map(|&[a, b]| [a, b, b]));
        let piece = connected_pieces(positions.len(), &linked);
        let mut sizes: HashMap<u32, usize> = HashMap::new();
        for &p in &piece {
            *sizes.entry(p).or_default() += 1;
        }
        if sizes.len() <= 1 {
            return Ok(());
        }
        if std::mem::take(&mut first) && sizes.len() > MAX_TEMPLATE_PIECES {
            return Err(sizes.len());
        }
        let (&smallest, _) = sizes
            .iter()
            .min_by_key(|&(label, size)| (*size, *label))
            .expect("at least two pieces");
        let (inside, outside): (Vec<usize>, Vec<usize>) =
            (0..positions.len()).partition(|&v| piece[v] == smallest);
        let (a, b) = inside
            .iter()
            .flat_map(|&a| outside.iter().map(move |&b| (a, b)))
            .min_by(|&(a1, b1), &(a2, b2)| {
                positions[a1]
                    .distance_squared(positions[b1])
                    .total_cmp(&positions[a2].distance_squared(positions[b2]))
            })
            .expect("both sides have vertices");
        bridges.push([a as u32, b as u32]);
    }
}

/// The connected piece (a label) of each vertex, through the triangles' edges.
pub fn connected_pieces(vertex_count: usize, triangles: &[[u32; 3]]) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    for t in triangles {
        for e in 0..3 {
            let (a, b) = (root(&mut parent, t[e]), root(&mut parent, t[(e + 1) % 3]));
            parent[a as usize] = b;
        }
    }
    (0..vertex_count as u32)
        .map(|i| root(&mut parent, i))
        .collect()
}
