//! Live motion capture from the network, feeding a character's [`MotionStream`]:
//!
//! * [`vmc`]: the VMC protocol, OSC over UDP, as face and body trackers send it; the
//!   performer's skeleton is learned from the stream;
//! * [`bvh_tcp`]: BVH over TCP, as mocap suites broadcast it, on a hierarchy known
//!   beforehand.
//!
//! Each source reads on a small thread of its own, never in a frame ([`feed`]): the newest
//! frame wins, and the frame's systems hand it to the stream. A VMC source retargets its
//! frames there too, so that the frame has only to pose the joints. Whatever comes that is
//! not a frame is dropped and counted, never a panic; a sender that goes away is picked up
//! again when it comes back. The source's [`LiveStatus`] says how it goes, for the editor
//! and games to show.
//!
//! [`MotionStream`]: super::stream::MotionStream

pub mod bvh_tcp;
mod feed;
pub mod vmc;

pub use feed::READ_WAIT;

use bevy::prelude::*;

/// How a live source is doing: whether its sender is there, how many frames it has taken
/// and how much it dropped, and how many frames came in the last second.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct LiveStatus {
    pub connected: bool,
    pub frames: u64,
    pub dropped: u64,
    pub frames_per_second: f32,
    /// How many times the sender came (a connection was made, or a datagram came after a
    /// silence).
    pub connections: u64,
    /// What stops the stream from driving the character, where something does (a
    /// performer's skeleton without legs, say).
    pub problem: Option<String>,
}

/// Registers the systems that hand live sources' frames to their characters' streams.
pub(super) fn add_feeds(app: &mut App) {
    app.add_systems(
        Update,
        (bvh_tcp::feed_bvh_tcp_streams, vmc::feed_vmc_streams),
    );
}
