//! Project files (`*.picchar.ron`): a picture character as an asset. A project names its
//! picture, mask, template, correspondences, motions and props by paths relative to itself:
//!
//! ```ron
//! (
//!     picture: "picture.png",
//!     mask: Image("character_mask.png"),
//!     template: "../../templates/mannequin.glb",
//!     correspondences: Joints("char_cfg.yaml"),
//!     motions: ["../../motions/walk.bvh"],
//!     props: [(mask: "books_mask.png", template: "../../templates/box.glb")],
//!     backdrop: true,
//! )
//! ```
//!
//! `mask` is `Alpha` (the default), `Image(path)` or `Automatic` (estimated from the
//! picture's background). `correspondences` is `Joints(path)` (a `char_cfg.yaml`: the
//! template is posed to them and the correspondences found from them), `Pairs(pairs)`,
//! `Posed(joints: path, pairs: pairs)` (pairs on the template posed to the joints: what the
//! editor saves once a fit from joints is edited), `Automatic` (the template posed to the
//! joints found in the character's outline) or `AutomaticPosed(pairs: pairs)` (pairs on the
//! template posed to the joints found: what the editor saves once an automatic fit is
//! edited); `pairs` are a
//! correspondence file's path (`File(path)` is read as `Pairs(path)`) or listed in the
//! project, as a correspondence file lists them:
//! `[(template: Vertex(4711), picture: (140.0, 388.0)), …]`. `joints` are a `char_cfg.yaml`'s
//! path or listed in the project, picture pixels by joint (what the editor saves once
//! joints are moved in it): `{Hips: (250.0, 300.0), UpperArm(Left): (300.0, 160.0), …}`.
//! `pose` turns the template's
//! joints by hand (degrees, counter-clockwise as the picture shows them, after the pose
//! from the joints): `pose: {UpperArm(Left): 20.0, LowerLeg(Right): -5.0}`. `paint` lists
//! the strokes painted on the texture by hand, each a brush's radius and colour (pixels,
//! sRGBA) and its path in the picture: `paint: [(radius: 4.0, colour: (200, 40, 40, 255),
//! points: [(120.0, 300.0), (124.0, 306.0)])]`. `parts` lists limbs drawn in front of the
//! body (an arm across the chest, §3), each with a mask of its own that the limb is fitted
//! to, brush strokes painted over it (as `paint` lists them; their colours aside), or both:
//! `parts: [(limb: Arm(Left), mask: "left_arm_mask.png")]` (`Head`, `Arm(Left|Right)`,
//! `Leg(Left|Right)`). `companions` lists the other characters drawn in the picture, each
//! with its own mask, template, correspondences (as above), motions and placement:
//! `companions: [(mask: "friend_mask.png", template: "../../templates/mannequin.glb",
//! correspondences: Joints("friend_cfg.yaml"), motions: ["../../motions/wave.bvh"])]`.
//! Motions play in place unless `root_motion: true`. `placement` moves
//! the character in its scene from where the picture put it, and a prop's its prop (metres
//! along the ground, degrees turned about the feet, a scale): `placement: (offset: (0.5,
//! -1.0), turn: 30.0, scale: 1.0)`.
//!
//! Spawn [`PictureCharacterProject`] with the project's handle: once the project has loaded,
//! the entity gets its [`PictureCharacter`], and a change to the file on disk (with Bevy's
//! file watcher) fits it again. [`project_text`] writes a character back as a project;
//! [`project_job`] reads one from the files on disk into the core's job, as the tool does.

mod files;

pub use files::{ProjectJobError, project_job};

use super::assets::{AnnotatedJoints, CorrespondenceSet};
use super::components::{
    CharacterCorrespondences, CharacterFitFailed, FitStatus, PictureCharacter, PictureCompanion,
    PictureProp,
};
use super::error::PictureCharacterError;
use super::fitting::{self, fail};
use crate::core::{
    Correspondence, CorrespondenceSource, MaskSource, PartSource, PoseTurns,
    annotation::annotated_joints,
    body::humanoid::BodyJoint,
    compose::Placement,
    correspondence_file::{CorrespondenceEntry, read_entries},
    texture::paint::{MAX_PAINT_WORK, TexturePaint},
};
use crate::motion::bvh::Motion;
use bevy::asset::{
    AssetLoader, AssetPath, LoadContext, LoadState,
    io::{AssetSourceId, Reader},
};
use bevy::prelude::*;
use serde::{Deserialize, Deserializer, Serialize, Serializer, de};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Component as PathPart, Path};
use thiserror::Error;

