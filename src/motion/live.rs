//! Live motion capture from the network, feeding a character's [`MotionStream`]: BVH over
//! TCP, as mocap suites broadcast it (Perception Neuron's Axis, Rokoko, and others). The
//! hierarchy is known beforehand — a `.bvh` file of the performer's skeleton, read as any
//! motion is — and the stream is one line of channel values per frame, in the hierarchy's
//! channel order (a line may begin with the sender's avatar index and name, and end with
//! `||`, as Axis sends them).
//!
//! A [`BvhTcpSource`] reads on a small thread of its own, never in a frame: it connects,
//! reads lines as they come, and parses each into a frame the hierarchy's way
//! ([`FrameLayout`]); the newest frame wins, and the frame system hands it to the stream.
//! A line that is not a frame (cut short, too long, not numbers, a number that is not
//! finite) is dropped and counted; a connection that ends or cannot be made is tried again
//! every [`RECONNECT_EVERY`]; the source's [`LiveStatus`] says how it goes. Dropping the
//! component stops the thread: within [`READ_WAIT`] while connected, within
//! [`CONNECT_WAIT`] and [`RECONNECT_EVERY`] while it tries to connect.

use super::bvh::{FrameLayout, JointPose, Motion, MotionJoint};
use super::stream::MotionStream;
use bevy::prelude::*;
use std::io::{ErrorKind, Read};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// How long the reading thread waits for bytes before it looks whether it should stop.
pub const READ_WAIT: Duration = Duration::from_millis(50);

/// How long a connection may take to be made, and how long after one fails or ends the
/// next is tried.
pub const CONNECT_WAIT: Duration = Duration::from_millis(500);
pub const RECONNECT_EVERY: Duration = Duration::from_millis(200);

/// The longest line read (bytes): a frame of a few hundred channels is a few kilobytes;
/// a longer line is dropped, not kept growing.
pub const MAX_LINE: usize = 64 << 10;

/// How a live source is doing: whether it is connected, how many frames it has taken and
/// how many lines it dropped, and how many frames came in the last second.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct LiveStatus {
    pub connected: bool,
    pub frames: u64,
    pub dropped: u64,
    pub frames_per_second: f32,
    /// How many times a connection was made.
    pub connections: u64,
}

/// What the reading thread shares with the frame: the newest frame not yet taken, and the
/// status.
#[derive(Default)]
struct Shared {
    newest: Option<Vec<JointPose>>,
    status: LiveStatus,
    /// When each of the last second's frames came.
    arrivals: std::collections::VecDeque<Instant>,
}

impl Shared {
    /// Forgets the arrivals more than a second before `now`.
    fn forget_arrivals_before(&mut self, now: Instant) {
        while (self.arrivals.front()).is_some_and(|&at| now - at > Duration::from_secs(1)) {
            self.arrivals.pop_front();
        }
    }
}

/// Put beside a character's [`MotionStream`] (made from the same hierarchy): frames of BVH
/// over TCP from `address` drive it.
#[derive(Component)]
#[require(LiveStatus)]
pub struct BvhTcpSource {
    shared: Arc<Mutex<Shared>>,
    stop: Arc<AtomicBool>,
}

impl BvhTcpSource {
    /// Starts reading frames of `hierarchy`'s skeleton from `address`, connecting (and
    /// reconnecting) on a thread of its own; an error where no thread can be started.
    pub fn connect(address: SocketAddr, hierarchy: &Motion) -> std::io::Result<Self> {
        let shared = Arc::new(Mutex::new(Shared::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let reader = Reader {
            joints: hierarchy.joints.clone(),
            layout: hierarchy.layout.clone(),
            shared: Arc::clone(&shared),
            stop: Arc::clone(&stop),
        };
        std::thread::Builder::new()
            .name(format!("BVH over TCP from {address}"))
            .spawn(move || reader.run(address))?;
        Ok(BvhTcpSource { shared, stop })
    }

    /// The newest frame not yet taken, and the status now.
    pub fn take(&self) -> (Option<Vec<JointPose>>, LiveStatus) {
        let mut shared = self.shared.lock().unwrap_or_else(PoisonError::into_inner);
        shared.forget_arrivals_before(Instant::now());
        shared.status.frames_per_second = shared.arrivals.len() as f32;
        (shared.newest.take(), shared.status.clone())
    }
}

impl Drop for BvhTcpSource {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// The reading thread's side.
struct Reader {
    joints: Vec<MotionJoint>,
    layout: FrameLayout,
    shared: Arc<Mutex<Shared>>,
    stop: Arc<AtomicBool>,
}

impl Reader {
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn shared(&self) -> std::sync::MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Connects to `address` and reads it until told to stop, connecting again whenever
    /// the connection ends.
    fn run(self, address: SocketAddr) {
        while !self.stopped() {
            let Ok(stream) = TcpStream::connect_timeout(&address, CONNECT_WAIT) else {
                std::thread::sleep(RECONNECT_EVERY);
                continue;
            };
            if stream.set_read_timeout(Some(READ_WAIT)).is_err() {
                continue;
            }
            {
                let mut shared = self.shared();
                shared.status.connected = true;
                shared.status.connections += 1;
            }
            self.read(stream);
            self.shared().status.connected = false;
            if !self.stopped() {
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
        while !self.stopped() {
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
                        self.shared().status.dropped += 1;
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
        let frame =
            channel_values(&text).and_then(|values| self.layout.frame(&self.joints, &values));
        let mut shared = self.shared();
        match frame {
            Some(frame) => {
                let now = Instant::now();
                shared.newest = Some(frame);
                shared.status.frames += 1;
                // Kept to a second's worth, however seldom the frame asks.
                shared.forget_arrivals_before(now);
                shared.arrivals.push_back(now);
            }
            None => shared.status.dropped += 1,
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

/// Hands each live source's newest frame to its character's stream, and its status to its
/// [`LiveStatus`].
pub(crate) fn feed_live_streams(
    mut sources: Query<(&BvhTcpSource, &mut MotionStream, &mut LiveStatus)>,
) {
    for (source, mut stream, mut status) in &mut sources {
        let (frame, now) = source.take();
        if let Some(frame) = frame {
            stream.push(frame);
        }
        status.set_if_neq(now);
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
