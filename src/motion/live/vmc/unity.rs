//! Unity's humanoid skeleton as the VMC protocol names it (`HumanBodyBones`), and Unity's
//! axes. A VMC sender gives each bone by its Unity name, its position and rotation local to
//! its humanoid parent, in Unity's left-handed frame (Y up, Z the avatar's forward, X its
//! right).

use bevy::math::{Quat, Vec3};

/// Each humanoid bone's Unity name and its humanoid parent, parents first. Where a sender
/// leaves an optional bone out (`UpperChest`, `Neck`, the shoulders, the toes, eyes, jaw and
/// fingers), a bone hangs from its nearest ancestor that is there.
pub const HUMAN_BONES: [(&str, Option<&str>); 55] = [
    ("Hips", None),
    ("Spine", Some("Hips")),
    ("Chest", Some("Spine")),
    ("UpperChest", Some("Chest")),
    ("Neck", Some("UpperChest")),
    ("Head", Some("Neck")),
    ("LeftEye", Some("Head")),
    ("RightEye", Some("Head")),
    ("Jaw", Some("Head")),
    ("LeftShoulder", Some("UpperChest")),
    ("LeftUpperArm", Some("LeftShoulder")),
    ("LeftLowerArm", Some("LeftUpperArm")),
    ("LeftHand", Some("LeftLowerArm")),
    ("RightShoulder", Some("UpperChest")),
    ("RightUpperArm", Some("RightShoulder")),
    ("RightLowerArm", Some("RightUpperArm")),
    ("RightHand", Some("RightLowerArm")),
    ("LeftUpperLeg", Some("Hips")),
    ("LeftLowerLeg", Some("LeftUpperLeg")),
    ("LeftFoot", Some("LeftLowerLeg")),
    ("LeftToes", Some("LeftFoot")),
    ("RightUpperLeg", Some("Hips")),
    ("RightLowerLeg", Some("RightUpperLeg")),
    ("RightFoot", Some("RightLowerLeg")),
    ("RightToes", Some("RightFoot")),
    ("LeftThumbProximal", Some("LeftHand")),
    ("LeftThumbIntermediate", Some("LeftThumbProximal")),
    ("LeftThumbDistal", Some("LeftThumbIntermediate")),
    ("LeftIndexProximal", Some("LeftHand")),
    ("LeftIndexIntermediate", Some("LeftIndexProximal")),
    ("LeftIndexDistal", Some("LeftIndexIntermediate")),
    ("LeftMiddleProximal", Some("LeftHand")),
    ("LeftMiddleIntermediate", Some("LeftMiddleProximal")),
    ("LeftMiddleDistal", Some("LeftMiddleIntermediate")),
    ("LeftRingProximal", Some("LeftHand")),
    ("LeftRingIntermediate", Some("LeftRingProximal")),
    ("LeftRingDistal", Some("LeftRingIntermediate")),
    ("LeftLittleProximal", Some("LeftHand")),
    ("LeftLittleIntermediate", Some("LeftLittleProximal")),
    ("LeftLittleDistal", Some("LeftLittleIntermediate")),
    ("RightThumbProximal", Some("RightHand")),
    ("RightThumbIntermediate", Some("RightThumbProximal")),
    ("RightThumbDistal", Some("RightThumbIntermediate")),
    ("RightIndexProximal", Some("RightHand")),
    ("RightIndexIntermediate", Some("RightIndexProximal")),
    ("RightIndexDistal", Some("RightIndexIntermediate")),
    ("RightMiddleProximal", Some("RightHand")),
    ("RightMiddleIntermediate", Some("RightMiddleProximal")),
    ("RightMiddleDistal", Some("RightMiddleIntermediate")),
    ("RightRingProximal", Some("RightHand")),
    ("RightRingIntermediate", Some("RightRingProximal")),
    ("RightRingDistal", Some("RightRingIntermediate")),
    ("RightLittleProximal", Some("RightHand")),
    ("RightLittleIntermediate", Some("RightLittleProximal")),
    ("RightLittleDistal", Some("RightLittleIntermediate")),
];

/// The humanoid bone of a Unity name, as its index in [`HUMAN_BONES`].
pub fn bone_index(name: &str) -> Option<usize> {
    HUMAN_BONES.iter().position(|(bone, _)| *bone == name)
}

/// The nearest ancestor of bone `bone` that `present` holds.
pub fn present_parent(bone: usize, present: &[bool]) -> Option<usize> {
    let mut parent = HUMAN_BONES[bone].1;
    while let Some(name) = parent {
        let index = bone_index(name).expect("every parent is a bone of the table");
        if present[index] {
            return Some(index);
        }
        parent = HUMAN_BONES[index].1;
    }
    None
}

/// Unity's frame and ours (right-handed, Y up, the character facing +Z) differ by a mirror
/// of X: the avatar's forward stays +Z, and its left side, −X in Unity, is +X here. The
/// mirror is its own inverse, so the same functions take our axes back to Unity's.
pub fn mirrored_position(position: Vec3) -> Vec3 {
    Vec3::new(-position.x, position.y, position.z)
}

/// A rotation seen in the X mirror: about the mirrored axis, the other way round.
pub fn mirrored_rotation(rotation: Quat) -> Quat {
    Quat::from_xyzw(rotation.x, -rotation.y, -rotation.z, rotation.w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bone_comes_after_its_parent() {
        for (i, (name, parent)) in HUMAN_BONES.iter().enumerate() {
            if let Some(parent) = parent {
                let p = bone_index(parent).unwrap();
                assert!(p < i, "{name} comes before its parent {parent}");
            }
        }
    }

    #[test]
    fn a_mirrored_rotation_turns_mirrored_points_where_the_rotation_turns_them() {
        let rotation = Quat::from_euler(bevy::math::EulerRot::ZXY, 0.3, -1.1, 0.7);
        let point = Vec3::new(0.2, -0.5, 0.9);
        let mirrored = mirrored_rotation(rotation) * mirrored_position(point);
        assert!(mirrored.distance(mirrored_position(rotation * point)) < 1e-6);
    }

    #[test]
    fn a_missing_bone_is_skipped_for_its_parents_parent() {
        let mut present = [false; HUMAN_BONES.len()];
        for name in ["Hips", "Spine", "Chest", "Neck"] {
            present[bone_index(name).unwrap()] = true;
        }
        let neck = bone_index("Neck").unwrap();
        assert_eq!(present_parent(neck, &present), bone_index("Chest"));
        assert_eq!(present_parent(0, &present), None);
    }
}
