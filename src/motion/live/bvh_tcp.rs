//! BVH over TCP, as mocap suites broadcast it (Perception Neuron's Axis, Rokoko, and
//! others). The hierarchy is known beforehand — a `.bvh` file of the performer's skeleton,
//! read as any motion is — and the stream is one line of channel values per frame, in the
//! hierarchy's channel order (a line may begin with the sender's avatar index and name, and
//! end with `||`, as Axis sends them).
//!
//! A [`BvhTcpSource`] reads on a small thread of its own: it connects, reads lines as they
//! come, and parses each into a frame the hierarchy's way ([`FrameLayout`]). A line that is
//! not a frame (cut short, too long, not numbers, a number that is not finite) is dropped
//! and counted; a connection that ends or cannot be made is tried again every
//! [`RECONNECT_EVERY`]. Dropping the component stops the thread: within
//! [`super::READ_WAIT`] while connected, within [`CONNECT_WAIT`] and [`RECONNECT_EVERY`]
//! while it tries to connect.

use super::LiveStatus;
use super::feed::{Feed, FeedWriter, READ_WAIT};
use crate::motion::bvh::{FrameLayout, JointPose, Motion, MotionJoint};
use crate::motion::stream::MotionStream;
use bevy::prelude::*;
use std::io::{ErrorKind, Read};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

/// How long a connection may take to be made, and how long after one fails or ends the
/// next is tried.
pub const CONNECT_WAIT: Duration = Duration::from_millis(500);
pub const RECONNECT_EVERY: Duration = Duration::from_millis(200);

/// The longest line read (bytes): a frame of a few hundred channels is a few kilobytes;
/// a longer line is dropped, not kept growing.
pub const MAX_LINE: usize = 64 << 10;

/// Put beside a character's [`MotionStream`] (made from the same hierarchy): frames of BVH
/// over TCP from `address` drive it.
#[derive(Component)]
#[require(LiveStatus)]
pub struct BvhTcpSource {
    feed: Feed<Vec<JointPose>>,
}

impl BvhTcpSource {
    /// Starts reading frames of `hierarchy`'s skeleton from `address`, connecting (and
    /// reconnecting) on a thread of its own; an error where no thread can be started.
    pub fn connect(address: SocketAddr, hierarchy: &Motion) -> std::io::Result<Self> {
        let joints = hierarchy.joints.clone();
        let layout = hierarchy.layout.clone();
        let feed = Feed::start(format!("BVH over TCP from {address}"), move |feed| {
            Reader {
                joints,
                layout,
                feed,
            }
            .run(address)
        })?;
        Ok(BvhTcpSource { feed })
    }
}

/// The reading thread's side.
struct Reader {
    joints: Vec<MotionJoint>,
    layout: FrameLayout,
    feed: FeedWriter<Vec<JointPose>>,
}

impl Reader {
    /// Connects to `address` and reads it until told to stop, connecting again whenever
    /// the connection ends.
    fn run(self, address: SocketAddr) {
        while !self.feed.stopped() {
            let Ok(stream) = TcpStream::connect_timeout(&address, CONNECT_WAIT) else {
                std::thread::sleep(RECONNECT_EVERY);
                continue;
            };
            if stream.set_read_timeout(Some(READ_WAIT)).is_err() {
                continue;
            }
            self.feed.connected(true);
            self.read(stream);
            self.feed.connected(false);
            if !self.feed.stopped() {
                std::thread::sleep(RECONNECT_EVERY);
            }
        }
    }

    /// Reads lines from `stream` until it ends, fails or the source is stopped.
    fn read(&self, mut stream: TcpStream) {
        let mut line: Vec<u8> = Vec::new();
        // Whether the line being read has grown past the longest kept: it is skipped to
        // its end.
        let mut overlong = false;
        let mut chunk = [0u8; 8192];
        while !self.feed.stopped() {
            let read = match stream.read(&mut chunk) {
                Ok(0) => return,
                Ok(read) => read,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    continue;
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(_) => return,
            };
            for &byte in &chunk[..read] {
                if byte == b'\n' {
                    if overlong {
                        self.feed.dropped();
                    } else {
                        self.take_line(&line);
                    }
                    line.clear();
                    overlong = false;
                } else if line.len() < MAX_LINE {
                    line.push(byte);
                } else {
                    overlong = true;
                }
            }
        }
    }

    /// One line of the stream: a frame, newest of all, or dropped and counted. Blank lines
    /// (a sender's keep-alive) are neither.
    fn take_line(&self, line: &[u8]) {
        let text = String::from_utf8_lossy(line);
        if text.trim().is_empty() {
            return;
        }
        match channel_values(&text).and_then(|values| self.layout.frame(&self.joints, &values)) {
            Some(frame) => self.feed.arrived(frame),
            None => self.feed.dropped(),
        }
    }
}

/// The channel values of one line: the numbers after the last word that is not one (the
/// sender's avatar name, where it puts one), a closing `||` left out. `None` where a value
/// is not a number at all.
fn channel_values(line: &str) -> Option<Vec<f32>> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let words = match words.split_last() {
        Some((&"||", rest)) => rest,
        _ => &words[..],
    };
    let first = words
        .iter()
        .rposition(|word| word.parse::<f32>().is_err())
        .map_or(0, |last_word| last_word + 1);
    // A name may stand only before the values, and only as the sender's avatar: after its
    // index, first on the line.
    if first > 2 {
        return None;
    }
    words[first..]
        .iter()
        .map(|word| word.parse().ok())
        .collect()
}

/// Hands each BVH-over-TCP source's newest frame to its character's stream, and its status
/// to its [`LiveStatus`].
pub(super) fn feed_bvh_tcp_streams(
    mut sources: Query<(&BvhTcpSource, &mut MotionStream, &mut LiveStatus)>,
) {
    for (source, mut stream, mut status) in &mut sources {
        if let Some(frame) = source.feed.take() {
            stream.push(frame);
        }
        source.feed.report(&mut status);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_its_numbers_after_the_senders_name() {
        assert_eq!(channel_values("1 2.5 -3"), Some(vec![1.0, 2.5, -3.0]));
        assert_eq!(
            channel_values("0 Avatar00 1 2 3 ||"),
            Some(vec![1.0, 2.0, 3.0])
        );
        assert_eq!(channel_values("1 2 three 4 5"), None);
        assert_eq!(channel_values("1 2 3 four"), None);
        // Not finite is a number here; the layout refuses it.
        assert_eq!(channel_values("NaN 1").map(|v| v.len()), Some(2));
    }
}
