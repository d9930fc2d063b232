//! The mannequin's body as an implicit surface: tapered capsules and ellipsoids, each owned by
//! one bone, blended by a smooth minimum into one closed, smooth skin.

use super::skeleton::{JOINTS, index::*};
use bevy::math::Vec3;

/// A solid with a signed distance (negative inside). Distances are exact for spheres and
/// capsules and a close bound for tapers and ellipsoids, which is all polygonisation needs.
#[derive(Clone, Copy, Debug)]
pub enum Solid {
    /// A capsule from `a` to `b` whose radius goes linearly from `radius_a` to `radius_b`.
    TaperedCapsule {
        a: Vec3,
        b: Vec3,
        radius_a: f32,
        radius_b: f32,
    },
    /// An axis-aligned ellipsoid.
    Ellipsoid { center: Vec3, radii: Vec3 },
}

impl Solid {
    pub fn distance(&self, p: Vec3) -> f32 {
        match *self {
            Solid::TaperedCapsule {
                a,
                b,
                radius_a,
                radius_b,
            } => {
                let ab = b - a;
                let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                (p - (a + ab * t)).length() - (radius_a + (radius_b - radius_a) * t)
            }
            Solid::Ellipsoid { center, radii } => {
                // The first-order bound of the distance to an ellipsoid: the scaled radial
                // distance corrected by the gradient of the scaled field.
                let q = p - center;
                let k0 = (q / radii).length();
                let k1 = (q / (radii * radii)).length();
                if k1 == 0.0 {
                    -radii.min_element()
                } else {
                    k0 * (k0 - 1.0) / k1
                }
            }
        }
    }
}

/// A solid, the bone (joint index) whose motion it follows, and how it joins the body.
#[derive(Clone, Copy, Debug)]
pub struct BodyPart {
    pub bone: usize,
    pub solid: Solid,
    /// Width (metres) of the rounded fillet where this part meets the parts before it.
    pub blend: f32,
}

/// Fillets of the trunk's ellipsoids: wide, so the trunk is one smooth shape.
const TRUNK: f32 = 0.08;
/// Where a limb or the head meets the body.
const JOIN: f32 = 0.025;
/// Between the segments of one limb, whose radii already match: a smooth minimum swells
/// where two equal distances meet, so these join almost hard.
const CHAIN: f32 = 0.004;

/// The union of `a` and `b` rounded over a band of width `k` (a polynomial smooth minimum).
pub fn smooth_union(a: f32, b: f32, k: f32) -> f32 {
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    b + (a - b) * h - k * h * (1.0 - h)
}

/// The whole body's signed distance field.
pub struct Body {
    pub parts: Vec<BodyPart>,
}

impl Body {
    /// Each part joins the union of those before it with its own fillet.
    pub fn distance(&self, p: Vec3) -> f32 {
        self.parts.iter().fold(f32::INFINITY, |body, part| {
            let d = part.solid.distance(p);
            if body.is_infinite() {
                d
            } else {
                smooth_union(body, d, part.blend)
            }
        })
    }

    /// Central-difference gradient of the field (its outward normal direction).
    pub fn gradient(&self, p: Vec3) -> Vec3 {
        let e = 1e-4;
        let dx = Vec3::new(e, 0.0, 0.0);
        let dy = Vec3::new(0.0, e, 0.0);
        let dz = Vec3::new(0.0, 0.0, e);
        Vec3::new(
            self.distance(p + dx) - self.distance(p - dx),
            self.distance(p + dy) - self.distance(p - dy),
            self.distance(p + dz) - self.distance(p - dz),
        ) / (2.0 * e)
    }

    /// Signed distance to the parts owned by each bone, indexed by joint.
    pub fn distance_by_bone(&self, p: Vec3) -> Vec<f32> {
        let mut distances = vec![f32::INFINITY; JOINTS.len()];
        for part in &self.parts {
            let d = part.solid.distance(p);
            distances[part.bone] = distances[part.bone].min(d);
        }
        distances
    }
}

fn at(joint: usize) -> Vec3 {
    JOINTS[joint].position
}

fn capsule(bone: usize, blend: f32, a: Vec3, b: Vec3, radius_a: f32, radius_b: f32) -> BodyPart {
    BodyPart {
        bone,
        solid: Solid::TaperedCapsule {
            a,
            b,
            radius_a,
            radius_b,
        },
        blend,
    }
}

fn ellipsoid(bone: usize, blend: f32, center: Vec3, radii: Vec3) -> BodyPart {
    BodyPart {
        bone,
        solid: Solid::Ellipsoid { center, radii },
        blend,
    }
}

