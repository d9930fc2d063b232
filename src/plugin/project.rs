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
//! picture's background); `correspondences` is `Pairs(path)` (a correspondence file; `File`
//! is read as the same), `Joints(path)` (a `char_cfg.yaml`) or `Automatic`; motions play in
//! place unless `root_motion: true`. Spawn
//! [`PictureCharacterProject`] with the project's handle: once the project has loaded, the
//! entity gets its [`PictureCharacter`], and a change to the file on disk (with Bevy's file
//! watcher) fits it again.

use super::components::{CharacterFitFailed, FitStatus, PictureCharacter, PictureProp};
use super::error::PictureCharacterError;
use super::fitting::fail;
use crate::core::{CorrespondenceSource, MaskSource};
use bevy::asset::{AssetLoader, AssetPath, LoadContext, LoadState, io::Reader};
use bevy::prelude::*;
use serde::Deserialize;
use std::path::Component as PathPart;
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

/// Why a project file could not be read.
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
}

#[derive(Deserialize)]
struct ProjectFile {
    picture: String,
    #[serde(default)]
    mask: MaskSource<String>,
    template: String,
    correspondences: CorrespondenceSource<String, String>,
    #[serde(default)]
    motions: Vec<String>,
    #[serde(default)]
    root_motion: bool,
    #[serde(default)]
    props: Vec<PropEntry>,
    #[serde(default)]
    backdrop: bool,
}

#[derive(Deserialize)]
struct PropEntry {
    mask: String,
    template: String,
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
        let file: ProjectFile =
            ron::de::from_bytes(&bytes).map_err(|e| ProjectError::Syntax(e.to_string()))?;
        let picture = resolve(context, "picture", &file.picture)?;
        let template = resolve(context, "template", &file.template)?;
        let mask = file.mask.try_map(|path| resolve(context, "mask", path))?;
        let correspondences = file.correspondences.try_map(
            |path| resolve(context, "correspondences", path),
            |path| resolve(context, "correspondences", path),
        )?;
        let motions = file
            .motions
            .iter()
            .map(|path| resolve(context, "motions", path))
            .collect::<Result<Vec<_>, _>>()?;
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
                CorrespondenceSource::Pairs(path) => {
                    CorrespondenceSource::Pairs(context.load(path))
                }
                CorrespondenceSource::Joints(path) => {
                    CorrespondenceSource::Joints(context.load(path))
                }
                CorrespondenceSource::Automatic => CorrespondenceSource::Automatic,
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
        character.backdrop = file.backdrop;
        character.root_motion = file.root_motion;
        Ok(CharacterProject { character })
    }

    fn extensions(&self) -> &[&str] {
        &["picchar.ron"]
    }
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
    let modified: Vec<AssetId<CharacterProject>> = changes
        .read()
        .filter_map(|event| match event {
            AssetEvent::Modified { id } => Some(*id),
            _ => None,
        })
        .collect();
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
