//! Writing what the project makes into files other tools read: [`glb`] lays a model out as
//! glTF binary; [`model`] makes a fitted character, its texture and its motions such a
//! model (a finished job's character as a `.glb`: [`model::character_glb`]; its whole scene,
//! the room and the matching camera with it: [`model::scene_glb`]), the well-seen colours
//! of its sides baked in ([`bake`]); [`report`] gives a fit's figures and timings as JSON.

pub mod bake;
pub mod glb;
pub mod model;
pub mod report;
