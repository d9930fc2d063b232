//! The VMC messages a receiver reads, out of OSC packets (decoded by `rosc`): bone and root
//! poses, the sender's clock and whether its avatar is loaded. Every other address (blend
//! shapes, cameras, trackers) is left alone. A packet is read whole or not at all: one
//! message that is not as the protocol says (too few arguments, a number that is not
//! finite, a rotation of no length, a place kilometres away) makes the whole packet
//! malformed, so a frame is never half from a broken packet.

use super::unity::{bone_index, mirrored_position, mirrored_rotation};
use bevy::math::{Quat, Vec3};
use rosc::{OscMessage, OscPacket, OscType};

/// What one VMC message says, in our axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Update {
    /// `/VMC/Ext/Bone/Pos`: a humanoid bone (its index in the bone table), local to its
    /// humanoid parent.
    Bone {
        bone: usize,
        position: Vec3,
        rotation: Quat,
    },
    /// `/VMC/Ext/Root/Pos`: the avatar's root in the sender's space.
    Root { position: Vec3, rotation: Quat },
    /// `/VMC/Ext/T`: the sender's clock, seconds.
    Time(f32),
    /// `/VMC/Ext/OK`: whether the sender's avatar is loaded.
    Loaded(bool),
}

/// The farthest a bone or root may be from its parent or the sender's origin (metres): a
/// tracking space is a room, a stage at most; farther is a broken number.
const FARTHEST: f32 = 1.0e4;

/// How deep bundles and argument arrays may nest. A VMC sender nests a bundle or two;
/// `rosc` decodes (and Rust drops) nested ones recursively, so a datagram of thousands of
/// levels could take the reading thread's stack.
const MAX_NESTING: usize = 8;

/// The updates of one datagram, in the order sent; `None` where the datagram is not a
/// well-formed OSC packet of well-formed VMC messages.
pub fn read_packet(bytes: &[u8]) -> Option<Vec<Update>> {
    if !nests_within(bytes, MAX_NESTING) {
        return None;
    }
    let (rest, packet) = rosc::decoder::decode_udp(bytes).ok()?;
    // A bundle cut short decodes as the elements before the cut, with the rest left over.
    if !rest.is_empty() {
        return None;
    }
    let mut updates = Vec::new();
    let mut packets = vec![packet];
    // Bundles hold packets in order: taken from the back of a stack, they are pushed
    // reversed.
    while let Some(packet) = packets.pop() {
        match packet {
            OscPacket::Message(message) => updates.extend(read_message(&message)?),
            OscPacket::Bundle(bundle) => packets.extend(bundle.content.into_iter().rev()),
        }
    }
    Some(updates)
}

/// One message: `Some(None)` for an address a receiver leaves alone (or a bone this table
/// does not know), `None` for a VMC message that is not as the protocol says.
fn read_message(message: &OscMessage) -> Option<Option<Update>> {
    let args = &message.args;
    Some(Some(match message.addr.as_str() {
        "/VMC/Ext/Bone/Pos" => {
            let (position, rotation) = pose(args)?;
            let Some(bone) = bone_index(text(args.first()?)?) else {
                return Some(None);
            };
            Update::Bone {
                bone,
                position,
                rotation,
            }
        }
        "/VMC/Ext/Root/Pos" => {
            let (position, rotation) = pose(args)?;
            Update::Root { position, rotation }
        }
        "/VMC/Ext/T" => Update::Time(number(args.first()?)?),
        "/VMC/Ext/OK" => match args.first()? {
            OscType::Int(loaded) => Update::Loaded(*loaded != 0),
            _ => return None,
        },
        _ => return Some(None),
    }))
}

fn text(arg: &OscType) -> Option<&str> {
    match arg {
        OscType::String(text) => Some(text),
        _ => None,
    }
}

/// A finite number, sent as a float (or, by some senders, a double).
fn number(arg: &OscType) -> Option<f32> {
    let value = match *arg {
        OscType::Float(value) => value,
        OscType::Double(value) => value as f32,
        _ => return None,
    };
    value.is_finite().then_some(value)
}

