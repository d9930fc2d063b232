//! The unfolding stage of a fit ([`Unfolding`], found once a session for its posed mesh):
//! which vertices [`untangle`] may move, and how. Inner
//! vertices move freely; silhouette vertices slide along the contour between their
//! neighbours on the loop (so the outline stays where it is), the correspondences stay, and
//! the vertices that bridges tie together move together (alone, a vertex would tear its
//! piece from the next; with a silhouette vertex or a correspondence among them, they stay).

use super::skin::SkinMesh;
use super::untangle::{Freedom, Moves, RestFacing, Track, untangle};
use crate::core::contour::ContourLoop;
use crate::core::correspond::LoopPair;
use crate::core::mask::{CoverageMask, THRESHOLD};
use crate::core::silhouette::SilhouetteLoop;
use crate::core::template::connected_pieces;
use bevy::math::Vec2;
use std::collections::HashMap;

/// What the unfolding knows of the posed mesh before any fit: its triangles' rest facing
/// and the vertices that bridges tie together. A session's fits all start from the same
/// posed mesh, so it finds this once.
pub struct Unfolding {
    rest: RestFacing,
    groups: Vec<Vec<u32>>,
}

impl Unfolding {
    /// What the unfolding of fits of `mesh` (the posed template in the fitting view) needs.
    pub fn new(mesh: &SkinMesh) -> Unfolding {
        let rest: Vec<Vec2> = mesh.positions.iter().map(|p| p.truncate()).collect();
        Unfolding {
            rest: RestFacing::new(&rest, mesh.triangles),
            groups: bridged_groups(rest.len(), mesh.bridges),
        }
    }

    /// Unfolds what the skin fit left folded in `fitted` (a fit of the `mesh` this was found
    /// for), the silhouette vertices starting at contour arc lengths
    /// `loop_arc` (in silhouette order) and the `fixed` vertices (pinned inside the outline:
    /// a part's, drawn in front) staying, inside `mask`; returns where the silhouette
    /// vertices end (pixels, in silhouette order).
    pub fn unfold(
        &self,
        mesh: &SkinMesh,
        fitted: &mut [Vec2],
        (silhouette, fixed): (&SilhouetteLoop, &[u32]),
        pairs: &[LoopPair],
        (contour, mask): (&ContourLoop, &CoverageMask),
        loop_arc: &[f32],
    ) -> Vec<Vec2> {
        let track = Track::new(contour);
        let mut freedom = vec![Freedom::Free; fitted.len()];
        let mut arc = vec![0.0; fitted.len()];
        let n = silhouette.vertices.len();
        for (k, &v) in silhouette.vertices.iter().enumerate() {
            arc[v as usize] = loop_arc[k];
            freedom[v as usize] = Freedom::Along {
                previous: silhouette.vertices[(k + n - 1) % n],
                next: silhouette.vertices[(k + 1) % n],
            };
        }
        for pair in pairs {
            freedom[silhouette.vertices[pair.silhouette] as usize] = Freedom::Fixed;
        }
        for &v in fixed {
            freedom[v as usize] = Freedom::Fixed;
        }
        for (g, group) in self.groups.iter().enumerate() {
            let free = group.iter().all(|&v| freedom[v as usize] == Freedom::Free);
            for &v in group {
                freedom[v as usize] = if free {
                    Freedom::Together(g)
                } else {
                    Freedom::Fixed
                };
            }
        }
        let inside = |p: Vec2| mask.get(p.x.floor() as i64, p.y.floor() as i64) >= THRESHOLD;
        let moves = Moves {
            freedom: &freedom,
            track: &track,
            groups: &self.groups,
        };
        untangle(
            (&self.rest, mesh.triangles),
            fitted,
            &moves,
            &mut arc,
            inside,
        );
        silhouette
            .vertices
            .iter()
            .map(|&v| fitted[v as usize])
            .collect()
    }
}

/// The vertices that `bridges` tie together, each group in increasing order (groups of two
/// or more only).
fn bridged_groups(vertex_count: usize, bridges: &[[u32; 2]]) -> Vec<Vec<u32>> {
    // Each bridge as a triangle with one corner twice: the pieces it joins are its groups.
    let linked: Vec<[u32; 3]> = bridges.iter().map(|&[a, b]| [a, b, b]).collect();
    let piece = connected_pieces(vertex_count, &linked);
    let mut members: HashMap<u32, Vec<u32>> = HashMap::new();
    for v in bridges.iter().flatten().copied() {
        members.entry(piece[v as usize]).or_default().push(v);
    }
    let mut groups: Vec<Vec<u32>> = members
        .into_values()
        .map(|mut group| {
            group.sort_unstable();
            group.dedup();
            group
        })
        .filter(|group| group.len() > 1)
        .collect();
    groups.sort_unstable();
    groups
}
