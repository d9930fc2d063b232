//! `compose`: a project's whole scene as one `.glb` — the character with its motions, its
//! props and, where the project asks for a backdrop, the room the picture shows (its wall and
//! floor, and the plain wall and ground around them) with the camera that sees it all as the
//! picture was drawn.

use super::{Failure, failed, file_stem, write_output};
use bevy_picture_character::{
    core::{FitOptions, job},
    export::model::scene_glb,
    plugin::project::{ProjectJobError, project_job},
};
use std::path::{Path, PathBuf};

/// Fits the project at `project` (its paths relative to it, inside `assets`) and writes its
/// scene to `out`.
pub fn compose(
    project: &Path,
    assets: Option<PathBuf>,
    out: &Path,
    force: bool,
) -> Result<(), Failure> {
    if out.exists() && !force {
        return Err(failed(out, "exists; pass --force to replace it"));
    }
    let assets = assets.unwrap_or_else(|| asset_folder(project));
    let (job, placements) =
        project_job(project, &assets, FitOptions::default()).map_err(|e| match e {
            ProjectJobError::OutsideAssetFolder { .. } => {
                Failure::Usage(format!("{e} (with --assets)"))
            }
            other => Failure::Input(other.to_string()),
        })?;
    let backdrop = job.backdrop;
    let finished = job::run(job).map_err(|e| failed(project, e))?;
    let glb = scene_glb(&file_stem(out), &finished, &placements).map_err(|e| failed(out, e))?;
    write_output(out, &glb, force)?;
    println!(
        "{}: the scene of {} ({}, {}{}, {}, {:.0} ms)",
        out.display(),
        project.display(),
        counted(1 + finished.companions.len(), "character"),
        counted(finished.props.len(), "prop"),
        if backdrop { ", the room" } else { "" },
        counted(
            finished.motions.len()
                + (finished.companions.iter())
                    .map(|companion| companion.motions.len())
                    .sum::<usize>(),
            "motion"
        ),
        finished.milliseconds()
    );
    Ok(())
}

/// `count` of `noun`, in the plural but for one.
fn counted(count: usize, noun: &str) -> String {
    match count {
        1 => format!("1 {noun}"),
        _ => format!("{count} {noun}s"),
    }
}

/// The asset folder a project's paths are relative to, where none is given: the nearest
/// folder above it named `assets` (as Bevy's is), or else the project's own.
fn asset_folder(project: &Path) -> PathBuf {
    let full = project
        .canonicalize()
        .unwrap_or_else(|_| project.to_path_buf());
    full.ancestors()
        .find(|folder| folder.file_name().is_some_and(|name| name == "assets"))
        .or(full.parent())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}
