//! Live motion capture over the network, on loopback only (127.0.0.1): a sender thread plays
//! the project's walk as BVH over TCP, one line a frame, to a character's
//! [`BvhTcpSource`]. Each test sends a bounded number of lines and waits a bounded time.

use crate::common::{asset_dir, spawn_joints};
use crate::motion_retarget::{Walk, assert_posed_as_the_clip, walk_on_the_mannequin};
use bevy::prelude::*;
use bevy_picture_character::{
    defaults::paths,
    motion::{
        live::{
            LiveStatus,
            bvh_tcp::{BvhTcpSource, MAX_LINE},
        },
        stream::{MotionStream, MotionStreamPlugin},
    },
};
use std::io::Write;
use std::net::{SocketAddr, TcpListener};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The longest any test waits for what it sent to arrive.
pub(crate) const PATIENCE: Duration = Duration::from_secs(10);

/// The walk's frame rows as its file holds them, one per frame.
fn walk_rows() -> Vec<String> {
    let text = std::fs::read_to_string(asset_dir().join(paths::WALK)).unwrap();
    let mut lines = text.lines();
    lines.by_ref().find(|line| line.starts_with("Frame Time:"));
    lines.map(str::to_owned).collect()
}

/// A sender on a loopback port: for each session it is handed (a receiver of lines, ended
/// when the sender of lines is dropped), it takes one connection and writes the lines as
/// they come, then closes it.
fn sender(sessions: Vec<mpsc::Receiver<String>>) -> (SocketAddr, JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    let thread = std::thread::spawn(move || {
        for lines in sessions {
            let (mut connection, _) = listener.accept().unwrap();
            for line in lines {
                if connection.write_all(line.as_bytes()).is_err() {
                    break;
                }
            }
        }
    });
    (address, thread)
}

/// An app posing the mannequin's joints from a stream of the walk's hierarchy, fed from
/// `address`; the character and its joints.
fn streamed_character(walk: &Walk, address: SocketAddr) -> (App, Entity, Vec<Entity>) {
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, MotionStreamPlugin));
    let world = app.world_mut();
    let character = world
        .spawn((
            MotionStream::new(&walk.motion.joints, skeleton, &walk.map).unwrap(),
            BvhTcpSource::connect(address, &walk.motion).unwrap(),
        ))
        .id();
    let joints = spawn_joints(world, skeleton, character);
    (app, character, joints)
}

/// Updates `app` until `done` says its character's status is as awaited, for at most
/// [`PATIENCE`].
pub(crate) fn update_until(
    app: &mut App,
    character: Entity,
    done: impl Fn(&LiveStatus) -> bool,
) -> LiveStatus {
    let started = Instant::now();
    loop {
        app.update();
        let status = app.world().get::<LiveStatus>(character).unwrap().clone();
        if done(&status) || started.elapsed() > PATIENCE {
            return status;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn streamed_frames_pose_the_joints_as_the_files_frames_do() {
    let walk = walk_on_the_mannequin();
    let rows = walk_rows();
    let (lines, session) = mpsc::channel();
    let (address, thread) = sender(vec![session]);
    let (mut app, character, joints) = streamed_character(&walk, address);
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    for (sent, frame) in [10usize, 3, 47, 20].into_iter().enumerate() {
        // As Axis sends them: the avatar's index and name first, `||` last.
        lines
            .send(format!("0 Avatar00 {} ||\n", rows[frame]))
            .unwrap();
        let status = update_until(&mut app, character, |s| s.frames == sent as u64 + 1);
        assert_eq!(status.frames, sent as u64 + 1, "{status:?}");
        // The frame that brought it in handed it over; the next poses the joints with it.
        app.update();
        assert_posed_as_the_clip(app.world(), &joints, skeleton, &walk.moved, (10, frame));
    }
    let status = app.world().get::<LiveStatus>(character).unwrap();
    assert!(status.connected && status.dropped == 0, "{status:?}");
    drop(lines);
    thread.join().unwrap();
}

/// A small seeded generator of the network's misdeeds, so that every run sends the same.
pub(crate) struct Corruptions(pub u64);

impl Corruptions {
    pub(crate) fn next(&mut self, below: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) % below as u64) as usize
    }
}

#[test]
fn lines_cut_short_garbled_or_too_long_are_dropped_and_counted_and_the_rest_taken() {
    let walk = walk_on_the_mannequin();
    let rows = walk_rows();
    let (lines, session) = mpsc::channel();
    let (address, thread) = sender(vec![session]);
    let (mut app, character, _) = streamed_character(&walk, address);
    let mut random = Corruptions(2026);
    let (mut good, mut bad) = (0u64, 0u64);
    for i in 0..300 {
        let row = &rows[random.next(rows.len())];
        let words: Vec<&str> = row.split_whitespace().collect();
        let line = match random.next(8) {
            // Cut short, at a random word.
            0 => words[..random.next(words.len())].join(" "),
            // A word garbled in the middle of the values.
            1 => {
                let mut garbled = words.clone();
                let at = 3 + random.next(words.len() - 3);
                garbled[at] = "1.2.3";
                garbled.join(" ")
            }
            // A value that is not finite.
            2 => {
                let mut infinite = words.clone();
                infinite[random.next(words.len())] = "inf";
                infinite.join(" ")
            }
            // Far longer than any frame.
            3 if i % 50 == 0 => "7 ".repeat(MAX_LINE),
            // Sent twice, or as it is.
            _ => row.clone(),
        };
        if line.trim().is_empty() {
            continue;
        }
        let is_frame = line == *row;
        let copies = if is_frame && random.next(4) == 0 {
            2
        } else {
            1
        };
        for _ in 0..copies {
            lines.send(format!("{line}\n")).unwrap();
            if is_frame {
                good += 1;
            } else {
                bad += 1;
            }
        }
    }
    // Blank lines are neither.
    lines.send("\n\n".into()).unwrap();
    let status = update_until(&mut app, character, |s| s.frames + s.dropped >= good + bad);
    eprintln!("{good} frames and {bad} bad lines sent: {status:?}");
    assert_eq!((status.frames, status.dropped), (good, bad));
    assert!(bad > 50 && good > 100);
    drop(lines);
    thread.join().unwrap();
}

#[test]
fn a_stream_that_stops_is_followed_again_when_its_sender_comes_back() {
    let walk = walk_on_the_mannequin();
    let rows = walk_rows();
    let (first, first_session) = mpsc::channel();
    let (second, second_session) = mpsc::channel();
    let (address, thread) = sender(vec![first_session, second_session]);
    let (mut app, character, _) = streamed_character(&walk, address);
    for row in &rows[..3] {
        first.send(format!("{row}\n")).unwrap();
    }
    let status = update_until(&mut app, character, |s| s.frames == 3);
    assert!(status.connected && status.frames == 3, "{status:?}");
    // The sender goes away: the source says so, and keeps trying.
    drop(first);
    let status = update_until(&mut app, character, |s| s.connections == 2);
    assert_eq!(status.connections, 2, "{status:?}");
    for row in &rows[3..6] {
        second.send(format!("{row}\n")).unwrap();
    }
    let status = update_until(&mut app, character, |s| s.frames == 6);
    assert!(status.connected && status.frames == 6, "{status:?}");
    drop(second);
    let status = update_until(&mut app, character, |s| !s.connected);
    assert!(!status.connected, "{status:?}");
    thread.join().unwrap();
}
