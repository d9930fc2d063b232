//! What a live source's reading thread shares with the frame: the newest frame not yet
//! taken and the source's [`LiveStatus`]. The thread holds a [`FeedWriter`], the component a
//! [`Feed`]; dropping the component tells the thread to stop.

use super::LiveStatus;
use bevy::prelude::{DetectChangesMut, Mut};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

struct Shared<F> {
    newest: Option<F>,
    status: LiveStatus,
    /// When each of the last second's frames came.
    arrivals: VecDeque<Instant>,
}

impl<F> Shared<F> {
    /// Forgets the arrivals more than a second before `now`.
    fn forget_arrivals_before(&mut self, now: Instant) {
        while (self.arrivals.front()).is_some_and(|&at| now - at > Duration::from_secs(1)) {
            self.arrivals.pop_front();
        }
    }
}

/// How long a reading thread waits for bytes before it looks whether it should stop.
pub const READ_WAIT: Duration = Duration::from_millis(50);

fn lock<F>(shared: &Mutex<Shared<F>>) -> MutexGuard<'_, Shared<F>> {
    shared.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The frame's side of a live source.
pub(super) struct Feed<F> {
    shared: Arc<Mutex<Shared<F>>>,
    stop: Arc<AtomicBool>,
}

impl<F: Send + 'static> Feed<F> {
    /// Starts `read` on a thread named `name`, writing what it reads into the feed; an
    /// error where no thread can be started.
    pub fn start(
        name: String,
        read: impl FnOnce(FeedWriter<F>) + Send + 'static,
    ) -> std::io::Result<Self> {
        let shared = Arc::new(Mutex::new(Shared {
            newest: None,
            status: LiveStatus::default(),
            arrivals: VecDeque::new(),
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let writer = FeedWriter {
            shared: Arc::clone(&shared),
            stop: Arc::clone(&stop),
        };
        let on_fault = Arc::clone(&shared);
        std::thread::Builder::new().name(name).spawn(move || {
            // Should the reader meet a fault of its own, the source says so rather than go
            // quiet looking connected.
            if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read(writer))).is_err() {
                let status = &mut lock(&on_fault).status;
                status.connected = false;
                status.problem = Some("the source's reading thread stopped on a fault".into());
            }
        })?;
        Ok(Feed { shared, stop })
    }

    /// The newest frame not yet taken.
    pub fn take(&self) -> Option<F> {
        lock(&self.shared).newest.take()
    }

    /// The status now, into `status`.
    pub fn report(&self, status: &mut Mut<LiveStatus>) {
        let mut shared = lock(&self.shared);
        shared.forget_arrivals_before(Instant::now());
        shared.status.frames_per_second = shared.arrivals.len() as f32;
        status.set_if_neq(shared.status.clone());
    }
}

impl<F> Drop for Feed<F> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// The reading thread's side of a live source.
pub(super) struct FeedWriter<F> {
    shared: Arc<Mutex<Shared<F>>>,
    stop: Arc<AtomicBool>,
}

impl<F> FeedWriter<F> {
    /// Whether the source was dropped: the thread should end.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// A frame came: it is the newest.
    pub fn arrived(&self, frame: F) {
        let now = Instant::now();
        let mut shared = lock(&self.shared);
        shared.newest = Some(frame);
        shared.status.frames += 1;
        // Kept to a second's worth, however seldom the frame asks.
        shared.forget_arrivals_before(now);
        shared.arrivals.push_back(now);
    }

    /// Something came that is not a frame, or not one to take.
    pub fn dropped(&self) {
        lock(&self.shared).status.dropped += 1;
    }

    /// What stops the stream from driving the character, or that nothing does now.
    pub fn problem(&self, problem: Option<String>) {
        lock(&self.shared).status.problem = problem;
    }

    /// The sender is there, or has gone; its coming back counts a connection.
    pub fn connected(&self, connected: bool) {
        let status = &mut lock(&self.shared).status;
        if connected && !status.connected {
            status.connections += 1;
        }
        status.connected = connected;
    }
}