/// A loaded project: the character it describes, its inputs loading or loaded.
#[derive(Asset, TypePath, Clone, Debug)]
pub struct CharacterProject {
    pub character: PictureCharacter,
}

/// Put on an entity to fit the project's character there.
#[derive(Component, Clone, Debug, Reflect)]
#[reflect(Component)]
#[require(Transform, Visibility, FitStatus)]
pub struct PictureCharacterProject(pub Handle<CharacterProject>);

/// Why a project file could not be read or written.
#[derive(Debug, Error)]
pub enum ProjectError {
    #[error("could not read the project file: {0}")]
    Io(#[from] std::io::Error),
    #[error("the project file is not valid: {0}; see the crate docs for its fields")]
    Syntax(String),
    #[error("{field}: `{path}` is not a valid asset path: {reason}")]
    BadPath {
        field: &'static str,
        path: String,
        reason: String,
    },
    #[error("{field}: `{path}` leads outside the asset folder; keep the project's files inside it")]
    OutsideAssetFolder { field: &'static str, path: String },
    #[error("{field}: the listed correspondences are not valid: {reason}")]
    Correspondences { field: &'static str, reason: String },
    #[error(
        "{field}: the listed joints have no {missing:?}; list the hips, chest, neck and the shoulders, elbows, hands, hips, knees and feet of both sides"
    )]
    MissingJoint {
        field: &'static str,
        missing: BodyJoint,
    },
    #[error(
        "{field}: {count} entries, more than the {max} a project may list; a character has a few"
    )]
    TooMany {
        field: &'static str,
        count: usize,
        max: usize,
    },
    #[error(
        "{field}: its brush strokes would take {work:.1e} pixel visits to paint, more than the {MAX_PAINT_WORK:.0e} a list of strokes may; paint with fewer, shorter or thinner strokes"
    )]
    TooMuchPaint { field: &'static str, work: f64 },
    #[error(
        "{field}: it was made in the app, not loaded from a file, so a project cannot name it; save it in the asset folder and load it from there"
    )]
    NotAFile { field: &'static str },
    #[error(
        "{field}: its offset and turn must be finite numbers and its scale a positive one; `placement: (offset: (0.5, -1.0), turn: 30.0, scale: 1.0)` moves, turns and scales a model"
    )]
    BadPlacement { field: &'static str },
}

#[derive(Serialize, Deserialize)]
struct ProjectFile {
    picture: String,
    #[serde(default, skip_serializing_if = "is_alpha")]
    mask: MaskSource<String>,
    template: String,
    correspondences: CorrespondenceSource<ProjectPairs, ProjectJoints>,
    #[serde(default, skip_serializing_if = "PoseTurns::is_empty")]
    pose: PoseTurns,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    parts: Vec<PartSource<String>>,
    #[serde(default, skip_serializing_if = "TexturePaint::is_empty")]
    paint: TexturePaint,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    motions: Vec<String>,
    #[serde(default, skip_serializing_if = "is_false")]
    root_motion: bool,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    companions: Vec<CompanionEntry>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    props: Vec<PropEntry>,
    #[serde(default, skip_serializing_if = "is_false")]
    backdrop: bool,
    #[serde(default, skip_serializing_if = "Placement::is_as_drawn")]
    placement: Placement,
}

fn is_alpha(mask: &MaskSource<String>) -> bool {
    *mask == MaskSource::Alpha
}

fn is_false(flag: &bool) -> bool {
    !flag
}

#[derive(Serialize, Deserialize)]
struct PropEntry {
    mask: String,
    template: String,
    #[serde(default, skip_serializing_if = "Placement::is_as_drawn")]
    placement: Placement,
}

#[derive(Serialize, Deserialize)]
struct CompanionEntry {
    mask: String,
    template: String,
    correspondences: CorrespondenceSource<ProjectPairs, ProjectJoints>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    motions: Vec<String>,
    #[serde(default, skip_serializing_if = "Placement::is_as_drawn")]
    placement: Placement,
}

