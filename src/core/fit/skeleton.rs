//! Skeleton fitting (§4.3): each joint is recorded by barycentric coordinates in a triangle
//! of the projected template that contains it, and re-placed from the same triangle after
//! the skin fit. Of the triangles that contain the joint, the one that belongs to the joint's
//! bone (its vertices are weighted to the joint or its parent) and lies nearest the joint in
//! 3D is chosen. A joint outside every triangle (in a gap between limbs, past a fingertip)
//! uses the nearest of its bone's triangles, with coordinates that extrapolate.

use crate::core::template::SkinWeights;
use bevy::math::{Vec2, Vec3};

/// Where a joint is held: a triangle and the joint's barycentric coordinates in it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointAnchor {
    pub triangle: usize,
    pub barycentric: Vec3,
}

/// Weight above which a vertex counts as belonging to a bone.
const BELONGS: f32 = 0.1;

/// Anchors every joint. `rest` are the template's vertex positions in the picture frame
/// (x, y pixels and depth), `joints` the joints' positions in the same frame, `parents` each
/// joint's parent.
pub fn anchor_joints(
    rest: &[Vec3],
    triangles: &[[u32; 3]],
    skin: &SkinWeights,
    joints: &[Vec3],
    parents: &[Option<usize>],
) -> Vec<JointAnchor> {
    joints
        .iter()
        .enumerate()
        .map(|(j, &joint)| {
            let bone = |v: u32| {
                let v = v as usize;
                skin.joints[v].iter().zip(&skin.weights[v]).any(|(&b, &w)| {
                    w >= BELONGS && (b as usize == j || Some(b as usize) == parents[j])
                })
            };
            let own: Vec<usize> = (0..triangles.len())
                .filter(|&t| triangles[t].iter().any(|&v| bone(v)))
                .collect();
            // A joint no vertex is weighted to (an IK helper) takes any triangle.
            let candidates: Vec<usize> = if own.is_empty() {
                (0..triangles.len()).collect()
            } else {
                own
            };
            let p = joint.truncate();
            let containing = candidates.iter().copied().filter(|&t| {
                let b = barycentric(triangles[t].map(|v| rest[v as usize].truncate()), p);
                b.is_some_and(|b| b.min_element() >= 0.0)
            });
            let distance3 = |t: usize| {
                let centre = triangles[t].iter().map(|&v| rest[v as usize]).sum::<Vec3>() / 3.0;
                centre.distance_squared(joint)
            };
            let nearest_containing =
                containing.min_by(|&a, &b| distance3(a).total_cmp(&distance3(b)));
            let triangle = nearest_containing.unwrap_or_else(|| {
                // Outside: the triangle nearest in the picture plane.
                let distance2 = |t: usize| {
                    let centre = triangles[t]
                        .iter()
                        .map(|&v| rest[v as usize].truncate())
                        .sum::<Vec2>()
                        / 3.0;
                    centre.distance_squared(p)
                };
                candidates
                    .iter()
                    .copied()
                    .filter(|&t| {
                        barycentric(triangles[t].map(|v| rest[v as usize].truncate()), p).is_some()
                    })
                    .min_by(|&a, &b| distance2(a).total_cmp(&distance2(b)))
                    .unwrap_or(candidates[0])
            });
            let barycentric =
                barycentric(triangles[triangle].map(|v| rest[v as usize].truncate()), p)
                    .unwrap_or(Vec3::splat(1.0 / 3.0));
            JointAnchor {
                triangle,
                barycentric,
            }
        })
        .collect()
}

/// The joints' new picture positions from the deformed vertices (x, y), each joint keeping
/// its own depth.
pub fn place_joints(
    anchors: &[JointAnchor],
    triangles: &[[u32; 3]],
    fitted: &[Vec2],
    depths: &[f32],
) -> Vec<Vec3> {
    anchors
        .iter()
        .zip(depths)
        .map(|(anchor, &depth)| {
            let [a, b, c] = triangles[anchor.triangle].map(|v| fitted[v as usize]);
            let w = anchor.barycentric;
            (a * w.x + b * w.y + c * w.z).extend(depth)
        })
        .collect()
}

/// Barycentric coordinates of `p` in the triangle, or `None` for a degenerate triangle.
fn barycentric([a, b, c]: [Vec2; 3], p: Vec2) -> Option<Vec3> {
    let area = (b - a).perp_dot(c - a);
    if area.abs() < 1e-9 {
        return None;
    }
    let wa = (b - p).perp_dot(c - p) / area;
    let wb = (c - p).perp_dot(a - p) / area;
    Some(Vec3::new(wa, wb, 1.0 - wa - wb))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_joint_follows_its_triangle() {
        let rest = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(0.0, 10.0, 0.0),
            Vec3::new(10.0, 10.0, 5.0),
        ];
        let triangles = [[0, 1, 2], [1, 3, 2]];
        let skin = SkinWeights {
            joints: vec![[0, 0, 0, 0]; 4],
            weights: vec![[1.0, 0.0, 0.0, 0.0]; 4],
        };
        let joints = [Vec3::new(2.0, 3.0, 1.0), Vec3::new(20.0, 5.0, 0.0)];
        let anchors = anchor_joints(&rest, &triangles, &skin, &joints, &[None, Some(0)]);
        assert_eq!(anchors[0].triangle, 0);
        let doubled: Vec<Vec2> = rest.iter().map(|p| p.truncate() * 2.0).collect();
        let placed = place_joints(&anchors, &triangles, &doubled, &[1.0, 0.0]);
        assert!(
            placed[0].abs_diff_eq(Vec3::new(4.0, 6.0, 1.0), 1e-4),
            "{}",
            placed[0]
        );
        // Outside both triangles: extrapolated from the nearest, so it scales too.
        assert!(
            placed[1]
                .truncate()
                .abs_diff_eq(Vec2::new(40.0, 10.0), 1e-3),
            "{}",
            placed[1]
        );
    }
}