/// A name's pose, `name px py pz qx qy qz qw` (a root may add a scale and an offset, which
/// are for mixed-reality cameras and not read), taken out of Unity's axes.
fn pose(args: &[OscType]) -> Option<(Vec3, Quat)> {
    let values = args.get(1..8)?;
    let mut numbers = [0.0f32; 7];
    for (number_out, arg) in numbers.iter_mut().zip(values) {
        *number_out = number(arg)?;
    }
    let [px, py, pz, qx, qy, qz, qw] = numbers;
    let position = Vec3::new(px, py, pz);
    // A rotation of no length has no direction; one whose length overflows has none left
    // once normalised.
    let rotation = Quat::from_xyzw(qx, qy, qz, qw);
    let length = rotation.length_squared();
    if position.abs().max_element() > FARTHEST || !(1e-12..f32::INFINITY).contains(&length) {
        return None;
    }
    Some((
        mirrored_position(position),
        mirrored_rotation(rotation.normalize()),
    ))
}

/// Whether the bundles of `bytes` nest at most `levels` deep (and each message's argument
/// arrays at most [`MAX_NESTING`]), read from their sizes and type tags without decoding;
/// what cannot be read is left for the decoder to refuse.
fn nests_within(bytes: &[u8], levels: usize) -> bool {
    const BUNDLE: &[u8] = b"#bundle\0";
    if !bytes.starts_with(BUNDLE) {
        return arrays_nest_within(bytes, MAX_NESTING);
    }
    if levels == 0 {
        return false;
    }
    // The tag and the time tag, then elements each led by its size.
    let mut at = BUNDLE.len() + 8;
    while let Some(size) = bytes.get(at..at + 4) {
        let size = u32::from_be_bytes([size[0], size[1], size[2], size[3]]) as usize;
        let Some(element) = bytes.get(at + 4..(at + 4).saturating_add(size)) else {
            return true;
        };
        if !nests_within(element, levels - 1) {
            return false;
        }
        at += 4 + size;
    }
    true
}

