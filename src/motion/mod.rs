//! Motion capture: BVH files read into [`bvh::Motion`]s, to be retargeted onto a fitted
//! character's skeleton and played through Bevy's animation.

pub mod asset;
pub mod bvh;
pub mod clip;
pub mod mapping;
pub mod play;
pub mod retarget;
