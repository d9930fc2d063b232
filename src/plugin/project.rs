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
//! `[(template: Vertex(4711), picture: (140.0, 388.0)), …]`. `pose` turns the template's
//! joints by hand (degrees, counter-clockwise as the picture shows them, after the pose
//! from the joints): `pose: {UpperArm(Left): 20.0, LowerLeg(Right): -5.0}`. `paint` lists
//! the strokes painted on the texture by hand, each a brush's radius and colour (pixels,
//! sRGBA) and its path in the picture: `paint: [(radius: 4.0, colour: (200, 40, 40, 255),
//! points: [(120.0, 300.0), (124.0, 306.0)])]`. `parts` lists limbs drawn in front of the
//! body (an arm across the chest, §3), each with a mask of its own that the limb is fitted
//! to, brush strokes painted over it (as `paint` lists them; their colours aside), or both:
//! `parts: [(limb: Arm(Left), mask: "left_arm_mask.png")]` (`Head`, `Arm(Left|Right)`,
//! `Leg(Left|Right)`). Motions play in place unless `root_motion: true`.
//!
//! Spawn [`PictureCharacterProject`] with the project's handle: once the project has loaded,
//! the entity gets its [`PictureCharacter`], and a change to the file on disk (with Bevy's
//! file watcher) fits it again. [`project_text`] writes a character back as a project.

use super::assets::CorrespondenceSet;
use super::components::{CharacterFitFailed, FitStatus, PictureCharacter, PictureProp};
use super::error::PictureCharacterError;
use super::fitting::{self, fail};
use crate::core::{
    Correspondence, CorrespondenceSource, MaskSource, PartSource, PoseTurns,
    correspondence_file::{CorrespondenceEntry, read_entries},
    texture::paint::TexturePaint,
};
use bevy::asset::{
    AssetLoader, AssetPath, LoadContext, LoadState,
    io::{AssetSourceId, Reader},
};
use bevy::prelude::*;
use serde::{Deserialize, Deserializer, Serialize, Serializer, de};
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
        "{field}: it was made in the app, not loaded from a file, so a project cannot name it; save it in the asset folder and load it from there"
    )]
    NotAFile { field: &'static str },
}

#[derive(Serialize, Deserialize)]
struct ProjectFile {
    picture: String,
    #[serde(default, skip_serializing_if = "is_alpha")]
    mask: MaskSource<String>,
    template: String,
    correspondences: CorrespondenceSource<ProjectPairs, String>,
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
    props: Vec<PropEntry>,
    #[serde(default, skip_serializing_if = "is_false")]
    backdrop: bool,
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
}

/// A project's pairs: a correspondence file's path, or listed in the project itself.
enum ProjectPairs {
    File(String),
    Listed(Vec<CorrespondenceEntry>),
}

impl Serialize for ProjectPairs {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            ProjectPairs::File(path) => serializer.serialize_str(path),
            ProjectPairs::Listed(entries) => entries.serialize(serializer),
        }
    }
}

impl<'de> Deserialize<'de> for ProjectPairs {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct PairsVisitor;
        impl<'de> de::Visitor<'de> for PairsVisitor {
            type Value = ProjectPairs;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a correspondence file's path, or a list of correspondences")
            }

            fn visit_str<E: de::Error>(self, path: &str) -> Result<ProjectPairs, E> {
                Ok(ProjectPairs::File(path.to_owned()))
            }

            fn visit_seq<A: de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<ProjectPairs, A::Error> {
                let mut entries = Vec::new();
                while let Some(entry) = seq.next_element()? {
                    entries.push(entry);
                }
                Ok(ProjectPairs::Listed(entries))
            }
        }
        deserializer.deserialize_any(PairsVisitor)
    }
}

