//! `fit`: the whole pipeline for one picture, or for a folder of drawings in parallel — the
//! template fitted (§3–4.4), the picture made its texture (§4.5), motions retargeted onto it,
//! and the character written as `.glb`, with the report's JSON and, on request, the skin
//! fit's problem for other solvers.

use super::{Failure, failed, file_stem, write_output};
use bevy_picture_character::{
    core::{
        CorrespondenceSource, FitOptions, FittedCharacter, MaskSource, PoseTurns,
        annotation::Annotation,
        correspondence_file::load_correspondences,
        job::{self, Job, JobError},
        metrics::FitFigures,
        picture::read_picture,
        solve::REGULARISATION,
        template::TemplateModel,
        texture::paint::TexturePaint,
    },
    export::{model::character_glb, report::FitReport},
    motion::bvh::Motion,
};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One picture to fit, where its coverage comes from, and how its correspondences are given:
/// a file of pairs in RON, AnimatedDrawings joints (`char_cfg.yaml`), or found.
pub struct Drawing {
    pub picture: PathBuf,
    pub mask: MaskSource<PathBuf>,
    pub correspondences: CorrespondenceSource<PathBuf, PathBuf>,
}

impl Drawing {
    /// An AnimatedDrawings folder: `texture.png`, with `char_cfg.yaml` and `mask.png` if
    /// there are (without joints, they are found in the outline); `None` for a folder
    /// without a picture.
    pub fn in_folder(folder: &Path) -> Option<Drawing> {
        let (picture, joints, mask) = (
            folder.join("texture.png"),
            folder.join("char_cfg.yaml"),
            folder.join("mask.png"),
        );
        picture.is_file().then(|| Drawing {
            picture,
            mask: if mask.is_file() {
                MaskSource::Image(mask)
            } else {
                MaskSource::Alpha
            },
            correspondences: if joints.is_file() {
                CorrespondenceSource::Joints(joints)
            } else {
                CorrespondenceSource::Automatic
            },
        })
    }
}

/// What every picture of a run shares: the template, the motions and how to fit.
pub struct Shared {
    pub template: TemplateModel,
    pub motions: Vec<(PathBuf, Motion)>,
    pub options: FitOptions,
}

/// Where one fit's results go.
pub struct Outputs {
    pub glb: PathBuf,
    pub report: Option<PathBuf>,
    pub problem: Option<PathBuf>,
    pub force: bool,
}

impl Outputs {
    /// Refuses (before any work) to replace a file that exists, unless forced.
    pub fn check(&self) -> Result<(), Failure> {
        for output in [Some(&self.glb), self.report.as_ref()]
            .into_iter()
            .flatten()
        {
            if output.exists() && !self.force {
                return Err(failed(output, "exists; pass --force to replace it"));
            }
        }
        Ok(())
    }
}

/// One drawing of a batch: its name and how its fit went.
pub type Outcome = (String, Result<Summary, Failure>);

/// One fit's figures, for the summary.
pub struct Summary {
    pub iou: f64,
    pub folded_fraction: f64,
    pub joint_error: Option<f64>,
    pub vertices: usize,
    pub milliseconds: f64,
}

/// Fits one drawing and writes its outputs.
pub fn fit_drawing(
    drawing: &Drawing,
    shared: &Shared,
    outputs: &Outputs,
) -> Result<Summary, Failure> {
    outputs.check()?;
    let picture_path = &drawing.picture;
    let limits = shared.options.picture;
    // The picture and its mask decoded on two threads (both at once in memory, each within
    // the picture limits).
    let (picture, mask) = rayon::join(
        || read_picture(picture_path, &limits),
        || {
            drawing.mask.try_map(|mask_path| {
                read_picture(mask_path, &limits)
                    .map(|mask| mask.to_luma8())
                    .map_err(|e| Failure::Input(e.to_string()))
            })
        },
    );
    let picture = picture
        .map_err(|e| Failure::Input(e.to_string()))?
        .to_rgba8();
    let mask = mask?;
    let correspondences = drawing.correspondences.try_map(
        |pairs| load_correspondences(pairs).map_err(|e| failed(pairs, e)),
        |joints| {
            Annotation::load(joints)
                .and_then(|a| a.body_points())
                .map_err(|e| failed(joints, e))
        },
    )?;
    let motions = shared
        .motions
        .iter()
        .map(|(path, motion)| (file_stem(path), motion.clone()))
        .collect();
    let finished = job::run(Job {
        picture,
        mask,
        correspondences,
        template: shared.template.clone(),
        pose: PoseTurns::default(),
        parts: Vec::new(),
        paint: TexturePaint::default(),
        options: shared.options,
        motions,
        companions: Vec::new(),
        props: Vec::new(),
        backdrop: false,
    })
    .map_err(|error| {
        // Each failure named by the file it came from.
        let path = match (&error, &drawing.mask) {
            (JobError::MaskSize { .. }, MaskSource::Image(mask_path)) => mask_path,
            (JobError::Motion { index, .. }, _) => &shared.motions[*index].0,
            _ => picture_path,
        };
        failed(path, error)
    })?;

    let out = &outputs.glb;
    let fitted = finished.fitted();
    // The figures are measured while the `.glb` is made (its texture compressed as PNG).
    let (glb, figures) = rayon::join(
        || character_glb(&file_stem(out), &finished),
        || FitFigures::measure(fitted, &finished.mask, finished.joints.as_ref()),
    );
    let glb = glb.map_err(|e| failed(out, e))?;
    write_output(out, &glb, outputs.force)?;
    if let Some(folder) = &outputs.problem {
        dump_problem(folder, fitted, outputs.force)?;
    }
    if let Some(report_path) = &outputs.report {
        let report = FitReport::new(&finished, &figures);
        let json = serde_json::to_vec_pretty(&report).map_err(|e| failed(report_path, e))?;
        write_output(report_path, &json, outputs.force)?;
    }
    Ok(Summary {
        iou: figures.iou,
        folded_fraction: figures.folded_fraction,
        joint_error: figures.joint_error,
        vertices: fitted.model.mesh.positions.len(),
        milliseconds: finished.milliseconds(),
    })
}

