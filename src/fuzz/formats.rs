//! The formats the crate reads, each with its seeds (the real files it is given) and its
//! reader, called as the tool and the plugin call it.

use super::mutate::{Layout, glb_chunks, glb_from_chunks};
use crate::core::{
    annotation::Annotation,
    correspondence_file::parse_correspondences,
    picture::{PictureLimits, decode_picture},
    template::{TemplateModel, TemplateOptions, load_template, template_from_slice},
};
use crate::export::model::add_motion;
use crate::motion::{
    bvh::{Motion, MotionOptions},
    clip::{RootMotion, clip_for_template},
    mapping::JointMapOverrides,
};
use crate::plugin::project::read_project;
use bevy::asset::AssetPath;
use fastrand::Rng;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A kind of file a user or a modder can hand the crate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// BVH motion capture, read and retargeted onto the mannequin as the plugin does.
    Bvh,
    /// A template as one `.glb`.
    Glb,
    /// A template as a `.gltf` with its buffer in a file beside it.
    Gltf,
    /// A picture or a mask, PNG or JPEG.
    Picture,
    /// AnimatedDrawings joints (`char_cfg.yaml`).
    Annotation,
    /// A correspondence file (RON).
    Correspondences,
    /// A project file (`*.picchar.ron`).
    Project,
    /// The `.glb` that `retarget` adds a motion to.
    Retarget,
}

impl Format {
    pub const ALL: [Format; 8] = [
        Format::Bvh,
        Format::Glb,
        Format::Gltf,
        Format::Picture,
        Format::Annotation,
        Format::Correspondences,
        Format::Project,
        Format::Retarget,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Format::Bvh => "bvh",
            Format::Glb => "glb",
            Format::Gltf => "gltf",
            Format::Picture => "picture",
            Format::Annotation => "annotation",
            Format::Correspondences => "correspondences",
            Format::Project => "project",
            Format::Retarget => "retarget",
        }
    }

    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL.into_iter().find(|f| f.name() == name)
    }

    /// How its files are laid out, for the mutations that know it. A `.gltf` case is kept
    /// as a `.glb` of its JSON and its buffer, to be written out as the two files.
    pub fn layout(self) -> Layout {
        match self {
            Format::Glb | Format::Gltf | Format::Retarget => Layout::Glb,
            Format::Picture => Layout::Png,
            Format::Bvh | Format::Annotation | Format::Correspondences | Format::Project => {
                Layout::Text
            }
        }
    }

    /// Whether the file at `path` is one of this format's seeds.
    fn seeds_from(self, path: &Path) -> bool {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match self {
            Format::Bvh => name.ends_with(".bvh"),
            Format::Glb | Format::Gltf | Format::Retarget => name.ends_with(".glb"),
            Format::Picture => name.ends_with(".png"),
            Format::Annotation => name == "char_cfg.yaml",
            // Correspondence files are made from the projects' listed pairs.
            Format::Correspondences | Format::Project => name.ends_with(".picchar.ron"),
        }
    }
}

/// A real file to mutate.
#[derive(Clone)]
pub struct Seed {
    pub name: String,
    pub bytes: Vec<u8>,
}

/// The seeds of `format` in `folders` (searched through), each made what the format's
/// cases are from the file: a `.glb` split into a `.gltf` and its buffer, a PNG also
/// encoded as a JPEG, a project's listed pairs made a correspondence file.
pub fn seeds(format: Format, folders: &[PathBuf]) -> Vec<Seed> {
    let mut files = Vec::new();
    for folder in folders {
        collect_files(folder, &mut files);
    }
    files.sort();
    let mut seeds = Vec::new();
    for path in files.into_iter().filter(|p| format.seeds_from(p)) {
        let Ok(bytes) = std::fs::read(&path) else {
            continue;
        };
        let name = path.display().to_string();
        match format {
            Format::Gltf => seeds.extend(gltf_with_buffer_beside(&bytes).map(|bytes| Seed {
                name: name.clone(),
                bytes,
            })),
            Format::Picture => {
                if let Some(jpeg) = as_jpeg(&bytes) {
                    seeds.push(Seed {
                        name: format!("{name} (as JPEG)"),
                        bytes: jpeg,
                    });
                }
                seeds.push(Seed { name, bytes });
            }
            Format::Correspondences => seeds.extend(listed_pairs(&bytes).map(|bytes| Seed {
                name: name.clone(),
                bytes,
            })),
            _ => seeds.push(Seed { name, bytes }),
        }
    }
    seeds
}

