//! Fitting the template to the picture (§4): silhouette, skin (held inside the outline,
//! then unfolded), skeleton, thickness (each part's depth by what it is).

pub mod depth;
pub mod inside;
pub mod silhouette;
pub mod skeleton;
pub mod skin;
pub mod thickness;
pub mod unfold;
pub mod untangle;
