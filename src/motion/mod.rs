//! Motion capture: BVH files read into [`bvh::Motion`]s ([`asset`]: as Bevy assets), their
//! joints mapped onto a character's by body part ([`mapping`]), retargeted ([`retarget`]),
//! made Bevy animation clips ([`clip`]) and played ([`play`]); or fed live, frame by frame
//! ([`stream`]), from the network ([`live`]).

pub mod asset;
pub mod bvh;
pub mod clip;
pub mod live;
pub mod mapping;
pub mod play;
pub mod retarget;
pub mod stream;
