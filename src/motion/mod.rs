//! Motion capture: BVH files read into [`bvh::Motion`]s ([`asset`]: as Bevy assets), their
//! joints mapped onto a character's by body part ([`mapping`]), retargeted ([`retarget`]),
//! made Bevy animation clips ([`clip`]) and played ([`play`]); or fed live, frame by frame
//! ([`stream`]), from the network ([`live`]), and recorded ([`record`]) as BVH
//! ([`bvh_writer`]).

pub mod asset;
pub mod bvh;
pub mod bvh_writer;
pub mod clip;
pub mod live;
pub mod mapping;
pub mod play;
pub mod record;
pub mod retarget;
pub mod stream;
