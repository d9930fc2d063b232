//! One case run under guard: on a thread of its own, its panics caught, its time and its
//! memory bounded.
//!
//! The memory is counted by [`BoundedAllocator`], which a program that runs cases installs as
//! its global allocator: on the case's thread it adds up what is allocated and freed, and an
//! allocation that would take the case over its limit is refused. (Only that thread's: the
//! readers start none of their own.) A refused allocation ends the process — Rust's
//! allocation-failure handler aborts, unless the reader asked with `try_reserve` and takes
//! the error — so the allocator first says which case asked and for how much; cases are
//! made from their numbers, so the one named can be made again (`--first N --write`). A
//! case that overflows its stack (nesting too deep) ends the process too, and the
//! runtime's message names the case's thread. Cases run on 8 MiB stacks, the main
//! thread's; Bevy's task threads have less, which the readers' nesting limits allow for.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The system's allocator, counting on the threads that run cases.
pub struct BoundedAllocator;

thread_local! {
    /// The bytes this thread may still allocate; `None` on a thread that runs no case.
    static ALLOWANCE: Cell<Option<isize>> = const { Cell::new(None) };
    /// The most it had allocated at once.
    static PEAK: Cell<isize> = const { Cell::new(0) };
    static LIMIT: Cell<isize> = const { Cell::new(0) };
    /// The case's name, for the message when it is refused (fixed-size: the allocator must
    /// not allocate to report).
    static CASE: Cell<[u8; 64]> = const { Cell::new([0; 64]) };
}

// SAFETY: every call is passed to `System` unchanged, except that one which would exceed the
// allowance returns null, which `GlobalAlloc` allows for any allocation that fails.
unsafe impl GlobalAlloc for BoundedAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !take(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: the caller's layout, passed on.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !take(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        give_back(layout.size());
        // SAFETY: `ptr` was allocated by `System` with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let (old_size, growth) = (layout.size(), new_size.saturating_sub(layout.size()));
        if !take(growth) {
            return std::ptr::null_mut();
        }
        // SAFETY: as above.
        let moved = unsafe { System.realloc(ptr, layout, new_size) };
        if moved.is_null() {
            // The block is as it was: what was taken for it goes back.
            give_back(growth);
        } else {
            give_back(old_size.saturating_sub(new_size));
        }
        moved
    }
}

/// Takes `size` bytes from this thread's allowance; false, having said so, if it has not
/// that much left.
fn take(size: usize) -> bool {
    let Ok(Some(left)) = ALLOWANCE.try_with(Cell::get) else {
        return true;
    };
    let left = left - size as isize;
    if left < 0 {
        refuse(size);
        return false;
    }
    ALLOWANCE.set(Some(left));
    PEAK.set(PEAK.get().max(LIMIT.get() - left));
    true
}

/// Returns `size` bytes to this thread's allowance, which never grows past the limit (the
/// case may free what it was given, not allocated).
fn give_back(size: usize) {
    if let Ok(Some(left)) = ALLOWANCE.try_with(Cell::get) {
        ALLOWANCE.set(Some((left + size as isize).min(LIMIT.get())));
    }
}

/// Says, without allocating, which case asked for more than it may have.
fn refuse(size: usize) {
    let case = CASE.get();
    let name = &case[..case.iter().position(|&b| b == 0).unwrap_or(case.len())];
    let mut message = [0u8; 192];
    let mut cursor = std::io::Cursor::new(&mut message[..]);
    let _ = writeln!(
        cursor,
        "fuzz case {} asked for {size} bytes, over its limit of {} (refused: the process ends)",
        std::str::from_utf8(name).unwrap_or("?"),
        LIMIT.get()
    );
    let written = cursor.position() as usize;
    // Straight to the standard error's descriptor: `std::io::stderr` takes a lock this
    // thread may hold already (an allocation inside `eprintln!`).
    let mut stderr = std::mem::ManuallyDrop::new(
        // SAFETY: descriptor 2 is open for the process's life and is not closed here (the
        // file is never dropped).
        unsafe { <std::fs::File as std::os::fd::FromRawFd>::from_raw_fd(2) },
    );
    let _ = stderr.write_all(&message[..written]);
}

thread_local! {
    /// The first panic on this thread while it ran a case, even one the reader caught.
    static PANIC: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Installs, once, a panic hook that notes each panic on a case's thread (for
/// [`Guarded::PanickedInside`]) before the usual report: a reader that catches a
/// dependency's panic answers cleanly, but the panic is a fault all the same.
fn note_panics() {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let report = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if ALLOWANCE.try_with(Cell::get).is_ok_and(|a| a.is_some()) {
                let message = info.to_string();
                let _ = PANIC.try_with(|p| {
                    p.borrow_mut().get_or_insert(message);
                });
            }
            report(info);
        }));
    });
}

/// What a case did under guard.
#[derive(Debug)]
pub enum Guarded<T> {
    /// It returned, having allocated at most `peak_bytes` at once, in `time`.
    Returned {
        value: T,
        peak_bytes: usize,
        time: Duration,
    },
    /// It panicked, with this message.
    Panicked(String),
    /// It returned, but something in it panicked on the way (and was caught inside).
    PanickedInside(String),
    /// It was still running at its time limit (its thread is left to finish or not).
    TimedOut,
    /// Its thread could not be started (the system's threads or memory ran out).
    NotStarted(String),
}

/// Runs `case`, named `name`, on a thread of its own with `memory` bytes to allocate and
/// `time` to finish in.
pub fn run_guarded<T: Send + 'static>(
    name: &str,
    memory: usize,
    time: Duration,
    case: impl FnOnce() -> T + Send + 'static,
) -> Guarded<T> {
    note_panics();
    let (sender, receiver) = mpsc::channel();
    let mut label = [0u8; 64];
    let mut end = name.len().min(63);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    label[..end].copy_from_slice(&name.as_bytes()[..end]);
    let spawned = std::thread::Builder::new()
        .name(name.into())
        .stack_size(8 << 20)
        .spawn(move || {
            CASE.set(label);
            LIMIT.set(memory as isize);
            PEAK.set(0);
            ALLOWANCE.set(Some(memory as isize));
            let start = Instant::now();
            let result = catch_unwind(AssertUnwindSafe(case));
            let (peak, time) = (PEAK.get() as usize, start.elapsed());
            ALLOWANCE.set(None);
            let inside = PANIC.with(|p| p.borrow_mut().take());
            // What the case returned is dropped outside its allowance, as the receiver's.
            let _ = sender.send((result, inside, peak, time));
        });
    if let Err(error) = spawned {
        return Guarded::NotStarted(error.to_string());
    }
    match receiver.recv_timeout(time) {
        Ok((Ok(_), Some(inside), ..)) => Guarded::PanickedInside(inside),
        Ok((Ok(value), None, peak_bytes, time)) => Guarded::Returned {
            value,
            peak_bytes,
            time,
        },
        Ok((Err(payload), ..)) => Guarded::Panicked(
            payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into()),
        ),
        Err(_) => Guarded::TimedOut,
    }
}