/// Fits every drawing folder in `folder` in parallel, each to `out/<name>.glb` with its
/// report beside it, with a progress bar; returns each folder's name and result, in order.
pub fn fit_batch(
    folder: &Path,
    shared: &Shared,
    out: &Path,
    force: bool,
) -> Result<Vec<Outcome>, Failure> {
    let mut drawings: Vec<(String, Drawing)> = std::fs::read_dir(folder)
        .map_err(|e| failed(folder, e))?
        .filter_map(|entry| {
            let path = entry.ok()?.path();
            Some((file_stem(&path), Drawing::in_folder(&path)?))
        })
        .collect();
    if drawings.is_empty() {
        return Err(failed(
            folder,
            "holds no drawing folders (each needs texture.png and char_cfg.yaml, and mask.png where the picture has no alpha)",
        ));
    }
    drawings.sort_by(|a, b| a.0.cmp(&b.0));
    std::fs::create_dir_all(out).map_err(|e| failed(out, e))?;
    let progress = ProgressBar::new(drawings.len() as u64).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} drawings fitted, {elapsed}")
            .expect("a valid template"),
    );
    let results = drawings
        .par_iter()
        .map(|(name, drawing)| {
            let outputs = Outputs {
                glb: out.join(format!("{name}.glb")),
                report: Some(out.join(format!("{name}.json"))),
                problem: None,
                force,
            };
            let result = fit_drawing(drawing, shared, &outputs);
            progress.inc(1);
            (name.clone(), result)
        })
        .collect();
    progress.finish_and_clear();
    Ok(results)
}

/// The summary table: one row a drawing.
pub fn summary_table(results: &[Outcome]) -> String {
    let width = results
        .iter()
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(4)
        .max(7);
    let mut table = format!(
        "{:width$}  {:>7}  {:>7}  {:>11}  {:>8}  {:>7}\n",
        "drawing", "IoU", "folded", "joint error", "vertices", "ms"
    );
    for (name, result) in results {
        table += &match result {
            Ok(s) => format!(
                "{name:width$}  {:>7.4}  {:>6.2}%  {:>11}  {:>8}  {:>7.0}\n",
                s.iou,
                s.folded_fraction * 100.0,
                s.joint_error
                    .map_or("-".to_string(), |e| format!("{:.2}%", e * 100.0)),
                s.vertices,
                s.milliseconds
            ),
            Err(Failure::Input(message) | Failure::Usage(message)) => {
                format!("{name:width$}  failed: {message}\n")
            }
        };
    }
    table
}

/// The skin fit's problem (§4.2) as the fit first posed it, before any vertex is held inside
/// the outline: the template after pose adjustment projected into the picture (x, y in
/// pixels, depth in pixels) as OBJ, with the bridges between touching pieces as its lines
/// (each a term |z_a − z_b|²), and as JSON the energy, the regularisation's weight and the
/// silhouette vertices pinned to their places on the contour (vertex indices from 0).
fn dump_problem(folder: &Path, fitted: &FittedCharacter, force: bool) -> Result<(), Failure> {
    #[derive(Serialize)]
    struct Constraints<'a> {
        energy: &'static str,
        regularisation: f64,
        pinned: &'a [u32],
        targets: Vec<[f32; 2]>,
    }
    std::fs::create_dir_all(folder).map_err(|e| failed(folder, e))?;
    let (obj_path, json_path) = (folder.join("mesh.obj"), folder.join("constraints.json"));
    for output in [&obj_path, &json_path] {
        if output.exists() && !force {
            return Err(failed(output, "exists; pass --force to replace it"));
        }
    }
    let mut obj = String::from("# the posed template in the fitting view: x, y, depth (pixels)\n");
    for &p in &fitted.posed.mesh.positions {
        let q = fitted.view.project(p);
        obj += &format!("v {} {} {}\n", q.x, q.y, q.z);
    }
    for t in &fitted.posed.mesh.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    for b in &fitted.posed.mesh.bridges {
        obj += &format!("l {} {}\n", b[0] + 1, b[1] + 1);
    }
    write_output(&obj_path, obj.as_bytes(), force)?;
    let constraints = Constraints {
        energy: FitOptions::default().energy.name(),
        regularisation: REGULARISATION,
        pinned: &fitted.silhouette.vertices,
        targets: fitted
            .silhouette_targets
            .iter()
            .map(|t| [t.x, t.y])
            .collect(),
    };
    let json = serde_json::to_vec_pretty(&constraints).map_err(|e| failed(&json_path, e))?;
    write_output(&json_path, &json, force)
}
