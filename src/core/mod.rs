//! The fitting core (no ECS): plain data in, plain data out. Each stage of the paper is a
//! function of its own, callable, testable and benchmarkable alone.
//!
//! So far: [`template`] (template characters from glTF), [`contour`] (the contour loop C,
//! §3), [`background`] (the character's coverage estimated where there is no mask), [`annotation`] (AnimatedDrawings' annotated 2D joints), [`humanoid`] (which joint of
//! a skeleton is which body part, from names in any common dialect), [`pose`] (pose
//! adjustment, §3), [`view`] (the fitting view), [`silhouette`] (the silhouette loop S, §3),
//! [`landmark`] (semantic landmarks and across-limb places, found alike on both loops),
//! [`correspond`] (correspondences S′ and their checks, §4.1), [`correspondence_file`]
//! (correspondences kept in RON), [`fit::silhouette`]
//! (silhouette fitting, §4.1), [`fit::skin`] (§4.2: the paper's scale-free energy, the
//! cotangent Laplacian or as-rigid-as-possible, chosen by [`FitOptions`]) and [`fit::inside`]
//! (rounds that hold the skin inside the outline), [`fit::skeleton`] (§4.3),
//! [`fit::thickness`] (§4.4), [`texture`] (§4.5: the picture as the fitted character's
//! texture), [`inpaint`] (the picture completed where the character was), [`prop`] (rigid props
//! fitted by their corners and placed beside the character), [`compose`] (where the
//! backdrop, the ground and the matching camera go), [`metrics`], [`overlay`] (a picture of
//! a fit), [`raster`] (coverage of projected triangles) and [`subdivide`] (denser templates); [`fit()`] runs the fitting
//! stages on a [`FitRequest`], and a [`FitSession`] keeps a fit ready for its
//! correspondences to be dragged ([`session`]).
//!
//! Where this departs from `DESIGN.md`: the skin system is assembled and analysed once per
//! constraint set but factored numerically up to [`fit::inside::ROUNDS`] + 1 times,
//! since vertices the first solve carries out of the outline are then held inside it (a
//! round that adds at most 150 holds to faer's simplicial factor updates the factor with
//! them instead); a drag
//! ([`FitSession::drag`]) still re-solves only the last factorisation, and then undoes the
//! folds again ([`fit::untangle`]). And its unknowns are complex (x + iy, one
//! per vertex, a Hermitian system) rather than real x and y apart: the same energy at half
//! the cost. On large meshes, where faer factors by supernodes, the crate solves with the
//! factor itself: kept in single precision and packed in the order the solves read it, its
//! elimination tree's independent subtrees on two threads (a re-solve in 13 ms at 163k
//! vertices and 22.6 ms at 290k, where faer's own solve took 90 ms).

pub mod annotation;
pub mod background;
mod buckets;
pub mod compose;
pub mod contour;
pub mod correspond;
pub mod correspondence_file;
pub mod fit;
pub mod humanoid;
pub mod inpaint;
pub mod landmark;
pub mod metrics;
pub mod overlay;
mod pipeline;
mod point_grid;
pub mod pose;
pub mod prop;
pub mod raster;
pub mod session;
pub mod silhouette;
pub mod subdivide;
pub mod template;
pub mod texture;
pub mod view;

pub use pipeline::{
    Correspondence, FitError, FitOptions, FitRequest, FittedCharacter, StageTimings, TemplatePoint,
    fit,
};
pub use session::FitSession;