/// Whether a message's type tags open arrays at most `levels` deep.
fn arrays_nest_within(message: &[u8], levels: usize) -> bool {
    // The address, padded to four bytes, then the type tags.
    let Some(address_end) = message.iter().position(|&b| b == 0) else {
        return true;
    };
    let tags_at = (address_end + 4) & !3;
    let tags = message.get(tags_at..).unwrap_or_default();
    let mut depth = 0usize;
    for &tag in tags.iter().take_while(|&&b| b != 0) {
        match tag {
            b'[' => depth += 1,
            b']' => depth = depth.saturating_sub(1),
            _ => {}
        }
        if depth > levels {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::super::send::message;
    use super::*;
    use rosc::{OscBundle, OscTime};

    fn encode(packet: OscPacket) -> Vec<u8> {
        rosc::encoder::encode(&packet).unwrap()
    }

    fn bone(name: &str, values: [f32; 7]) -> OscPacket {
        let mut args = vec![OscType::String(name.into())];
        args.extend(values.map(OscType::Float));
        message("/VMC/Ext/Bone/Pos", args)
    }

    fn bundle(content: Vec<OscPacket>) -> OscPacket {
        OscPacket::Bundle(OscBundle {
            timetag: OscTime::from((0, 1)),
            content,
        })
    }

    #[test]
    fn a_bundle_of_bones_is_read_in_order_in_our_axes() {
        let turn = Quat::from_rotation_y(0.5);
        let packet = bundle(vec![
            bone("Hips", [0.1, 0.9, 0.2, turn.x, turn.y, turn.z, turn.w]),
            message("/VMC/Ext/Blend/Val", vec![OscType::String("A".into())]),
            bundle(vec![message("/VMC/Ext/T", vec![OscType::Float(2.5)])]),
            bone("Tail", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
        ]);
        let updates = read_packet(&encode(packet)).unwrap();
        assert_eq!(updates.len(), 2, "{updates:?}");
        let Update::Bone {
            bone,
            position,
            rotation,
        } = updates[0]
        else {
            panic!("{updates:?}");
        };
        assert_eq!((bone, position), (0, Vec3::new(-0.1, 0.9, 0.2)));
        // A turn about Y is the other way round in the mirror.
        assert!(rotation.dot(Quat::from_rotation_y(-0.5)) > 1.0 - 1e-6);
        assert_eq!(updates[1], Update::Time(2.5));
    }

    #[test]
    fn one_broken_message_makes_the_packet_malformed() {
        for broken in [
            bone("Hips", [0.0, f32::NAN, 0.0, 0.0, 0.0, 0.0, 1.0]),
            bone("Hips", [0.0; 7]),
            message("/VMC/Ext/Bone/Pos", vec![OscType::String("Hips".into())]),
            message("/VMC/Ext/OK", vec![OscType::Float(1.0)]),
        ] {
            let packet = bundle(vec![
                bone("Spine", [0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 1.0]),
                broken,
            ]);
            assert_eq!(read_packet(&encode(packet)), None);
        }
        assert_eq!(read_packet(b"/VMC/Ext/T\0\0,f"), None);
    }

    #[test]
    fn a_packet_with_any_of_its_bytes_changed_is_read_or_refused_never_a_panic() {
        let turn = [0.1, 0.2, 0.3, 0.9];
        let packet = encode(bundle(vec![
            message("/VMC/Ext/OK", vec![OscType::Int(1)]),
            message("/VMC/Ext/T", vec![OscType::Float(3.0)]),
            bone("Hips", [0.0, 0.9, 0.0, turn[0], turn[1], turn[2], turn[3]]),
            bone(
                "LeftUpperArm",
                [0.2, 0.0, 0.0, turn[0], turn[1], turn[2], turn[3]],
            ),
        ]));
        // A small seeded generator, so that every run changes the same bytes.
        let mut state = 2026u64;
        let mut next = |below: usize| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) % below as u64) as usize
        };
        let (mut read, mut refused) = (0, 0);
        for _ in 0..5000 {
            let mut changed = packet.clone();
            for _ in 0..1 + next(4) {
                let at = next(changed.len());
                changed[at] = next(256) as u8;
            }
            match read_packet(&changed) {
                Some(updates) => {
                    read += 1;
                    // What is read is as the protocol says: finite, and turns of unit length.
                    for update in updates {
                        if let Update::Bone {
                            position, rotation, ..
                        } = update
                        {
                            assert!(position.is_finite() && rotation.is_normalized());
                        }
                    }
                }
                None => refused += 1,
            }
        }
        assert!(
            read > 100 && refused > 100,
            "{read} read, {refused} refused"
        );
    }

    #[test]
    fn bundles_nested_deeper_than_any_sender_nests_them_are_refused_unread() {
        let mut packet = message("/VMC/Ext/T", vec![OscType::Float(1.0)]);
        for _ in 0..MAX_NESTING {
            packet = bundle(vec![packet]);
        }
        assert!(read_packet(&encode(packet.clone())).is_some());
        let deep = encode(bundle(vec![packet]));
        assert_eq!(read_packet(&deep), None);
        // Deep enough to take a thread's stack, were it decoded.
        let mut deep = encode(message("/VMC/Ext/T", vec![OscType::Float(1.0)]));
        for _ in 0..3000 {
            let mut outer = b"#bundle\0\0\0\0\0\0\0\0\x01".to_vec();
            outer.extend((deep.len() as u32).to_be_bytes());
            outer.extend(deep);
            deep = outer;
        }
        assert_eq!(read_packet(&deep), None);
        let mut arrays = b"/a\0\0,".to_vec();
        arrays.extend([b'['; 20_000]);
        arrays.extend([b']'; 20_000]);
        arrays.extend(b"\0\0\0\0");
        assert_eq!(read_packet(&arrays), None);
    }
}
