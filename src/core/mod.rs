//! The fitting core (no ECS): plain data in, plain data out. Each stage of the paper is a
//! function of its own, callable, testable and benchmarkable alone.
//!
//! So far: [`template`] (template characters from glTF), [`contour`] (the contour loop C,
//! §3), [`view`] (the fitting view), [`silhouette`] (the silhouette loop S, §3),
//! [`correspond`] (correspondences S′ and their checks, §4.1), [`fit::silhouette`]
//! (silhouette fitting, §4.1), [`fit::skin`] (§4.2), [`fit::skeleton`] (§4.3),
//! [`fit::thickness`] (§4.4) and [`raster`] (coverage of projected triangles); [`fit()`] runs
//! them all on a [`FitRequest`].

pub mod contour;
pub mod correspond;
pub mod fit;
pub mod metrics;
mod pipeline;
pub mod raster;
pub mod silhouette;
pub mod template;
pub mod view;

pub use pipeline::{Correspondence, FitError, FitRequest, FittedCharacter, StageTimings, fit};
