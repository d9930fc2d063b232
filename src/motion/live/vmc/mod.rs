//! The VMC protocol (OSC over UDP), what VSeeFace, Virtual Motion Capture, Waidayo and
//! other trackers send: each frame a bundle of the avatar's humanoid bones
//! (`/VMC/Ext/Bone/Pos`, by Unity name), its root (`/VMC/Ext/Root/Pos`), the sender's clock
//! (`/VMC/Ext/T`) and whether its avatar is loaded (`/VMC/Ext/OK`). Protocol:
//! <https://protocol.vmc.info/english>.
//!
//! A [`VmcSource`] listens on a UDP port, on a small thread of its own. Each datagram is
//! read whole or dropped ([`message`]): cut short, malformed or nested past reason, it is
//! counted in the [`LiveStatus`] and changes nothing. A datagram whose clock is not past
//! the newest seen came late or twice, and is dropped too (a clock gone back by more than
//! [`RESTARTED`] is a sender started again, and followed); a sender silent for [`SILENCE`]
//! is taken as gone, and whatever clock it comes back with is taken. A port is free again
//! [`READ_WAIT`] after its source is dropped.
//!
//! The bones make the performer's skeleton ([`performer`]), which the reading thread
//! retargets onto the source's [`StreamTarget`] by the same humanoid mapping as files, so
//! that the frame has only to pose the joints: the character's [`MotionStream`] is made
//! (and made again, should the avatar change) with the first frame of each skeleton.

mod message;
mod performer;
mod send;
mod unity;

pub use send::VmcEncoder;

use super::LiveStatus;
use super::feed::{Feed, FeedWriter, READ_WAIT};
use crate::motion::stream::{MotionStream, StreamPose, StreamRetargeting, StreamTarget};
use bevy::prelude::*;
use performer::{Performer, PerformerFrame};
use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The port a VMC performer (a tracker) sends to by default.
pub const DEFAULT_PORT: u16 = 39539;

/// How long a sender may be silent before it is taken as gone.
pub const SILENCE: Duration = Duration::from_secs(1);

/// How far a sender's clock may go back and still be its own, a datagram overtaken on the
/// way; farther back, the sender started again (or its clock wrapped), and is followed from
/// there.
pub const RESTARTED: f32 = 0.5;

/// A frame of the stream, retargeted onto the character on the reading thread; with the
/// retargeting it was made by (as it was made), for the character's stream to be made from
/// where the performer's skeleton is new. Every frame carries it: the newest frame wins, so
/// the first of a skeleton may never be taken.
struct VmcFrame {
    pose: StreamPose,
    generation: u64,
    retargeting: Arc<StreamRetargeting>,
}

/// Put on a character (its body entity, above its joints): the VMC stream sent to
/// `address` drives it.
#[derive(Component)]
#[require(LiveStatus)]
pub struct VmcSource {
    feed: Feed<VmcFrame>,
    address: SocketAddr,
    target: StreamTarget,
    /// The performer's skeleton whose stream the character has.
    driving: Option<u64>,
}

impl VmcSource {
    /// Listens at `address` (`0.0.0.0:39539` for trackers on other machines) for a stream
    /// to drive `target`; an error where the port cannot be had (another program listens
    /// there) or no thread can be started.
    pub fn listen(address: SocketAddr, target: StreamTarget) -> std::io::Result<Self> {
        let socket = UdpSocket::bind(address)?;
        socket.set_read_timeout(Some(READ_WAIT))?;
        let address = socket.local_addr()?;
        let mut receiver = Receiver {
            target: target.clone(),
            generation: None,
            usable: false,
            learned: None,
        };
        let feed = Feed::start(format!("VMC at {address}"), move |feed| {
            receiver.receive(&socket, &feed)
        })?;
        Ok(VmcSource {
            feed,
            address,
            target,
            driving: None,
        })
    }

    /// Where it listens (the port the system gave, where it was asked for port 0).
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Drives the character with `frame`, making its stream first where the performer's
    /// skeleton is new (or the stream was taken away: the new one carries on from where
    /// the performer is, the reading thread keeping the ground and start).
    fn drive(
        &mut self,
        frame: VmcFrame,
        stream: Option<Mut<MotionStream>>,
        insert: impl FnOnce(MotionStream),
    ) {
        let new = self.driving != Some(frame.generation);
        match stream {
            Some(mut stream) if !new => stream.push_posed(frame.pose),
            stream => {
                self.driving = Some(frame.generation);
                let retargeting = StreamRetargeting::clone(&frame.retargeting);
                let mut made = MotionStream::of(retargeting, &self.target.skeleton);
                made.push_posed(frame.pose);
                match stream {
                    Some(mut stream) => {
                        made.continue_from(&stream);
                        *stream = made;
                    }
                    None => insert(made),
                }
            }
        }
    }
}

