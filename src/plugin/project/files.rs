//! A project read from the files on disk, for the tool: its paths checked as the plugin's
//! loader checks them (every one inside the asset folder), then each input read from the
//! asset folder into the core's [`Job`], as the plugin reads it from its assets.

use super::{Checked, CheckedCorrespondences, ProjectError, read_project};
use crate::core::{
    FitOptions,
    annotation::Annotation,
    compose::ScenePlacements,
    correspondence_file::load_correspondences,
    job::{CompanionJob, Job, PropJob},
    picture::read_picture,
    template::{TemplateOptions, load_template},
};
use crate::motion::bvh::{Motion, MotionOptions};
use bevy::asset::AssetPath;
use std::fmt::Display;
use std::io::Read;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The most bytes of a project file read: far more than any project's text.
const MAX_PROJECT_BYTES: u64 = 16 << 20;

/// Why a project's job could not be made from its files.
#[derive(Debug, Error)]
pub enum ProjectJobError {
    #[error(
        "{project}: is not inside the asset folder {assets}; pass the folder its paths are relative to"
    )]
    OutsideAssetFolder { project: String, assets: String },
    #[error("{path}: {source}")]
    Project {
        path: String,
        #[source]
        source: ProjectError,
    },
    /// An input that could not be read, named by its file.
    #[error("{0}")]
    Input(String),
}

/// `error` reading the input at `path`, the path named once.
fn input(path: &Path, error: impl Display) -> ProjectJobError {
    let (shown, reason) = (path.display().to_string(), error.to_string());
    ProjectJobError::Input(if reason.contains(&shown) {
        reason
    } else {
        format!("{shown}: {reason}")
    })
}

/// The job the project file at `project` describes, fitted with `options`, and where it
/// places its character and props: its inputs read from the asset folder `assets`, which the
/// project is in and its paths stay inside. The motions are named by their files, as the
/// plugin names them.
pub fn project_job(
    project: &Path,
    assets: &Path,
    options: FitOptions,
) -> Result<(Job, ScenePlacements), ProjectJobError> {
    let outside = || ProjectJobError::OutsideAssetFolder {
        project: project.display().to_string(),
        assets: assets.display().to_string(),
    };
    let (project_full, assets_full) = (
        project.canonicalize().map_err(|e| input(project, e))?,
        assets.canonicalize().map_err(|e| input(assets, e))?,
    );
    let relative = project_full
        .strip_prefix(&assets_full)
        .map_err(|_| outside())?;
    // Read to one byte past the most a project may hold, however the file grows meanwhile.
    let mut bytes = Vec::new();
    std::fs::File::open(project)
        .and_then(|file| file.take(MAX_PROJECT_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| input(project, e))?;
    if bytes.len() as u64 > MAX_PROJECT_BYTES {
        return Err(input(
            project,
            format!("more than the {MAX_PROJECT_BYTES} bytes a project file may hold"),
        ));
    }
    let inputs = read_project(&bytes, &AssetPath::from_path(relative)).map_err(|source| {
        ProjectJobError::Project {
            path: project.display().to_string(),
            source,
        }
    })?;
    let file = |path: &AssetPath| -> PathBuf { assets_full.join(path.path()) };
    let picture_at = |path: &AssetPath| {
        let path = file(path);
        read_picture(&path, &options.picture).map_err(|e| input(&path, e))
    };
    let template_at = |path: &AssetPath| {
        let path = file(path);
        load_template(&path, &TemplateOptions::default()).map_err(|e| input(&path, e))
    };
    let correspondences_of = |checked: &CheckedCorrespondences| {
        checked.try_map(
            |pairs| match pairs {
                Checked::File(path) => {
                    let path = file(path);
                    load_correspondences(&path).map_err(|e| input(&path, e))
                }
                Checked::Listed(set) => Ok(set.0.clone()),
            },
            |joints| match joints {
                Checked::File(path) => {
                    let path = file(path);
                    Annotation::load(&path)
                        .and_then(|annotation| annotation.body_points())
                        .map_err(|e| input(&path, e))
                }
                Checked::Listed(joints) => Ok(joints.0.clone()),
            },
        )
    };
    let motions_at = |paths: &[AssetPath]| {
        paths
            .iter()
            .map(|path| {
                let path = file(path);
                let motion =
                    Motion::load(&path, &MotionOptions::default()).map_err(|e| input(&path, e))?;
                let name = path
                    .file_stem()
                    .map_or_else(String::new, |s| s.to_string_lossy().into());
                Ok((name, motion))
            })
            .collect::<Result<Vec<_>, ProjectJobError>>()
    };
    let companions = inputs
        .companions
        .iter()
        .map(|companion| {
            Ok(CompanionJob {
                mask: picture_at(&companion.mask)?.to_luma8(),
                template: template_at(&companion.template)?,
                correspondences: correspondences_of(&companion.correspondences)?,
                motions: motions_at(&companion.motions)?,
            })
        })
        .collect::<Result<_, ProjectJobError>>()?;
    let placements = ScenePlacements {
        character: inputs.file.placement,
        props: inputs
            .file
            .props
            .iter()
            .map(|prop| prop.placement)
            .collect(),
        companions: (inputs.file.companions.iter())
            .map(|companion| companion.placement)
            .collect(),
    };
    let job = Job {
        picture: picture_at(&inputs.picture)?.to_rgba8(),
        mask: inputs
            .mask
            .try_map(|path| Ok::<_, ProjectJobError>(picture_at(path)?.to_luma8()))?,
        correspondences: correspondences_of(&inputs.correspondences)?,
        template: template_at(&inputs.template)?,
        pose: inputs.file.pose,
        parts: inputs
            .parts
            .iter()
            .map(|part| part.try_map(|mask| Ok::<_, ProjectJobError>(picture_at(mask)?.to_luma8())))
            .collect::<Result<_, _>>()?,
        paint: inputs.file.paint,
        options,
        motions: motions_at(&inputs.motions)?,
        companions,
        props: inputs
            .props
            .iter()
            .map(|(mask, template)| {
                Ok(PropJob {
                    mask: picture_at(mask)?.to_luma8(),
                    template: template_at(template)?,
                })
            })
            .collect::<Result<_, ProjectJobError>>()?,
        backdrop: inputs.file.backdrop,
    };
    Ok((job, placements))
}
