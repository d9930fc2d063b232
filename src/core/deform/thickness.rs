//! Thickness adjustment (§4.4): each vertex's depth offset from its bones is scaled by the
//! weight-blended depth scales of the bones, Σ_k ω_vk·s_k.
//!
//! The paper's scale is a width ratio: for each bone b_k, d_k is the weighted average
//! distance from the silhouette vertices to it, d_k = Σ_i ω_ik·‖s_i − b_k‖ / (n − 1), before
//! the fit and d′_k after, and s_k = d′_k / d_k, so that a bone made wider or narrower in the
//! picture is made thicker or thinner in depth by the same ratio. By default the scales
//! follow what each part is instead ([`super::depth`]).

use super::depth::BoneScale;
use crate::core::template::SkinWeights;
use bevy::math::{Vec2, Vec3};

/// A bone as a segment in the picture frame (x, y pixels, depth), from a joint to its child
/// (or a point, for a leaf).
#[derive(Clone, Copy, Debug)]
pub struct BoneSegment {
    pub start: Vec3,
    pub end: Vec3,
}

impl BoneSegment {
    /// The parameter of the point of the segment nearest to `p` in the picture plane.
    fn nearest_t(&self, p: Vec2) -> f32 {
        let (a, b) = (self.start.truncate(), self.end.truncate());
        let ab = b - a;
        let length2 = ab.length_squared();
        if length2 == 0.0 {
            0.0
        } else {
            ((p - a).dot(ab) / length2).clamp(0.0, 1.0)
        }
    }

    fn distance(&self, p: Vec2) -> f32 {
        let t = self.nearest_t(p);
        p.distance(self.start.truncate().lerp(self.end.truncate(), t))
    }

    fn depth_near(&self, p: Vec2) -> f32 {
        let t = self.nearest_t(p);
        self.start.z + (self.end.z - self.start.z) * t
    }
}

/// The bone of each joint: to the mean of its children, or a point for a leaf.
pub fn bone_segments(joints: &[Vec3], parents: &[Option<usize>]) -> Vec<BoneSegment> {
    (0..joints.len())
        .map(|j| {
            let children: Vec<Vec3> = (0..joints.len())
                .filter(|&c| parents[c] == Some(j))
                .map(|c| joints[c])
                .collect();
            let end = if children.is_empty() {
                joints[j]
            } else {
                children.iter().sum::<Vec3>() / children.len() as f32
            };
            BoneSegment {
                start: joints[j],
                end,
            }
        })
        .collect()
}

/// Each bone's weighted mean distance to the silhouette vertices (`silhouette` picture
/// positions of the vertices `silhouette_vertices`).
pub fn silhouette_distances(
    bones: &[BoneSegment],
    silhouette_vertices: &[u32],
    silhouette: &[Vec2],
    skin: &SkinWeights,
) -> Vec<f32> {
    let mut sums = vec![0.0f32; bones.len()];
    for (&v, &p) in silhouette_vertices.iter().zip(silhouette) {
        for (&bone, &w) in skin.joints[v as usize]
            .iter()
            .zip(&skin.weights[v as usize])
        {
            if w > 0.0 {
                sums[bone as usize] += w * bones[bone as usize].distance(p);
            }
        }
    }
    let n = (silhouette_vertices.len().max(2) - 1) as f32;
    sums.into_iter().map(|s| s / n).collect()
}

/// The paper's width ratio of each bone: its silhouette distance after the fit over before
/// (a bone no silhouette vertex measures keeps its thickness).
pub fn width_ratios(before: &[f32], after: &[f32]) -> Vec<f32> {
    before
        .iter()
        .zip(after)
        .map(|(&before, &after)| if before > 1e-6 { after / before } else { 1.0 })
        .collect()
}

/// New depths for every vertex: its offset from its bones (`bones_after`) scaled by the
/// weight-blended depth `scales` of the bones, each where along its bone the vertex is.
pub fn adjust_thickness(
    positions: &[Vec3],
    skin: &SkinWeights,
    bones_after: &[BoneSegment],
    scales: &[BoneScale],
) -> Vec<f32> {
    positions
        .iter()
        .enumerate()
        .map(|(v, p)| {
            let (mut scale, mut bone_depth) = (0.0, 0.0);
            for (&bone, &w) in skin.joints[v].iter().zip(&skin.weights[v]) {
                if w == 0.0 {
                    continue;
                }
                let k = bone as usize;
                scale += w * scales[k].at(bones_after[k].nearest_t(p.truncate()));
                bone_depth += w * bones_after[k].depth_near(p.truncate());
            }
            bone_depth + (p.z - bone_depth) * scale
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_limb_twice_as_wide_becomes_twice_as_deep() {
        let bone = [BoneSegment {
            start: Vec3::new(0.0, 0.0, 0.0),
            end: Vec3::new(0.0, 100.0, 0.0),
        }];
        let skin = SkinWeights {
            joints: vec![[0, 0, 0, 0]; 4],
            weights: vec![[1.0, 0.0, 0.0, 0.0]; 4],
        };
        let outline_before = [Vec2::new(-10.0, 20.0), Vec2::new(10.0, 80.0)];
        let outline_after = [Vec2::new(-20.0, 20.0), Vec2::new(20.0, 80.0)];
        let before = silhouette_distances(&bone, &[0, 1], &outline_before, &skin);
        let after = silhouette_distances(&bone, &[0, 1], &outline_after, &skin);
        assert!((after[0] / before[0] - 2.0).abs() < 1e-6);
        let positions = [
            Vec3::new(-10.0, 20.0, 0.0),
            Vec3::new(10.0, 80.0, 0.0),
            Vec3::new(0.0, 50.0, 8.0),
            Vec3::new(0.0, 50.0, -8.0),
        ];
        let scales: Vec<BoneScale> = width_ratios(&before, &after)
            .into_iter()
            .map(BoneScale::even)
            .collect();
        let depths = adjust_thickness(&positions, &skin, &bone, &scales);
        assert_eq!(depths, vec![0.0, 0.0, 16.0, -16.0]);
    }
}
