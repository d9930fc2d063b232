//! Live motion capture over the VMC protocol, on loopback only (127.0.0.1): a UDP socket
//! plays the project's walk as a tracker sends its performer, one bundle a frame, to a
//! character's [`VmcSource`], which learns the performer's skeleton from the bones and
//! retargets it onto the mannequin. Each test sends a bounded number of datagrams and waits
//! a bounded time.

use crate::common::spawn_joints;
use crate::motion_live::{Corruptions, update_until};
use crate::motion_retarget::{Walk, assert_posed_as_the_clip, walk_on_the_mannequin};
use bevy::prelude::*;
use bevy_picture_character::motion::{
    bvh::JointPose,
    live::{
        LiveStatus,
        vmc::{SILENCE, VmcEncoder, VmcSource},
    },
    mapping::JointMapOverrides,
    stream::{MotionStream, MotionStreamPlugin, StreamTarget},
};
use std::net::{SocketAddr, UdpSocket};

/// An app posing the mannequin's joints from a VMC source on a loopback port; the
/// character, its joints and the port's address.
fn vmc_character(walk: &Walk) -> (App, Entity, Vec<Entity>, SocketAddr) {
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    let target = StreamTarget {
        skeleton: skeleton.clone(),
        skin: walk.template.skin.clone(),
        overrides: JointMapOverrides::default(),
    };
    let source = VmcSource::listen(SocketAddr::from(([127, 0, 0, 1], 0)), target).unwrap();
    let address = source.address();
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, MotionStreamPlugin));
    let world = app.world_mut();
    let character = world.spawn(source).id();
    let joints = spawn_joints(world, skeleton, character);
    (app, character, joints, address)
}

/// A tracker on a loopback port of its own, sending the walk's frames as VMC.
struct Tracker {
    socket: UdpSocket,
    to: SocketAddr,
    encoder: VmcEncoder,
}

impl Tracker {
    fn new(walk: &Walk, to: SocketAddr) -> Self {
        let encoder = VmcEncoder::new(&walk.motion.joints).unwrap();
        assert!(
            encoder.left_out(&walk.motion.joints).is_empty(),
            "every joint of the walk is a humanoid bone"
        );
        Tracker {
            socket: UdpSocket::bind("127.0.0.1:0").unwrap(),
            to,
            encoder,
        }
    }

    fn packet(&self, walk: &Walk, frame: &[JointPose], clock: f32) -> Vec<u8> {
        self.encoder.packet(&walk.motion.joints, frame, clock)
    }

    fn send(&self, datagram: &[u8]) {
        self.socket.send_to(datagram, self.to).unwrap();
    }
}

#[test]
fn vmc_frames_pose_the_joints_as_the_files_frames_do() {
    let walk = walk_on_the_mannequin();
    let (mut app, character, joints, address) = vmc_character(&walk);
    let tracker = Tracker::new(&walk, address);
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    for (sent, frame) in [10usize, 3, 47, 20].into_iter().enumerate() {
        tracker.send(&tracker.packet(&walk, walk.motion.frame(frame), sent as f32));
        let status = update_until(&mut app, character, |s| s.frames == sent as u64 + 1);
        assert_eq!(status.frames, sent as u64 + 1, "{status:?}");
        app.update();
        assert_posed_as_the_clip(app.world(), &joints, skeleton, &walk.moved, (10, frame));
    }
    let status = app.world().get::<LiveStatus>(character).unwrap();
    assert!(
        status.connected && status.dropped == 0 && status.problem.is_none(),
        "{status:?}"
    );
    // The performer's skeleton is the walk's, by Unity's names.
    let stream = app.world().get::<MotionStream>(character).unwrap();
    assert_eq!(stream.hips(), skeleton.find("Hips").unwrap());
}