/// The mannequin's body plan: each part placed on the skeleton of [`JOINTS`].
pub fn mannequin_body() -> Body {
    let mut parts = vec![
        // Pelvis and torso: long ellipsoids that overlap well, so the trunk is one smooth
        // shape rather than a stack.
        ellipsoid(
            HIPS,
            TRUNK,
            at(HIPS) + Vec3::new(0.0, -0.01, -0.005),
            Vec3::new(0.16, 0.13, 0.11),
        ),
        ellipsoid(
            HIPS,
            TRUNK,
            at(HIPS) + Vec3::new(0.0, -0.04, -0.05),
            Vec3::new(0.135, 0.1, 0.075),
        ),
        ellipsoid(
            SPINE,
            TRUNK,
            at(SPINE) + Vec3::new(0.0, 0.03, 0.0),
            Vec3::new(0.14, 0.15, 0.097),
        ),
        ellipsoid(
            SPINE1,
            TRUNK,
            at(SPINE1) + Vec3::new(0.0, 0.04, 0.005),
            Vec3::new(0.15, 0.16, 0.1),
        ),
        ellipsoid(
            SPINE2,
            TRUNK,
            at(SPINE2) + Vec3::new(0.0, 0.04, 0.01),
            Vec3::new(0.165, 0.16, 0.106),
        ),
        // Neck and head, with a nose and ears so the face reads from any side.
        capsule(
            NECK,
            JOIN,
            at(NECK) + Vec3::new(0.0, -0.04, 0.0),
            at(HEAD),
            0.058,
            0.05,
        ),
        ellipsoid(
            HEAD,
            JOIN,
            at(HEAD) + Vec3::new(0.0, 0.085, 0.01),
            Vec3::new(0.083, 0.108, 0.1),
        ),
        ellipsoid(
            HEAD,
            JOIN,
            at(HEAD) + Vec3::new(0.0, 0.035, 0.03),
            Vec3::new(0.062, 0.06, 0.075),
        ),
        ellipsoid(
            HEAD,
            0.012,
            at(HEAD) + Vec3::new(0.0, 0.075, 0.108),
            Vec3::new(0.014, 0.024, 0.02),
        ),
    ];
    for side in [1.0f32, -1.0] {
        let (shoulder, arm, fore_arm, hand, up_leg, leg, foot, toe) = if side > 0.0 {
            (
                LEFT_SHOULDER,
                LEFT_ARM,
                LEFT_FORE_ARM,
                LEFT_HAND,
                LEFT_UP_LEG,
                LEFT_LEG,
                LEFT_FOOT,
                LEFT_TOE_BASE,
            )
        } else {
            (
                RIGHT_SHOULDER,
                RIGHT_ARM,
                RIGHT_FORE_ARM,
                RIGHT_HAND,
                RIGHT_UP_LEG,
                RIGHT_LEG,
                RIGHT_FOOT,
                RIGHT_TOE_BASE,
            )
        };
        let x = Vec3::new(side, 1.0, 1.0);
        parts.extend([
            ellipsoid(
                HEAD,
                0.012,
                at(HEAD) * x + Vec3::new(side * 0.08, 0.075, -0.005),
                Vec3::new(0.014, 0.03, 0.02),
            ),
            // Clavicle and trapezius, then the deltoid over the shoulder joint.
            capsule(
                shoulder,
                JOIN,
                at(shoulder) + Vec3::new(0.0, 0.0, -0.005),
                at(arm),
                0.05,
                0.052,
            ),
            ellipsoid(
                arm,
                JOIN,
                at(arm) + Vec3::new(side * 0.02, 0.005, 0.0),
                Vec3::new(0.07, 0.062, 0.06),
            ),
            capsule(arm, JOIN, at(arm), at(fore_arm), 0.054, 0.04),
            capsule(fore_arm, CHAIN, at(fore_arm), at(hand), 0.041, 0.029),
            // A mitten hand, palm down in the T-pose, and a thumb.
            ellipsoid(
                hand,
                0.015,
                at(hand) + Vec3::new(side * 0.08, -0.004, 0.004),
                Vec3::new(0.085, 0.024, 0.045),
            ),
            capsule(
                hand,
                0.012,
                at(hand) + Vec3::new(side * 0.03, -0.004, 0.03),
                at(hand) + Vec3::new(side * 0.075, -0.008, 0.058),
                0.016,
                0.013,
            ),
            // Thigh, shin and calf, foot and toes.
            capsule(
                up_leg,
                JOIN,
                at(up_leg) + Vec3::new(side * 0.005, 0.02, 0.0),
                at(leg),
                0.078,
                0.052,
            ),
            capsule(leg, CHAIN, at(leg), at(foot), 0.05, 0.036),
            ellipsoid(
                leg,
                JOIN,
                at(leg) * 0.55 + at(foot) * 0.45 + Vec3::new(0.0, 0.06, -0.02),
                Vec3::new(0.052, 0.11, 0.052),
            ),
            capsule(
                foot,
                0.015,
                at(foot) + Vec3::new(0.0, -0.045, -0.045),
                at(toe) + Vec3::new(0.0, 0.008, 0.0),
                0.04,
                0.033,
            ),
            capsule(
                toe,
                CHAIN,
                at(toe) + Vec3::new(0.0, 0.005, 0.0),
                at(toe) + Vec3::new(0.0, 0.0, 0.07),
                0.03,
                0.025,
            ),
        ]);
    }
    Body { parts }
}