/// An input a project names by its file's path, or lists in itself.
enum FileOrListed<T> {
    File(String),
    Listed(T),
}

/// A project's pairs, as a correspondence file lists them.
type ProjectPairs = FileOrListed<Vec<CorrespondenceEntry>>;

/// A project's joints, as picture pixels by joint.
type ProjectJoints = FileOrListed<BTreeMap<BodyJoint, (f32, f32)>>;

impl<T: Serialize> Serialize for FileOrListed<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            FileOrListed::File(path) => serializer.serialize_str(path),
            FileOrListed::Listed(listed) => listed.serialize(serializer),
        }
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for FileOrListed<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> de::Visitor<'de> for Visitor<T> {
            type Value = FileOrListed<T>;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a file's path, or what the file would hold")
            }

            fn visit_str<E: de::Error>(self, path: &str) -> Result<FileOrListed<T>, E> {
                Ok(FileOrListed::File(path.to_owned()))
            }

            fn visit_seq<A: de::SeqAccess<'de>>(self, seq: A) -> Result<FileOrListed<T>, A::Error> {
                T::deserialize(de::value::SeqAccessDeserializer::new(seq)).map(FileOrListed::Listed)
            }

            fn visit_map<A: de::MapAccess<'de>>(self, map: A) -> Result<FileOrListed<T>, A::Error> {
                T::deserialize(de::value::MapAccessDeserializer::new(map)).map(FileOrListed::Listed)
            }
        }
        deserializer.deserialize_any(Visitor(std::marker::PhantomData))
    }
}

/// A project's input, checked: a file in the asset folder, or read from the project.
enum Checked<A> {
    File(AssetPath<'static>),
    Listed(A),
}

impl<A: Asset> Checked<A> {
    /// The input as an asset: the file's, or the project's own, labelled `label`.
    fn load(self, context: &mut LoadContext, label: String) -> Handle<A> {
        match self {
            Checked::File(path) => context.load(path),
            Checked::Listed(asset) => context.add_labeled_asset(label, asset),
        }
    }
}

/// The labels of a project's own correspondences and joints, where it lists them: its
/// character's, and a companion's after the companion's label.
const PAIRS: &str = "correspondences";
const JOINTS: &str = "joints";

/// A companion's label, which its own listed correspondences and joints are labelled after.
fn companion_label(index: usize) -> String {
    format!("companions/{index}/")
}

/// Reads `.picchar.ron` files into [`CharacterProject`]s.
#[derive(Default, TypePath)]
pub struct CharacterProjectLoader;

/// `path`, relative to the project file at `project`, as an asset path inside the asset
/// folder.
fn resolve(
    project: &AssetPath,
    field: &'static str,
    path: &str,
) -> Result<AssetPath<'static>, ProjectError> {
    let resolved = project
        .resolve_embed_str(path)
        .map_err(|e| ProjectError::BadPath {
            field,
            path: path.into(),
            reason: e.to_string(),
        })?;
    if resolved
        .path()
        .components()
        .any(|part| matches!(part, PathPart::ParentDir))
    {
        return Err(ProjectError::OutsideAssetFolder {
            field,
            path: path.into(),
        });
    }
    Ok(resolved)
}

/// The most motions, props and parts drawn in front a project may list: far more than a
/// character has, far fewer than would keep a fit busy for good (each prop is fitted, each
/// motion retargeted, each part fitted to its mask).
pub const MAX_PROJECT_MOTIONS: usize = 64;
pub const MAX_PROJECT_PROPS: usize = 16;
pub const MAX_PROJECT_PARTS: usize = 8;
/// The most other characters a project's picture may hold: each is fitted beside the first.
pub const MAX_PROJECT_COMPANIONS: usize = 8;

/// A project's correspondences, checked: files inside the asset folder, listed ones whole.
type CheckedCorrespondences =
    CorrespondenceSource<Checked<CorrespondenceSet>, Checked<AnnotatedJoints>>;

/// Another character of a project's picture, every path checked.
struct CompanionInputs {
    mask: AssetPath<'static>,
    template: AssetPath<'static>,
    correspondences: CheckedCorrespondences,
    motions: Vec<AssetPath<'static>>,
}