/// A project's pairs, checked: a correspondence file in the asset folder, or read.
enum PairsAt {
    File(AssetPath<'static>),
    Listed(Vec<Correspondence>),
}

impl PairsAt {
    /// The pairs as an asset: the file's, or the project's own (labelled `correspondences`).
    fn load(self, context: &mut LoadContext) -> Handle<CorrespondenceSet> {
        match self {
            PairsAt::File(path) => context.load(path),
            PairsAt::Listed(pairs) => {
                context.add_labeled_asset("correspondences", CorrespondenceSet(pairs))
            }
        }
    }
}

/// Reads `.picchar.ron` files into [`CharacterProject`]s.
#[derive(Default, TypePath)]
pub struct CharacterProjectLoader;

/// `path`, relative to the project file, as an asset path inside the asset folder.
fn resolve(
    context: &LoadContext,
    field: &'static str,
    path: &str,
) -> Result<AssetPath<'static>, ProjectError> {
    let resolved = context
        .path()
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
        // A part's mask is written as its path alone (`mask: "arm.png"`), not `Some(…)`.
        let file: ProjectFile = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_bytes(&bytes)
            .map_err(|e| ProjectError::Syntax(e.to_string()))?;
        let picture = resolve(context, "picture", &file.picture)?;
        let template = resolve(context, "template", &file.template)?;
        let mask = file.mask.try_map(|path| resolve(context, "mask", path))?;
        let correspondences = file.correspondences.try_map(
            |pairs| match pairs {
                ProjectPairs::File(path) => {
                    Ok(PairsAt::File(resolve(context, "correspondences", path)?))
                }
                ProjectPairs::Listed(entries) => read_entries(entries, "the project")
                    .map(PairsAt::Listed)
                    .map_err(|e| ProjectError::Correspondences {
                        field: "correspondences",
                        reason: e.to_string(),
                    }),
            },
            |path| resolve(context, "correspondences", path),
        )?;
        let motions = file
            .motions
            .iter()
            .map(|path| resolve(context, "motions", path))
            .collect::<Result<Vec<_>, _>>()?;
        let parts = file
            .parts
            .iter()
            .map(|part| part.try_map(|mask| resolve(context, "parts.mask", mask)))
            .collect::<Result<Vec<_>, ProjectError>>()?;
        let props = file
            .props
            .iter()
            .map(|prop| {
                Ok((
                    resolve(context, "props.mask", &prop.mask)?,
                    resolve(context, "props.template", &prop.template)?,
                ))
            })
            .collect::<Result<Vec<_>, ProjectError>>()?;

        // Every path checked: now ask for the inputs.
        let mut character = PictureCharacter::new(
            context.load(picture),
            context.load(template),
            match correspondences {
                CorrespondenceSource::Pairs(pairs) => {
                    CorrespondenceSource::Pairs(pairs.load(context))
                }
                CorrespondenceSource::Joints(path) => {
                    CorrespondenceSource::Joints(context.load(path))
                }
                CorrespondenceSource::Posed { joints, pairs } => CorrespondenceSource::Posed {
                    joints: context.load(joints),
                    pairs: pairs.load(context),
                },
                CorrespondenceSource::Automatic => CorrespondenceSource::Automatic,
                CorrespondenceSource::AutomaticPosed { pairs } => {
                    CorrespondenceSource::AutomaticPosed {
                        pairs: pairs.load(context),
                    }
                }
            },
        );
        character.mask = mask.map(|path| context.load(path.clone()));
        character.motions = motions.into_iter().map(|m| context.load(m)).collect();
        character.props = props
            .into_iter()
            .map(|(mask, template)| PictureProp {
                mask: context.load(mask),
                template: context.load(template),
            })
            .collect();
        character.pose = file.pose;
        character.parts = parts
            .iter()
            .map(|part| part.map(|mask| context.load(mask.clone())))
            .collect();
        character.paint = file.paint;
        character.backdrop = file.backdrop;
        character.root_motion = file.root_motion;
        Ok(CharacterProject { character })
    }

    fn extensions(&self) -> &[&str] {
        &["picchar.ron"]
    }
}

/// `character` as a project file at `at` (an asset path) holds it: each input by its path
/// relative to the project, and `pairs`, where given, listed in the project in place of the
/// correspondence file. Loading the text from `at` gives the same character. What the
/// editor saves (atomically: [`crate::core::correspondence_file::write_atomically`]).
pub fn project_text(
    character: &PictureCharacter,
    pairs: Option<&[Correspondence]>,
    at: &AssetPath,
) -> Result<String, ProjectError> {
    let folder = at.path().parent().unwrap_or(Path::new(""));
    let pairs_of = |file: &Handle<CorrespondenceSet>| {
        Ok(match pairs {
            Some(pairs) => ProjectPairs::Listed(pairs.iter().map(Into::into).collect()),
            None => ProjectPairs::File(named(folder, "correspondences", file)?),
        })
    };
    let file = ProjectFile {
        picture: named(folder, "picture", &character.picture)?,
        mask: character.mask.try_map(|mask| named(folder, "mask", mask))?,
        template: named(folder, "template", &character.template)?,
        correspondences: character
            .correspondences
            .try_map(pairs_of, |joints| named(folder, "correspondences", joints))?,
        pose: character.pose.clone(),
        parts: character
            .parts
            .iter()
            .map(|part| part.try_map(|mask| named(folder, "parts.mask", mask)))
            .collect::<Result<_, _>>()?,
        paint: character.paint.clone(),
        motions: character
            .motions
            .iter()
            .map(|motion| named(folder, "motions", motion))
            .collect::<Result<_, _>>()?,
        root_motion: character.root_motion,
        props: character
            .props
            .iter()
            .map(|prop| {
                Ok(PropEntry {
                    mask: named(folder, "props.mask", &prop.mask)?,
                    template: named(folder, "props.template", &prop.template)?,
                })
            })
            .collect::<Result<_, ProjectError>>()?,
        backdrop: character.backdrop,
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