fn collect_files(folder: &Path, files: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            collect_files(&path, files);
        } else {
            files.push(path);
        }
    }
}

/// The `.glb` `bytes` as a `.gltf` whose first buffer is the file [`GLTF_BUFFER`] beside
/// it, kept as a `.glb` of that JSON and the buffer's bytes (see [`Format::layout`]).
fn gltf_with_buffer_beside(bytes: &[u8]) -> Option<Vec<u8>> {
    let (json, bin) = glb_chunks(bytes)?;
    let mut root: serde_json::Value = serde_json::from_slice(json).ok()?;
    let buffer = root.get_mut("buffers")?.get_mut(0)?.as_object_mut()?;
    buffer.insert("uri".into(), GLTF_BUFFER.into());
    Some(glb_from_chunks(&serde_json::to_vec(&root).ok()?, bin))
}

/// The name of a `.gltf` case's buffer file.
const GLTF_BUFFER: &str = "model.bin";

/// The PNG `bytes` encoded as a JPEG, for the JPEG decoder's seeds.
fn as_jpeg(bytes: &[u8]) -> Option<Vec<u8>> {
    let picture = image::load_from_memory(bytes).ok()?.to_rgb8();
    let mut jpeg = Vec::new();
    picture
        .write_to(
            &mut std::io::Cursor::new(&mut jpeg),
            image::ImageFormat::Jpeg,
        )
        .ok()?;
    Some(jpeg)
}

/// A correspondence file of the pairs a project lists, where it lists any.
fn listed_pairs(project: &[u8]) -> Option<Vec<u8>> {
    let text = std::str::from_utf8(project).ok()?;
    let start = text.find("pairs: [")? + "pairs: ".len();
    let end = start + text[start..].find("\n        ]")? + "\n        ]".len();
    Some(format!("(correspondences: {})", &text[start..end]).into_bytes())
}

/// What a reader needs besides the file: the template motions are retargeted onto, the
/// motion added to `.glb` files, and a folder for the cases that are files.
pub struct ReaderContext {
    pub template: Arc<TemplateModel>,
    pub motion: Arc<Motion>,
    pub folder: PathBuf,
}

/// URIs that lead out of a `.gltf`'s folder: a reader must refuse each. A valid buffer lies
/// where each leads (`{outside}` is the scratch folder, the case's folder's parent, as an
/// absolute path), so a reader that follows one reads it. The Windows ones lead nowhere
/// here; they must be refused by their form.
const ESCAPING_URIS: &[&str] = &[
    "../model.bin",
    "sub/../../model.bin",
    "%2e%2e/model.bin",
    "sub%2f..%2f..%2fmodel.bin",
    "{outside}/model.bin",
    "file://{outside}/model.bin",
    "file:{outside}/model.bin",
    "C:\\Windows\\model.bin",
    "\\\\server\\share\\model.bin",
];

/// A `.gltf` case's buffer URI, sometimes made one that leaves the folder (the answer must
/// then be a refusal); returns the case and whether it was.
pub fn with_escaping_uri(case: Vec<u8>, rng: &mut Rng) -> (Vec<u8>, bool) {
    if rng.u8(0..4) != 0 {
        return (case, false);
    }
    let uri = ESCAPING_URIS[rng.usize(..ESCAPING_URIS.len())];
    let Some((json, bin)) = glb_chunks(&case) else {
        return (case, false);
    };
    let text = String::from_utf8_lossy(json);
    let quoted = format!("\"{GLTF_BUFFER}\"");
    if !text.contains(&quoted) {
        return (case, false);
    }
    let text = text.replace(&quoted, &serde_json::Value::from(uri).to_string());
    (glb_from_chunks(text.as_bytes(), bin), true)
}