#[test]
fn frames_that_come_faster_than_updates_are_followed_from_the_first_update_on() {
    let walk = walk_on_the_mannequin();
    let (mut app, character, joints, address) = vmc_character(&walk);
    let tracker = Tracker::new(&walk, address);
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    // Three frames before the app has looked: only the newest is taken, and it is the
    // first the character's stream is made with.
    for (sent, frame) in [3usize, 8, 20].into_iter().enumerate() {
        tracker.send(&tracker.packet(&walk, walk.motion.frame(frame), sent as f32 / 60.0));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    app.update();
    let status = app.world().get::<LiveStatus>(character).unwrap().clone();
    assert_eq!(status.frames, 3, "{status:?}");
    assert!(app.world().get::<MotionStream>(character).is_some());
    // The performer started where the first frame found them, which the source's thread
    // saw.
    assert_posed_as_the_clip(app.world(), &joints, skeleton, &walk.moved, (3, 20));
}

/// The tracker's bundle for `frame`, its avatar unloaded first (so that the bones it holds
/// are a new skeleton's) and, with `legless`, without the legs.
fn new_avatar(walk: &Walk, tracker: &Tracker, frame: usize, clock: f32, legless: bool) -> Vec<u8> {
    use rosc::{OscMessage, OscPacket, OscType, decoder::decode_udp, encoder::encode};
    let packet = tracker.packet(walk, walk.motion.frame(frame), clock);
    let Ok((_, OscPacket::Bundle(mut bundle))) = decode_udp(&packet) else {
        panic!("the tracker sends bundles");
    };
    let is_leg = |name: &str| ["Leg", "Foot", "Toes"].iter().any(|w| name.contains(w));
    bundle.content.retain(|element| match element {
        OscPacket::Message(message) => {
            !legless
                || !(message.args.iter())
                    .any(|arg| arg.clone().string().is_some_and(|n| is_leg(&n)))
        }
        OscPacket::Bundle(_) => true,
    });
    let unloaded = OscPacket::Message(OscMessage {
        addr: "/VMC/Ext/OK".into(),
        args: vec![OscType::Int(0)],
    });
    bundle.content.insert(0, unloaded);
    encode(&OscPacket::Bundle(bundle)).unwrap()
}

#[test]
fn an_avatar_that_cannot_drive_the_character_leaves_the_performers_place_to_the_next() {
    let walk = walk_on_the_mannequin();
    let (mut app, character, joints, address) = vmc_character(&walk);
    let tracker = Tracker::new(&walk, address);
    let skeleton = walk.template.skeleton.as_ref().unwrap();
    tracker.send(&tracker.packet(&walk, walk.motion.frame(3), 0.0));
    update_until(&mut app, character, |s| s.frames == 1);
    // A legless avatar: a problem, no frame…
    tracker.send(&new_avatar(&walk, &tracker, 10, 0.1, true));
    let status = update_until(&mut app, character, |s| s.problem.is_some());
    assert!(status.problem.is_some(), "{status:?}");
    // …then a whole one again, which carries on from where the first found the performer.
    tracker.send(&new_avatar(&walk, &tracker, 40, 0.2, false));
    let status = update_until(&mut app, character, |s| {
        s.frames == 2 && s.problem.is_none()
    });
    assert!(status.frames == 2 && status.problem.is_none(), "{status:?}");
    app.update();
    assert_posed_as_the_clip(app.world(), &joints, skeleton, &walk.moved, (3, 40));
}

#[test]
fn datagrams_lost_late_twice_cut_short_or_malformed_are_dropped_and_counted() {
    let walk = walk_on_the_mannequin();
    let (mut app, character, _, address) = vmc_character(&walk);
    let tracker = Tracker::new(&walk, address);
    let mut network = Corruptions(2026);
    let (mut frames, mut dropped) = (0u64, 0u64);
    let mut clock = 0.0f32;
    for i in 0..300 {
        let frame = walk.motion.frame(network.next(walk.motion.frame_count()));
        clock += 1.0 / 60.0;
        let packet = tracker.packet(&walk, frame, clock);
        match network.next(10) {
            // Lost: never sent; its clock passes.
            0 => {}
            // Cut short: OSC's parts are four bytes each, so a cut off those steps is
            // always inside one.
            1 => {
                let cut = 4 * network.next(packet.len() / 4) + 1 + network.next(3);
                tracker.send(&packet[..cut]);
                dropped += 1;
            }
            // A value that is not finite.
            2 => {
                let mut broken = frame.to_vec();
                let joint = network.next(broken.len());
                broken[joint].rotation.x = f32::NAN;
                tracker.send(&tracker.packet(&walk, &broken, clock));
                dropped += 1;
            }
            // Not OSC at all.
            3 => {
                let noise: Vec<u8> = (0..1 + network.next(500))
                    .map(|_| b'a' + network.next(26) as u8)
                    .collect();
                tracker.send(&noise);
                dropped += 1;
            }
            // Twice: the second is no newer than the first.
            4 => {
                tracker.send(&packet);
                tracker.send(&packet);
                frames += 1;
                dropped += 1;
            }
            // Overtaken by the next: it comes after a newer one, and is late.
            5 => {
                clock += 1.0 / 60.0;
                tracker.send(&tracker.packet(&walk, frame, clock));
                tracker.send(&packet);
                frames += 1;
                dropped += 1;
            }
            _ => {
                tracker.send(&packet);
                frames += 1;
            }
        }
        // Waiting now and then keeps the socket's buffer from overflowing (loopback
        // drops what does not fit, and this test counts every datagram).
        if i % 20 == 19 {
            update_until(&mut app, character, |s| {
                s.frames + s.dropped == frames + dropped
            });
        }
    }
    let status = update_until(&mut app, character, |s| {
        s.frames + s.dropped == frames + dropped
    });
    eprintln!("{frames} frames and {dropped} to drop sent: {status:?}");
    assert_eq!((status.frames, status.dropped), (frames, dropped));
    assert!(frames > 150 && dropped > 50);
    assert!(status.problem.is_none(), "{status:?}");
}

#[test]
fn a_tracker_that_goes_quiet_is_followed_again_when_it_comes_back_with_its_clock_restarted() {
    let walk = walk_on_the_mannequin();
    let (mut app, character, _, address) = vmc_character(&walk);
    let tracker = Tracker::new(&walk, address);
    for f in 0..3 {
        tracker.send(&tracker.packet(&walk, walk.motion.frame(f), 100.0 + f as f32));
    }
    let status = update_until(&mut app, character, |s| s.frames == 3);
    assert!(status.connected && status.connections == 1, "{status:?}");
    // Quiet: the source says the tracker has gone.
    std::thread::sleep(SILENCE);
    let status = update_until(&mut app, character, |s| !s.connected);
    assert!(!status.connected, "{status:?}");
    // Back, restarted: its clock begins again from nothing, and is followed.
    for f in 3..6 {
        tracker.send(&tracker.packet(&walk, walk.motion.frame(f), f as f32));
    }
    let status = update_until(&mut app, character, |s| s.frames == 6);
    assert!(
        status.connected && status.frames == 6 && status.connections == 2,
        "{status:?}"
    );
    assert_eq!(status.dropped, 0, "{status:?}");
}

#[test]
fn a_tracker_started_again_without_a_pause_is_followed_from_its_new_clock() {
    let walk = walk_on_the_mannequin();
    let (mut app, character, _, address) = vmc_character(&walk);
    let tracker = Tracker::new(&walk, address);
    let clocks = [50.0, 50.5, 51.0, 0.0, 0.5, 1.0];
    for (f, clock) in clocks.into_iter().enumerate() {
        tracker.send(&tracker.packet(&walk, walk.motion.frame(f), clock));
        let status = update_until(&mut app, character, |s| s.frames == f as u64 + 1);
        assert_eq!(status.frames, f as u64 + 1, "{status:?}");
    }
    // But a frame only a little older than the newest came late, and is dropped.
    tracker.send(&tracker.packet(&walk, walk.motion.frame(6), 0.75));
    let status = update_until(&mut app, character, |s| s.dropped == 1);
    assert_eq!(
        (status.frames, status.dropped, status.connections),
        (6, 1, 1)
    );
}

#[test]
fn a_performer_without_legs_is_a_problem_the_status_names() {
    let walk = walk_on_the_mannequin();
    let (mut app, character, _, address) = vmc_character(&walk);
    let tracker = Tracker::new(&walk, address);
    // Upper body only, as a webcam tracker might send it: the walk's bundle without a leg.
    tracker.send(&new_avatar(&walk, &tracker, 0, 1.0, true));
    let status = update_until(&mut app, character, |s| s.problem.is_some());
    let problem = status.problem.unwrap_or_default();
    assert!(
        problem.contains("performer") && problem.contains("thigh"),
        "{problem}"
    );
    assert!(app.world().get::<MotionStream>(character).is_none());
}