/// A project file read, every path in it checked, before any of its inputs is asked for.
pub(crate) struct ProjectInputs {
    file: ProjectFile,
    picture: AssetPath<'static>,
    template: AssetPath<'static>,
    mask: MaskSource<AssetPath<'static>>,
    correspondences: CheckedCorrespondences,
    motions: Vec<AssetPath<'static>>,
    parts: Vec<PartSource<AssetPath<'static>>>,
    companions: Vec<CompanionInputs>,
    props: Vec<(AssetPath<'static>, AssetPath<'static>)>,
}

/// `source` with each file's path checked by `checked` and listed pairs and joints read
/// whole.
fn check_correspondences(
    source: &CorrespondenceSource<ProjectPairs, ProjectJoints>,
    field: &'static str,
    checked: impl Fn(&'static str, &str) -> Result<AssetPath<'static>, ProjectError>,
) -> Result<CheckedCorrespondences, ProjectError> {
    source.try_map(
        |pairs| match pairs {
            FileOrListed::File(path) => Ok(Checked::File(checked(field, path)?)),
            FileOrListed::Listed(entries) => read_entries(entries, "the project")
                .map(|pairs| Checked::Listed(CorrespondenceSet(pairs)))
                .map_err(|e| ProjectError::Correspondences {
                    field,
                    reason: e.to_string(),
                }),
        },
        |joints| match joints {
            FileOrListed::File(path) => Ok(Checked::File(checked(field, path)?)),
            FileOrListed::Listed(points) => {
                if let Some(missing) = annotated_joints().find(|j| !points.contains_key(j)) {
                    return Err(ProjectError::MissingJoint { field, missing });
                }
                Ok(Checked::Listed(AnnotatedJoints(
                    points
                        .iter()
                        .map(|(&joint, &(x, y))| (joint, Vec2::new(x, y)))
                        .collect(),
                )))
            }
        },
    )
}

/// `correspondences` as assets: each file's, or the project's own, labelled after `prefix`.
fn load_correspondences(
    correspondences: CheckedCorrespondences,
    context: &mut LoadContext,
    prefix: &str,
) -> CharacterCorrespondences {
    let pairs = format!("{prefix}{PAIRS}");
    let joints_label = format!("{prefix}{JOINTS}");
    match correspondences {
        CorrespondenceSource::Pairs(set) => CorrespondenceSource::Pairs(set.load(context, pairs)),
        CorrespondenceSource::Joints(joints) => {
            CorrespondenceSource::Joints(joints.load(context, joints_label))
        }
        CorrespondenceSource::Posed { joints, pairs: set } => CorrespondenceSource::Posed {
            joints: joints.load(context, joints_label),
            pairs: set.load(context, pairs),
        },
        CorrespondenceSource::Automatic => CorrespondenceSource::Automatic,
        CorrespondenceSource::AutomaticPosed { pairs: set } => {
            CorrespondenceSource::AutomaticPosed {
                pairs: set.load(context, pairs),
            }
        }
    }
}

/// Reads the project file `bytes`, found at `project`, and checks what it names: every
/// path inside the asset folder, the listed correspondences and joints whole.
pub(crate) fn read_project(
    bytes: &[u8],
    project: &AssetPath,
) -> Result<ProjectInputs, ProjectError> {
    // A part's mask is written as its path alone (`mask: "arm.png"`), not `Some(…)`.
    let file: ProjectFile = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_bytes(bytes)
        .map_err(|e| ProjectError::Syntax(e.to_string()))?;
    let checked = |field, path: &str| resolve(project, field, path);
    let lists = [
        ("motions", file.motions.len(), MAX_PROJECT_MOTIONS),
        ("props", file.props.len(), MAX_PROJECT_PROPS),
        ("parts", file.parts.len(), MAX_PROJECT_PARTS),
        ("companions", file.companions.len(), MAX_PROJECT_COMPANIONS),
    ];
    let companion_motions = (file.companions.iter()).map(|companion| {
        (
            "companions.motions",
            companion.motions.len(),
            MAX_PROJECT_MOTIONS,
        )
    });
    for (field, count, max) in lists.into_iter().chain(companion_motions) {
        if count > max {
            return Err(ProjectError::TooMany { field, count, max });
        }
    }
    let strokes = std::iter::once(("paint", &file.paint)).chain(
        file.parts
            .iter()
            .map(|part| ("parts.strokes", &part.strokes)),
    );
    for (field, paint) in strokes {
        let work = paint.work();
        if work > MAX_PAINT_WORK {
            return Err(ProjectError::TooMuchPaint { field, work });
        }
    }
    let placements = std::iter::once(("placement", &file.placement))
        .chain(
            file.props
                .iter()
                .map(|prop| ("props.placement", &prop.placement)),
        )
        .chain(
            file.companions
                .iter()
                .map(|companion| ("companions.placement", &companion.placement)),
        );
    for (field, placement) in placements {
        if !placement.is_sound() {
            return Err(ProjectError::BadPlacement { field });
        }
    }
    let picture = checked("picture", &file.picture)?;
    let template = checked("template", &file.template)?;
    let mask = file.mask.try_map(|path| checked("mask", path))?;
    let correspondences = check_correspondences(&file.correspondences, "correspondences", checked)?;
    let motions = file
        .motions
        .iter()
        .map(|path| checked("motions", path))
        .collect::<Result<Vec<_>, _>>()?;
    let parts = file
        .parts
        .iter()
        .map(|part| part.try_map(|mask| checked("parts.mask", mask)))
        .collect::<Result<Vec<_>, ProjectError>>()?;
    let props = file
        .props
        .iter()
        .map(|prop| {
            Ok((
                checked("props.mask", &prop.mask)?,
                checked("props.template", &prop.template)?,
            ))
        })
        .collect::<Result<Vec<_>, ProjectError>>()?;
    let companions = file
        .companions
        .iter()
        .map(|companion| {
            Ok(CompanionInputs {
                mask: checked("companions.mask", &companion.mask)?,
                template: checked("companions.template", &companion.template)?,
                correspondences: check_correspondences(
                    &companion.correspondences,
                    "companions.correspondences",
                    checked,
                )?,
                motions: (companion.motions.iter())
                    .map(|path| checked("companions.motions", path))
                    .collect::<Result<_, _>>()?,
            })
        })
        .collect::<Result<Vec<_>, ProjectError>>()?;
    Ok(ProjectInputs {
        file,
        picture,
        template,
        mask,
        correspondences,
        motions,
        parts,
        companions,
        props,
    })
}

impl AssetLoader for CharacterProjectLoader {
    type Asset = CharacterProject;
    type Settings = ();
    type Error = ProjectError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _: &(),
        context: &mut LoadContext<'_>,
    ) -> Result<CharacterProject, ProjectError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        let inputs = read_project(&bytes, context.path())?;

        // Every path checked: now ask for the inputs.
        let correspondences = load_correspondences(inputs.correspondences, context, "");
        let mut character = PictureCharacter::new(
            context.load(inputs.picture),
            context.load(inputs.template),
            correspondences,
        );
        character.mask = inputs.mask.map(|path| context.load(path.clone()));
        character.motions = inputs
            .motions
            .into_iter()
            .map(|m| context.load(m))
            .collect();
        character.props = inputs
            .props
            .into_iter()
            .zip(&inputs.file.props)
            .map(|((mask, template), entry)| PictureProp {
                mask: context.load(mask),
                template: context.load(template),
                placement: entry.placement,
            })
            .collect();
        character.companions = (inputs.companions.into_iter().zip(&inputs.file.companions))
            .enumerate()
            .map(|(i, (companion, entry))| PictureCompanion {
                mask: context.load(companion.mask),
                template: context.load(companion.template),
                correspondences: load_correspondences(
                    companion.correspondences,
                    context,
                    &companion_label(i),
                ),
                motions: (companion.motions.into_iter())
                    .map(|motion| context.load(motion))
                    .collect(),
                placement: entry.placement,
            })
            .collect();
        character.pose = inputs.file.pose;
        character.parts = inputs
            .parts
            .iter()
            .map(|part| part.map(|mask| context.load(mask.clone())))
            .collect();
        character.paint = inputs.file.paint;
        character.backdrop = inputs.file.backdrop;
        character.placement = inputs.file.placement;
        character.root_motion = inputs.file.root_motion;
        Ok(CharacterProject { character })
    }

    fn extensions(&self) -> &[&str] {
        &["picchar.ron"]
    }
}

