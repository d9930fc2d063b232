//! A fit's figures and timings as JSON, the stable interface tools read (the command-line
//! tool's `--report`): keys are added, never renamed or removed.

use crate::core::annotation::animated_drawings_name;
use crate::core::body::Body;
use crate::core::job::FinishedJob;
use crate::core::metrics::FitFigures;
use crate::core::texture::{PSNR_CAP_DB, texture_psnr};
use serde::Serialize;
use std::collections::BTreeMap;

/// The report of one fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    pub vertices: usize,
    pub triangles: usize,
    pub silhouette_iou: f64,
    pub silhouette_bound_iou: f64,
    pub folded_triangles: usize,
    pub folded_fraction: f64,
    pub joints_inside_mask: Option<f64>,
    /// `None` without annotated joints.
    pub joint_error_rel: Option<f64>,
    /// The front view against the picture, over the pixels inside both the mask and the
    /// fitted character; an exact match is the cap (JSON has no infinity).
    pub texture_psnr_db: f64,
    pub timings_ms: ReportTimings,
    /// The joints found in the outline, under AnimatedDrawings' names (`hip`, `torso`,
    /// `neck`, `left_shoulder` …), where the correspondences were automatic.
    pub estimated_joints: Option<BTreeMap<&'static str, ReportJoint>>,
}

/// A joint found in the outline: where (picture pixels, y down) and how sure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReportJoint {
    pub x: f32,
    pub y: f32,
    pub confidence: f32,
}

/// Each stage's milliseconds as the report names them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReportTimings {
    pub contour: f64,
    /// Recognising the body, posing it and the silhouette loop.
    pub silhouette: f64,
    /// Placing the correspondences and spreading the silhouette along the contour.
    pub correspond: f64,
    pub factor: f64,
    /// One re-solve after the factorisation: the cost of a drag update.
    pub solve: f64,
    pub unfold: f64,
    pub skeleton: f64,
    pub thickness: f64,
    pub texture: f64,
    pub total: f64,
}

impl FitReport {
    /// The report of `job`, whose fit measured `figures` against its mask and joints
    /// ([`FitFigures::measure`]); its texture is measured against its picture here.
    pub fn new(job: &FinishedJob, figures: &FitFigures) -> FitReport {
        let fitted = job.fitted();
        let psnr = texture_psnr(&job.picture, &job.mask, fitted, &job.texture);
        let t = &fitted.timings;
        let four_legged = fitted.body.as_ref().is_some_and(Body::is_four_legged);
        FitReport {
            vertices: fitted.model.mesh.positions.len(),
            triangles: fitted.model.mesh.triangles.len(),
            silhouette_iou: figures.iou,
            silhouette_bound_iou: figures.bound_iou,
            folded_triangles: figures.folded_triangles,
            folded_fraction: figures.folded_fraction,
            joints_inside_mask: figures.joints_inside,
            joint_error_rel: figures.joint_error,
            texture_psnr_db: psnr.min(PSNR_CAP_DB),
            timings_ms: ReportTimings {
                contour: t.contour,
                silhouette: t.pose + t.silhouette,
                correspond: t.correspond + t.silhouette_fit,
                factor: t.factor,
                solve: t.solve,
                unfold: t.unfold,
                skeleton: t.skeleton,
                thickness: t.thickness,
                texture: job.texture_ms,
                total: job.milliseconds(),
            },
            estimated_joints: job.estimate.as_ref().map(|estimate| {
                estimate
                    .joints
                    .iter()
                    .filter_map(|(&joint, found)| {
                        let name = animated_drawings_name(joint, four_legged)?;
                        let (x, y) = (found.position.x, found.position.y);
                        let confidence = found.confidence;
                        Some((name, ReportJoint { x, y, confidence }))
                    })
                    .collect()
            }),
        }
    }
}