/// The reading thread's side.
struct Receiver {
    target: StreamTarget,
    /// The performer's skeleton now, and whether it drives the character.
    generation: Option<u64>,
    usable: bool,
    /// The last skeleton's retargeting that did: kept through one that does not, so that
    /// the next carries on from its ground and start.
    learned: Option<Learned>,
}

/// The retargeting of a performer's skeleton, as it goes (its ground and start move on)
/// and as it was made (for the character's stream).
struct Learned {
    going: StreamRetargeting,
    made: Arc<StreamRetargeting>,
}

impl Receiver {
    /// Datagrams until the source is dropped.
    fn receive(&mut self, socket: &UdpSocket, feed: &FeedWriter<VmcFrame>) {
        let mut datagram = vec![0u8; 1 << 16];
        let mut performer = Performer::default();
        let mut newest_clock: Option<f32> = None;
        let mut last_heard: Option<Instant> = None;
        while !feed.stopped() {
            let size = match socket.recv_from(&mut datagram) {
                Ok((size, _)) => size,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    if last_heard.is_some_and(|heard| heard.elapsed() > SILENCE) {
                        feed.connected(false);
                    }
                    continue;
                }
                // Some systems report an earlier send's refusal on the next receive.
                Err(_) => continue,
            };
            let Some(updates) = message::read_packet(&datagram[..size]) else {
                feed.dropped();
                continue;
            };
            // Only VMC counts as the sender being there (not a port scanner's probe).
            let back_from_silence = last_heard.is_none_or(|heard| heard.elapsed() > SILENCE);
            last_heard = Some(Instant::now());
            feed.connected(true);
            let clock = updates.iter().find_map(|update| match update {
                message::Update::Time(t) => Some(*t),
                _ => None,
            });
            if let Some(clock) = clock {
                let late = newest_clock
                    .is_some_and(|newest| clock <= newest && newest - clock < RESTARTED);
                if late && !back_from_silence {
                    feed.dropped();
                    continue;
                }
                newest_clock = Some(clock);
            }
            if performer.apply(&updates)
                && let Some(frame) = performer.frame()
                && let Some(frame) = self.retarget(frame, feed)
            {
                feed.arrived(frame);
            }
        }
    }

    /// The performer's frame retargeted onto the character, learning the retargeting of a
    /// new skeleton first; `None` where the skeleton cannot drive the character (which the
    /// status says).
    fn retarget(&mut self, frame: PerformerFrame, feed: &FeedWriter<VmcFrame>) -> Option<VmcFrame> {
        let generation = frame.skeleton.generation;
        if self.generation != Some(generation) {
            self.generation = Some(generation);
            match self.target.retargeting(&frame.skeleton.joints) {
                Ok(mut going) => {
                    if let Some(old) = &self.learned {
                        going.continue_from(&old.going);
                    }
                    feed.problem(None);
                    let made = Arc::new(going.clone());
                    self.learned = Some(Learned { going, made });
                    self.usable = true;
                }
                Err(e) => {
                    feed.problem(Some(format!("the VMC performer's skeleton: {e}")));
                    self.usable = false;
                }
            }
        }
        let learned = self.learned.as_mut().filter(|_| self.usable)?;
        Some(VmcFrame {
            pose: learned.going.pose(&frame.poses),
            generation,
            retargeting: Arc::clone(&learned.made),
        })
    }
}

/// Hands each VMC source's newest frame to its character's stream (making the stream where
/// the performer's skeleton is new), and its status to its [`LiveStatus`].
pub(super) fn feed_vmc_streams(
    mut commands: Commands,
    mut sources: Query<(
        Entity,
        &mut VmcSource,
        Option<&mut MotionStream>,
        &mut LiveStatus,
    )>,
) {
    for (entity, mut source, stream, mut status) in &mut sources {
        if let Some(frame) = source.feed.take() {
            source.drive(frame, stream, |made| {
                commands.entity(entity).insert(made);
            });
        }
        source.feed.report(&mut status);
    }
}