/// The correspondences and joints that a character may hold as assets made in the app, not
/// loaded from a file (listed in its project, or moved in the editor): a project lists them
/// in itself.
#[derive(Clone, Copy)]
pub struct ListedInputs<'a> {
    pub pairs: &'a Assets<CorrespondenceSet>,
    pub joints: &'a Assets<AnnotatedJoints>,
}

/// `character` as a project file at `at` (an asset path) holds it: each input by its path
/// relative to the project, `pairs`, where given, listed in the project in place of the
/// character's correspondence file, and correspondences and joints that are not a file
/// listed as `listed` holds them. Loading the text from `at` gives the same character. What
/// the editor saves (atomically: [`crate::core::atomic_file::write_atomically`]).
pub fn project_text(
    character: &PictureCharacter,
    pairs: Option<&[Correspondence]>,
    listed: &ListedInputs,
    at: &AssetPath,
) -> Result<String, ProjectError> {
    let folder = at.path().parent().unwrap_or(Path::new(""));
    let motions = |field, motions: &[Handle<Motion>]| {
        (motions.iter())
            .map(|motion| named(folder, field, motion))
            .collect::<Result<Vec<_>, _>>()
    };
    let file = ProjectFile {
        picture: named(folder, "picture", &character.picture)?,
        mask: character.mask.try_map(|mask| named(folder, "mask", mask))?,
        template: named(folder, "template", &character.template)?,
        correspondences: written_correspondences(
            &character.correspondences,
            pairs,
            listed,
            folder,
            "correspondences",
        )?,
        pose: character.pose.clone(),
        parts: character
            .parts
            .iter()
            .map(|part| part.try_map(|mask| named(folder, "parts.mask", mask)))
            .collect::<Result<_, _>>()?,
        paint: character.paint.clone(),
        motions: motions("motions", &character.motions)?,
        root_motion: character.root_motion,
        companions: character
            .companions
            .iter()
            .map(|companion| {
                Ok(CompanionEntry {
                    mask: named(folder, "companions.mask", &companion.mask)?,
                    template: named(folder, "companions.template", &companion.template)?,
                    correspondences: written_correspondences(
                        &companion.correspondences,
                        None,
                        listed,
                        folder,
                        "companions.correspondences",
                    )?,
                    motions: motions("companions.motions", &companion.motions)?,
                    placement: companion.placement,
                })
            })
            .collect::<Result<_, ProjectError>>()?,
        props: character
            .props
            .iter()
            .map(|prop| {
                Ok(PropEntry {
                    mask: named(folder, "props.mask", &prop.mask)?,
                    template: named(folder, "props.template", &prop.template)?,
                    placement: prop.placement,
                })
            })
            .collect::<Result<_, ProjectError>>()?,
        backdrop: character.backdrop,
        placement: character.placement,
    };
    // Each correspondence on a line of its own.
    let pretty = ron::ser::PrettyConfig::new()
        .depth_limit(3)
        .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
    let text = ron::ser::to_string_pretty(&file, pretty)
        .map_err(|e| ProjectError::Syntax(e.to_string()))?;
    Ok(format!(
        "// A picture character (bevy_picture_character's project file).\n{text}\n"
    ))
}