/// Reads the case `bytes` as `format`: `Ok` with what was read, or the error's message.
/// A reader that answers with an empty message, or follows a URI out of its folder, is
/// wrong too: `Err(Wrong)`.
pub fn read(
    format: Format,
    bytes: &[u8],
    escaping: bool,
    context: &ReaderContext,
) -> Result<Answer, Wrong> {
    let answer = match format {
        Format::Bvh => Motion::parse(bytes, &MotionOptions::default())
            .map_err(|e| e.to_string())
            .and_then(|motion| {
                clip_for_template(
                    &motion,
                    &context.template,
                    &JointMapOverrides::default(),
                    RootMotion::InPlace,
                )
                .map(|_| format!("{} frames", motion.frame_count()))
                .map_err(|e| e.to_string())
            }),
        Format::Glb => template_from_slice("case.glb", bytes, &TemplateOptions::default())
            .map(|t| format!("{} vertices", t.mesh.positions.len()))
            .map_err(|e| e.to_string()),
        Format::Gltf => read_gltf(bytes, context),
        Format::Picture => {
            let limits = PictureLimits::default();
            decode_picture(bytes, "case.png", &limits)
                .map(|picture| {
                    let (rgba, luma) = (picture.to_rgba8(), picture.to_luma8());
                    format!("{}×{} ({})", rgba.width(), rgba.height(), luma.len())
                })
                .map_err(|e| e.to_string())
        }
        Format::Annotation => std::str::from_utf8(bytes)
            .map_err(|e| e.to_string())
            .and_then(|text| Annotation::parse(text).map_err(|e| e.to_string()))
            .and_then(|a| a.body_points().map_err(|e| e.to_string()))
            .map(|points| format!("{} joints", points.len())),
        Format::Correspondences => std::str::from_utf8(bytes)
            .map_err(|e| e.to_string())
            .and_then(|text| {
                parse_correspondences(text, "case.ron")
                    .map(|pairs| format!("{} pairs", pairs.len()))
                    .map_err(|e| e.to_string())
            }),
        Format::Project => read_project(bytes, &AssetPath::from("pictures/case/case.picchar.ron"))
            .map(|_| "a project".to_owned())
            .map_err(|e| e.to_string()),
        Format::Retarget => add_motion(bytes, "case.glb", "walk", &context.motion)
            .map_err(|e| e.to_string())
            .and_then(|glb| {
                gltf::Gltf::from_slice(&glb)
                    .map(|_| format!("{} bytes", glb.len()))
                    .map_err(|e| format!("wrote a .glb it cannot read back: {e}"))
            }),
    };
    match answer {
        Ok(_) if escaping => Err(Wrong(
            "read a buffer from outside the .gltf's folder".into(),
        )),
        Ok(what) => Ok(Answer::Read(what)),
        Err(message) if message.trim().is_empty() => {
            Err(Wrong("an error without a message".into()))
        }
        Err(message) => Ok(Answer::Refused(message)),
    }
}

/// A reader's clean answer.
#[derive(Debug)]
pub enum Answer {
    Read(String),
    Refused(String),
}

/// A reader's answer that is not clean, though it returned.
#[derive(Debug)]
pub struct Wrong(pub String);

/// A `.gltf` case written out as the two files, in a folder of its own under the context's
/// (beside which lies a valid buffer, for a URI that leaves the folder to find), and read.
fn read_gltf(bytes: &[u8], context: &ReaderContext) -> Result<String, String> {
    let case = context.folder.join("gltf-case");
    let outside = context.folder.join(GLTF_BUFFER);
    let (json, bin) = glb_chunks(bytes).unwrap_or((bytes, &[]));
    let scratch = context
        .folder
        .canonicalize()
        .unwrap_or(context.folder.clone());
    let json = String::from_utf8_lossy(json).replace("{outside}", &scratch.to_string_lossy());
    std::fs::create_dir_all(case.join("sub"))
        .and_then(|()| std::fs::write(case.join("model.gltf"), json))
        .and_then(|()| std::fs::write(case.join(GLTF_BUFFER), bin))
        .and_then(|()| std::fs::write(&outside, bin))
        .map_err(|e| format!("the harness could not write the case: {e}"))?;
    load_template(&case.join("model.gltf"), &TemplateOptions::default())
        .map(|t| format!("{} vertices", t.mesh.positions.len()))
        .map_err(|e| e.to_string())
}
