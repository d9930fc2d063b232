//! The fitting core, without the ECS: plain data in, plain data out. Each stage of the paper
//! is a function of its own, callable, testable and benchmarkable alone.
//!
//! * What a fit is asked and gives: [`request`] ([`FitRequest`], [`FitOptions`], the sources a
//!   job names its inputs by: [`MaskSource`], [`CorrespondenceSource`]) and [`fitted`]
//!   ([`FittedCharacter`], [`StageTimings`], [`FitError`]).
//! * The driver: a [`FitSession`] runs every stage and keeps the factored skin system, so
//!   that moved correspondences re-solve in milliseconds ([`session`]; [`fit()`] is a first
//!   fit alone). A whole [`job`] (the coverage found, the fit, its texture, the motions
//!   retargeted, the props, the backdrop) is what every front end runs.
//! * The stages, in order: [`template`] (templates from glTF), [`mask`], [`background`] and
//!   [`contour`] (the character's coverage and its contour loop C, §3), [`annotation`]
//!   (AnimatedDrawings' joints) and [`stick_figure`] (the same joints found in the outline
//!   alone), [`body`] (the template's body plan: which joint is which part, on two legs or four) and [`pose`]
//!   (pose adjustment, §3), [`view`] (the fitting view), [`silhouette`] (the silhouette loop S),
//!   [`landmark`] and [`correspond`] (correspondences S′, §4.1), [`part`] (limbs drawn in
//!   front of the body, each fitted to its own contour, §3), [`deform`] (§4.1–4.4,
//!   silhouette, skin, skeleton, thickness; each part's depth by what it is), [`texture`]
//!   (§4.5), [`prop`] (rigid props), [`inpaint`] and [`compose`] (the picture behind them,
//!   and where everything stands).
//! * Below the stages: [`solve`] (quadratic energies and their sparse solves), [`geometry`]
//!   (triangles in the picture plane), [`raster`] (coverage of projected triangles).
//! * Around them: [`correspondence_file`] (correspondences kept in RON), [`metrics`] and
//!   [`overlay`] (how good a fit is, and a picture of it), [`subdivide`] (denser templates).

pub mod annotation;
pub mod atomic_file;
pub mod background;
pub mod body;
mod buckets;
pub mod compose;
pub mod contour;
pub mod correspond;
pub mod correspondence_file;
pub mod deform;
pub mod fitted;
pub mod geometry;
pub mod horizon;

pub mod inpaint;
pub mod job;
pub mod landmark;
pub mod mask;
pub mod metrics;
pub mod overlay;
pub mod part;
pub mod picture;
mod point_grid;
pub mod pose;
pub mod prop;
pub mod raster;
mod regions;
pub mod request;
pub mod room;
pub mod session;
pub mod silhouette;
pub mod solve;
pub mod standing;
pub mod stick_figure;
pub mod subdivide;
pub mod template;
pub mod texture;
pub mod view;

pub use fitted::{FitError, FittedCharacter, StageTimings};
pub use pose::PoseTurns;
pub use request::{
    Correspondence, CorrespondenceSource, FitOptions, FitRequest, MaskSource, OffOutline,
    PartSource, PosedTo, TemplatePoint,
};
pub use session::{FitSession, Refit, fit};