/// `source` as a project in `folder` writes it (`field` named in errors): `pairs`, where
/// given, listed in place of its pairs, and pairs and joints that are not a file listed as
/// `listed` holds them.
fn written_correspondences(
    source: &CharacterCorrespondences,
    pairs: Option<&[Correspondence]>,
    listed: &ListedInputs,
    folder: &Path,
    field: &'static str,
) -> Result<CorrespondenceSource<ProjectPairs, ProjectJoints>, ProjectError> {
    let entries = |pairs: &[Correspondence]| pairs.iter().map(Into::into).collect();
    source.try_map(
        |file| match pairs {
            Some(pairs) => Ok(FileOrListed::Listed(entries(pairs))),
            None => file_or_listed(folder, field, file, |set| {
                listed.pairs.get(set).map(|set| entries(&set.0))
            }),
        },
        |file| {
            file_or_listed(folder, field, file, |joints| {
                (listed.joints.get(joints))
                    .map(|joints| joints.0.iter().map(|(&j, at)| (j, (at.x, at.y))).collect())
            })
        },
    )
}

/// `handle`'s file as a project in `folder` names it, or, where it is not a file, what it
/// holds (`contents`), listed.
fn file_or_listed<A: Asset, T>(
    folder: &Path,
    field: &'static str,
    handle: &Handle<A>,
    contents: impl FnOnce(&Handle<A>) -> Option<T>,
) -> Result<FileOrListed<T>, ProjectError> {
    match named(folder, field, handle) {
        Err(ProjectError::NotAFile { field }) => contents(handle)
            .map(FileOrListed::Listed)
            .ok_or(ProjectError::NotAFile { field }),
        named => named.map(FileOrListed::File),
    }
}

