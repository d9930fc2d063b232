//! Smooth skin weights from the body plan: a vertex follows the bones whose own parts lie near
//! it, each weighted by how much nearer it is than the others.
//!
//! With `d_b` the signed distance from the vertex to the parts of bone `b` and `d_min` the
//! least of them, bone `b` gets `(1 - (d_b - d_min) / REACH)³` where that is positive. The
//! kernel is continuous in the vertex position and exactly zero past [`REACH`], so weights
//! blend over a band around each joint and no vertex is bound to a far bone.

use super::implicit::Body;
use bevy::math::Vec3;

/// How much farther than the nearest bone's parts another bone's may be and still pull.
pub const REACH: f32 = 0.045;

/// Weights below this are dropped (then the rest renormalised): they would move nothing.
const LEAST_WEIGHT: f32 = 0.01;

/// Up to four `(joint, weight)` influences summing to one, heaviest first.
pub fn skin_weights(body: &Body, position: Vec3) -> ([u16; 4], [f32; 4]) {
    let distances = body.distance_by_bone(position);
    let nearest = distances.iter().copied().fold(f32::INFINITY, f32::min);
    let mut influences: Vec<(usize, f32)> = distances
        .iter()
        .enumerate()
        .map(|(bone, &d)| (bone, (1.0 - (d - nearest) / REACH).max(0.0).powi(3)))
        .filter(|&(_, w)| w > 0.0)
        .collect();
    // Heaviest first; ties by joint index keep the output deterministic.
    influences.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    influences.truncate(4);
    let total: f32 = influences.iter().map(|&(_, w)| w).sum();
    influences.retain(|&(_, w)| w / total >= LEAST_WEIGHT);
    let total: f32 = influences.iter().map(|&(_, w)| w).sum();

    let mut joints = [0u16; 4];
    let mut weights = [0.0f32; 4];
    for (slot, &(bone, w)) in influences.iter().enumerate() {
        joints[slot] = bone as u16;
        weights[slot] = w / total;
    }
    // Make the sum exactly one in floating point by giving the rounding to the heaviest.
    weights[0] = 1.0 - weights[1..].iter().sum::<f32>();
    (joints, weights)
}
