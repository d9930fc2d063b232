//! Fitting the template to the picture (§4): silhouette, skin, skeleton, thickness.

pub mod silhouette;
pub mod skeleton;
pub mod skin;
pub mod thickness;