/// The path of `handle`'s file as a project in `folder` names it: relative to the folder,
/// or with its source where that is not the asset folder.
fn named<A: Asset>(
    folder: &Path,
    field: &'static str,
    handle: &Handle<A>,
) -> Result<String, ProjectError> {
    let path = handle
        .path()
        .filter(|path| path.label().is_none())
        .ok_or(ProjectError::NotAFile { field })?;
    let file = path.path();
    if let AssetSourceId::Name(source) = path.source() {
        return Ok(format!("{source}://{}", file.to_string_lossy()));
    }
    let (mut from, mut to) = (folder.components().peekable(), file.components().peekable());
    while from.peek().is_some() && from.peek() == to.peek() {
        from.next();
        to.next();
    }
    let parts: Vec<String> = from
        .map(|_| "..".to_owned())
        .chain(to.map(|part| part.as_os_str().to_string_lossy().into_owned()))
        .collect();
    Ok(parts.join("/"))
}

/// Gives each [`PictureCharacterProject`] its character once the project has loaded, and
/// again when the project changes; a project that fails to load fails the character.
pub(crate) fn apply_projects(
    mut commands: Commands,
    mut changes: MessageReader<AssetEvent<CharacterProject>>,
    mut waiting: Query<(
        Entity,
        &PictureCharacterProject,
        &mut FitStatus,
        Has<PictureCharacter>,
    )>,
    projects: Res<Assets<CharacterProject>>,
    server: Res<AssetServer>,
    mut failures: MessageWriter<CharacterFitFailed>,
) {
    let modified: Vec<AssetId<CharacterProject>> = fitting::modified(&mut changes).collect();
    for (entity, project, mut status, has_character) in &mut waiting {
        let id = project.0.id();
        if has_character && !modified.contains(&id) {
            continue;
        }
        if let Some(loaded) = projects.get(id) {
            commands.entity(entity).insert(loaded.character.clone());
        } else if let Some(LoadState::Failed(error)) = server.get_load_state(id)
            && !matches!(*status, FitStatus::Failed(_))
        {
            let error = PictureCharacterError::Asset {
                input: "project",
                path: project.0.path().map_or_else(String::new, |p| p.to_string()),
                reason: error.to_string(),
            };
            fail(entity, error, &mut commands, &mut status, &mut failures);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(extra: &str) -> Result<ProjectInputs, ProjectError> {
        let text = format!(
            r#"(picture: "cutout.png", template: "../../templates/mannequin.glb",
                correspondences: Joints("char_cfg.yaml"), {extra})"#
        );
        read_project(
            text.as_bytes(),
            &AssetPath::from("pictures/a/a.picchar.ron"),
        )
    }

    #[test]
    fn a_project_places_its_character_and_props_and_says_nothing_of_them_as_drawn() {
        let placed = read(
            r#"placement: (offset: (0.5, -1.0), turn: 30.0),
               props: [(mask: "books.png", template: "box.glb", placement: (scale: 2.0))]"#,
        )
        .unwrap();
        let character = Placement {
            offset: (0.5, -1.0),
            turn: 30.0,
            scale: 1.0,
        };
        assert_eq!(placed.file.placement, character);
        assert_eq!(placed.file.props[0].placement.scale, 2.0);
        // Written back, a placement as drawn is left out, and one that is not is kept.
        let text = ron::ser::to_string(&placed.file).unwrap();
        assert!(
            text.contains("turn:30.0") && text.contains("scale:2.0"),
            "{text}"
        );
        let drawn = ron::ser::to_string(&read("").unwrap().file).unwrap();
        assert!(!drawn.contains("placement"), "{drawn}");
    }

    #[test]
    fn a_projects_companions_are_read_and_checked_as_its_character_is() {
        let companion = |fields: &str| {
            format!(
                r#"companions: [(mask: "friend.png", template: "../../templates/mannequin.glb",
                   correspondences: Joints("friend.yaml"), {fields})]"#
            )
        };
        let read_one = read(&companion(r#"motions: ["../../motions/wave.bvh"]"#)).unwrap();
        let [friend] = &read_one.companions[..] else {
            panic!("{} companions", read_one.companions.len());
        };
        assert_eq!(friend.mask.path(), Path::new("pictures/a/friend.png"));
        assert_eq!(friend.motions[0].path(), Path::new("motions/wave.bvh"));
        assert!(matches!(
            &friend.correspondences,
            CorrespondenceSource::Joints(Checked::File(path)) if path.path() == Path::new("pictures/a/friend.yaml")
        ));
        let outside = r#"companions: [(mask: "../../../friend.png", template: "m.glb",
                          correspondences: Automatic)]"#;
        let error = read(outside).err().unwrap();
        assert!(
            matches!(
                error,
                ProjectError::OutsideAssetFolder {
                    field: "companions.mask",
                    ..
                }
            ),
            "{error}"
        );
        let error = read(&companion("placement: (scale: -1.0)")).err().unwrap();
        assert!(
            matches!(
                error,
                ProjectError::BadPlacement {
                    field: "companions.placement"
                }
            ),
            "{error}"
        );
        let listed = r#"companions: [(mask: "f.png", template: "m.glb",
                         correspondences: Joints({Hips: (1.0, 2.0)}))]"#;
        let error = read(listed).err().unwrap();
        assert!(
            matches!(
                error,
                ProjectError::MissingJoint {
                    field: "companions.correspondences",
                    ..
                }
            ),
            "{error}"
        );
        let many = format!(
            "companions: [{}]",
            r#"(mask: "f.png", template: "m.glb", correspondences: Automatic),"#
                .repeat(MAX_PROJECT_COMPANIONS + 1)
        );
        let error = read(&many).err().unwrap();
        assert!(
            matches!(
                error,
                ProjectError::TooMany {
                    field: "companions",
                    ..
                }
            ),
            "{error}"
        );
    }

    #[test]
    fn a_placement_that_is_not_a_placement_is_refused_by_field() {
        for (extra, field) in [
            ("placement: (scale: 0.0)", "placement"),
            ("placement: (turn: NaN)", "placement"),
            (
                r#"props: [(mask: "b.png", template: "box.glb", placement: (offset: (inf, 0.0)))]"#,
                "props.placement",
            ),
        ] {
            let error = read(extra).err().unwrap();
            assert!(
                matches!(error, ProjectError::BadPlacement { field: f } if f == field),
                "{extra}: {error}"
            );
        }
    }

    #[test]
    fn a_project_listing_more_than_a_character_has_is_refused_by_field() {
        assert!(read("").is_ok());
        let motions = format!(
            "motions: [{}]",
            r#""walk.bvh","#.repeat(MAX_PROJECT_MOTIONS + 1)
        );
        let error = read(&motions).err().unwrap();
        assert!(
            matches!(
                error,
                ProjectError::TooMany {
                    field: "motions",
                    count: 65,
                    ..
                }
            ),
            "{error}"
        );
        // A stroke wide enough to cover a city, and a person's stroke.
        let wide = r#"paint: [(radius: 1e30, colour: (0, 0, 0, 255), points: [(1.0, 1.0)])]"#;
        let error = read(wide).err().unwrap();
        assert!(
            matches!(error, ProjectError::TooMuchPaint { field: "paint", .. }),
            "{error}"
        );
        let long = format!(
            r#"parts: [(limb: Arm(Left), strokes: [(radius: 100.0, colour: (0, 0, 0, 255), points: [{}])])]"#,
            "(0.0, 0.0), (5000.0, 5000.0),".repeat(50)
        );
        let error = read(&long).err().unwrap();
        assert!(
            matches!(
                error,
                ProjectError::TooMuchPaint {
                    field: "parts.strokes",
                    ..
                }
            ),
            "{error}"
        );
        let person = r#"paint: [(radius: 4.0, colour: (200, 40, 40, 255), points: [(120.0, 300.0), (124.0, 306.0)])]"#;
        assert!(read(person).is_ok());
    }
}
