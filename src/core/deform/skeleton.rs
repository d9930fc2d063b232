//! Skeleton fitting (§4.3): each joint is recorded by barycentric coordinates in a triangle
//! of the projected template that contains it, and re-placed from the same triangle after
//! the skin fit. Of the triangles that contain the joint, the one that belongs to the joint's
//! bone (its vertices are weighted to the joint or its parent) and lies nearest the joint in
//! 3D is chosen. A joint outside every triangle (in a gap between limbs, past a fingertip)
//! uses the nearest of its bone's triangles, with coordinates that extrapolate. A joint no
//! vertex is weighted to keeps its offset from the nearest joint that is weighted.

use crate::core::geometry::barycentric;
use crate::core::template::SkinWeights;
use bevy::math::{Vec2, Vec3};

/// Where a joint is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointAnchor {
    /// In a triangle, by barycentric coordinates.
    Triangle { triangle: usize, barycentric: Vec3 },
    /// A joint no vertex is weighted to (a root between the feet, an IK helper): it keeps its
    /// offset (pixels) from the nearest joint held by a triangle, since extrapolating from a
    /// far triangle would throw it across the picture.
    Follows { joint: usize, offset: Vec2 },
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
    // The triangles with a vertex that belongs to each joint, in one pass; a joint's bone
    // is made of its own and its parent's.
    let mut carried: Vec<Vec<usize>> = vec![Vec::new(); joints.len()];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            let v = v as usize;
            for (&b, &w) in skin.joints[v].iter().zip(&skin.weights[v]) {
                if w >= BELONGS
                    && let Some(list) = carried.get_mut(b as usize)
                    && list.last() != Some(&t)
                {
                    list.push(t);
                }
            }
        }
    }
    let own_triangles: Vec<Vec<usize>> = (0..joints.len())
        .map(|j| {
            let mut own = carried[j].clone();
            if let Some(p) = parents[j] {
                own.extend_from_slice(&carried[p]);
                own.sort_unstable();
                own.dedup();
            }
            own
        })
        .collect();
    let weighted: Vec<usize> = (0..joints.len())
        .filter(|&j| !own_triangles[j].is_empty())
        .collect();
    let all: Vec<usize> = (0..triangles.len()).collect();
    joints
        .iter()
        .enumerate()
        .map(|(j, &joint)| {
            if own_triangles[j].is_empty()
                && let Some(&nearest) = weighted.iter().min_by(|&&a, &&b| {
                    joints[a]
                        .distance_squared(joint)
                        .total_cmp(&joints[b].distance_squared(joint))
                })
            {
                return JointAnchor::Follows {
                    joint: nearest,
                    offset: (joint - joints[nearest]).truncate(),
                };
            }
            // Without any weighted joint, any triangle will do.
            let candidates = if own_triangles[j].is_empty() {
                &all
            } else {
                &own_triangles[j]
            };
            triangle_anchor(rest, triangles, candidates, joint)
        })
        .collect()
}

/// Of the `candidates`, the triangle nearest `joint` in 3D among those that contain it in the
/// picture, or else the nearest in the picture (the coordinates then extrapolate).
fn triangle_anchor(
    rest: &[Vec3],
    triangles: &[[u32; 3]],
    candidates: &[usize],
    joint: Vec3,
) -> JointAnchor {
    let corners = |t: usize| triangles[t].map(|v| rest[v as usize].truncate());
    let p = joint.truncate();
    let containing = candidates
        .iter()
        .copied()
        .filter(|&t| barycentric(corners(t), p).is_some_and(|b| b.min_element() >= 0.0));
    let distance3 = |t: usize| {
        let centre = triangles[t].iter().map(|&v| rest[v as usize]).sum::<Vec3>() / 3.0;
        centre.distance_squared(joint)
    };
    let nearest_containing = containing.min_by(|&a, &b| distance3(a).total_cmp(&distance3(b)));
    let triangle = nearest_containing.unwrap_or_else(|| {
        let distance2 = |t: usize| (corners(t).iter().sum::<Vec2>() / 3.0).distance_squared(p);
        candidates
            .iter()
            .copied()
            .filter(|&t| barycentric(corners(t), p).is_some())
            .min_by(|&a, &b| distance2(a).total_cmp(&distance2(b)))
            .unwrap_or(candidates[0])
    });
    JointAnchor::Triangle {
        triangle,
        barycentric: barycentric(corners(triangle), p).unwrap_or(Vec3::splat(1.0 / 3.0)),
    }
}

/// The joints' new picture positions from the deformed vertices (x, y), each joint keeping
/// its own depth.
pub fn place_joints(
    anchors: &[JointAnchor],
    triangles: &[[u32; 3]],
    fitted: &[Vec2],
    depths: &[f32],
) -> Vec<Vec3> {
    let in_triangle = |anchor: &JointAnchor| match *anchor {
        JointAnchor::Triangle {
            triangle,
            barycentric: w,
        } => {
            let [a, b, c] = triangles[triangle].map(|v| fitted[v as usize]);
            Some(a * w.x + b * w.y + c * w.z)
        }
        JointAnchor::Follows { .. } => None,
    };
    anchors
        .iter()
        .zip(depths)
        .map(|(anchor, &depth)| {
            let xy = match *anchor {
                JointAnchor::Follows { joint, offset } => {
                    in_triangle(&anchors[joint]).unwrap_or_default() + offset
                }
                JointAnchor::Triangle { .. } => in_triangle(anchor).unwrap_or_default(),
            };
            xy.extend(depth)
        })
        .collect()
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
        assert!(matches!(
            anchors[0],
            JointAnchor::Triangle { triangle: 0, .. }
        ));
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

    #[test]
    fn a_joint_no_vertex_is_weighted_to_keeps_its_offset_from_the_nearest_weighted_one() {
        let rest = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let skin = SkinWeights {
            joints: vec![[1, 0, 0, 0]; 3],
            weights: vec![[1.0, 0.0, 0.0, 0.0]; 3],
        };
        // Joint 0, a root far below, has no vertex; joint 1 holds the small triangle.
        let joints = [Vec3::new(0.0, 100.0, 0.0), Vec3::new(0.25, 0.25, 0.0)];
        let anchors = anchor_joints(&rest, &[[0, 1, 2]], &skin, &joints, &[None, Some(0)]);
        assert!(matches!(anchors[0], JointAnchor::Follows { joint: 1, .. }));
        // The triangle turns and doubles: the root moves with joint 1, no farther.
        let moved: Vec<Vec2> = rest
            .iter()
            .map(|p| Vec2::new(-p.y, p.x) * 2.0 + Vec2::new(5.0, 5.0))
            .collect();
        let placed = place_joints(&anchors, &[[0, 1, 2]], &moved, &[0.0, 0.0]);
        let followed = placed[1].truncate();
        assert!(
            followed.abs_diff_eq(Vec2::new(4.5, 5.5), 1e-4),
            "{followed}"
        );
        assert!(
            placed[0]
                .truncate()
                .abs_diff_eq(followed + Vec2::new(-0.25, 99.75), 1e-3),
            "{}",
            placed[0]
        );
    }
}
