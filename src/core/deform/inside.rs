//! Keeping the skin inside the outline. Pinning the silhouette vertices to the contour does
//! not keep the rest of the projected mesh within it: where the picture's outline has a
//! hollow the template's has not (under a pigtail, between a raised arm and the head, below
//! a skirt's hem), the scale-free step carries inner and back-layer vertices out across it,
//! which both spills the character past its outline and folds triangles.
//!
//! So the fit is solved, every free vertex that landed outside the mask is held (a soft pull,
//! [`crate::core::solve::HOLD_WEIGHT`]) at the nearest point just inside the contour (on a
//! humanoid, the nearest along a limb that meets its own: a thumb is not pulled into the
//! head), and the system is factored again with those holds (numerically only: the matrix
//! and its analysis stay; where a round adds few, the factor is updated with them).
//! From the second round on, the free corners of folded front-facing triangles are held too,
//! where their triangle's rest shape puts them, laid on the triangle's other two corners as
//! they now are: a folded triangle is pulled back to its own orientation. Up to [`ROUNDS`]
//! rounds, until no vertex is outside and nothing folds; vertices once held stay held (their
//! places follow), so each round's set grows and the fit settles. On the project's test
//! drawings the fold holds lowered the folded fraction, and doing both in the same rounds
//! (rather than the outline's rounds first, then the folds') costs two factorisations fewer
//! and leaves the fits about as they were. What these rounds leave folded,
//! [`super::untangle`] undoes after the solve; with it, three rounds leave about as many
//! folded as four did and save a factorisation, while two leave more (the figures are in
//! docs/findings.md).
//!
//! A triangle whose corners are all inside can still span a hollow: a low-poly head
//! stretched from a pigtail to the shoulder, a skirt's hem across the gap between the legs.
//! So the middle of every edge that comes out past the tolerance is held too (the mean of
//! its two ends pulled inside, which the energy's pattern already holds). On the project's
//! test drawings this raised the IoU of the fits of both the project's mannequin and a
//! low-poly one, at a small cost in time (see docs/findings.md).

use super::skin::{SkinMesh, SkinSystem};
use crate::core::body::Region;
use crate::core::contour::ContourLoop;
use crate::core::geometry::{Folds, mesh_edges};
use crate::core::mask::{CoverageMask, THRESHOLD};
use crate::core::point_grid::PointGrid;
use crate::core::solve::SolveError;
use bevy::math::Vec2;
use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

/// The most rounds of holding; each that adds holds costs one numeric factorisation (or,
/// for a few, an update of the factor).
pub const ROUNDS: usize = 3;

/// How far inside the contour (pixels) a held vertex is pulled.
const INSET: f32 = 1.5;

/// A held vertex's place that moves less than this (pixels) has not moved.
const MOVED: f32 = 0.1;

/// How far outside the contour (pixels) a vertex may lie before it is held: the silhouette
/// itself is drawn with straight edges between contour points, so less is not a spill.
const TOLERANCE: f32 = 1.0;

/// The skin fit with the vertices it holds inside the outline.
#[derive(Clone)]
pub struct HeldSkin {
    /// The system factored without holds, which every fit of this mesh, energy and pinned
    /// vertices starts from: kept, so that fitting the skin afresh for other targets (a
    /// settling refit, [`crate::core::Refit::Settle`]) repeats none of its assembly,
    /// ordering and factorisation.
    pub unheld: Arc<SkinSystem>,
    /// The last system factored (`unheld` itself where nothing was held): a drag re-solves
    /// it.
    pub system: Arc<SkinSystem>,
    /// The held vertices (`[v, v]`) and edge middles (`[a, b]`), and their places (pixels).
    pub held: Vec<[u32; 2]>,
    pub places: Vec<Vec2>,
    /// Every vertex's fitted position (pixels).
    pub fitted: Vec<Vec2>,
    /// How long the last solve of `system` took (milliseconds): what a re-solve costs.
    pub solve_ms: f64,
}

/// The skin fit (§4.2) of `mesh` with `pinned` vertices at `targets`, from its `unheld`
/// system, then rounds of holding inside `mask` the free vertices and the middles of the
/// edges that came out of it and, from the second round, the free corners of folded
/// triangles. `unheld` must be [`SkinSystem::factor`] of this `mesh` and these `pinned`
/// vertices (with any energy); nothing here checks it.
pub fn fit_inside(
    unheld: Arc<SkinSystem>,
    mesh: &SkinMesh,
    pinned: &[u32],
    targets: &[Vec2],
    mask: &CoverageMask,
    contour: &ContourLoop,
    limbs: Option<&[Region]>,
) -> Result<HeldSkin, SolveError> {
    let mut is_constrained = vec![false; mesh.positions.len()];
    for &v in pinned {
        is_constrained[v as usize] = true;
    }
    let pinned_vertex = is_constrained.clone();
    let mut held: Vec<[u32; 2]> = Vec::new();
    let mut places: Vec<Vec2> = Vec::new();
    let mut system = Cow::Borrowed(&*unheld);
    let timed_solve = |system: &SkinSystem, places: &[Vec2]| {
        let start = Instant::now();
        system
            .solve(targets, places)
            .map(|fitted| (fitted, start.elapsed().as_secs_f64() * 1e3))
    };
    let (mut fitted, mut solve_ms) = timed_solve(&system, &places)?;
    let outline = Outline::new(contour, pinned, targets, limbs);
    // The place to hold a vertex (or an edge's middle) at `p`, if that is out past the
    // tolerance.
    let hold_at = |ends: &[u32], p: Vec2| {
        if mask.get(p.x.floor() as i64, p.y.floor() as i64) >= THRESHOLD {
            return None;
        }
        let nearest = outline.nearest(ends, p).unwrap_or(p);
        (nearest.distance(p) > TOLERANCE)
            .then(|| nearest + (nearest - p).normalize_or_zero() * INSET)
    };
    let rest: Vec<Vec2> = mesh.positions.iter().map(|p| p.truncate()).collect();
    // Each held vertex's index in `held`, and whether a fold holds it.
    let mut slot: Vec<Option<usize>> = vec![None; mesh.positions.len()];
    let mut fold_held = vec![false; mesh.positions.len()];
    let mut outside = vec![false; mesh.positions.len()];
    // Every edge once (two triangles share most), but those between two pinned vertices,
    // which holding cannot move; and each held edge's index in `held`.
    let mut edges = mesh_edges(mesh.triangles, mesh.positions.len());
    edges.retain(|&[a, b]| !(pinned_vertex[a as usize] && pinned_vertex[b as usize]));
    let mut edge_slot: Vec<Option<usize>> = vec![None; edges.len()];
    for round in 0..ROUNDS {
        let before = held.len();
        let mut replaced = false;
        let mut hold_again = |places: &mut [Vec2], k: usize, place: Vec2| {
            replaced |= places[k].distance(place) > MOVED;
            places[k] = place;
        };
        // Held vertices still outside are pulled again from where they are now, and free
        // ones outside are held.
        for (v, &p) in fitted.iter().enumerate() {
            let place = hold_at(&[v as u32], p);
            outside[v] = place.is_some();
            let Some(place) = place else { continue };
            if let Some(k) = slot[v] {
                hold_again(&mut places, k, place);
            } else if !is_constrained[v] {
                is_constrained[v] = true;
                slot[v] = Some(held.len());
                held.push([v as u32; 2]);
                places.push(place);
            }
        }
        // Edges whose middle is outside: a triangle whose corners are all inside can still
        // span a hollow (a low-poly head from a pigtail to the shoulder).
        for (e, &[a, b]) in edges.iter().enumerate() {
            let middle = (fitted[a as usize] + fitted[b as usize]) * 0.5;
            let Some(place) = hold_at(&[a, b], middle) else {
                continue;
            };
            match edge_slot[e] {
                Some(k) => hold_again(&mut places, k, place),
                None => {
                    edge_slot[e] = Some(held.len());
                    held.push([a, b]);
                    places.push(place);
                }
            }
        }
        // After the first round, folds too: each free corner of a folded triangle is held
        // where the triangle's rest shape, set on its other two corners as they now are,
        // puts it (the first round's holds move most of the mesh; folds are judged after).
        if round > 0 {
            let folded = Folds::between(&rest, &fitted, mesh.triangles).folded;
            // A vertex outside keeps the place inside the outline.
            let wanted = unfolding_places(&folded, mesh.triangles, &rest, &fitted, |v| {
                (!is_constrained[v as usize] || fold_held[v as usize]) && !outside[v as usize]
            });
            for (v, place) in wanted {
                match slot[v as usize] {
                    Some(k) => hold_again(&mut places, k, place),
                    None => {
                        is_constrained[v as usize] = true;
                        fold_held[v as usize] = true;
                        slot[v as usize] = Some(held.len());
                        held.push([v; 2]);
                        places.push(place);
                    }
                }
            }
        }
        if held.len() == before && !replaced {
            // Nothing to do but judge the folds, which the first round does not.
            if round == 0 {
                continue;
            }
            break;
        }
        // Only new holds change the matrix; moved places are only a new right-hand side.
        if held.len() > before {
            // The first holds go on a copy of the unheld system (the session keeps it),
            // later ones on the held system, where it is.
            system = Cow::Owned(match system {
                Cow::Borrowed(unheld) => unheld.with_holds(&held)?,
                Cow::Owned(held_before) => held_before.into_holds(&held)?,
            });
        }
        (fitted, solve_ms) = timed_solve(&system, &places)?;
    }
    let system = match system {
        Cow::Owned(held) => Arc::new(held),
        Cow::Borrowed(_) => Arc::clone(&unheld),
    };
    Ok(HeldSkin {
        unheld,
        system,
        held,
        places,
        fitted,
        solve_ms,
    })
}

/// Where a vertex outside the contour is pulled back to: the nearest contour point, unless
/// that lies along a limb the vertex's own does not meet; then the nearest along a limb it
/// meets. A low-poly hand raised beside the head spills its thumb into the gap between
/// them, and pulled to the nearest outline the thumb is held half on the head's side,
/// stretched across the gap; pulled to its own arm's outline, it is not. On the project's
/// test drawings this raised the IoU of the one fit where it happens, with no more folds,
/// and left the others as they were (the project's mannequin's nearest points all lie on
/// limbs that meet; see docs/findings.md). An edge between two limbs (the torso and an arm)
/// goes by the limb that is not the torso's; where no point lies along a meeting limb, the
/// nearest is taken.
struct Outline<'a> {
    contour: &'a ContourLoop,
    /// A drawing's contour has thousands of points, and every round asks for a thousand
    /// vertices: the nearest point comes from a grid of them.
    all: PointGrid<'a>,
    limbs: Option<OutlineLimbs<'a>>,
}

struct OutlineLimbs<'a> {
    /// Each vertex's limb.
    of_vertex: &'a [Region],
    /// Each contour point's limb: that of the pinned silhouette vertex nearest it.
    of_point: Vec<Region>,
    /// For each limb but the torso (which meets them all), the contour points along the
    /// limbs it meets.
    meeting: HashMap<Region, PointGrid<'a>>,
}

impl<'a> Outline<'a> {
    /// The `contour` with the `pinned` silhouette vertices at `targets` and, for a humanoid,
    /// each vertex's limb.
    fn new(
        contour: &'a ContourLoop,
        pinned: &[u32],
        targets: &[Vec2],
        limbs: Option<&'a [Region]>,
    ) -> Outline<'a> {
        let indices = |n: usize| (0..n as u32).collect::<Vec<u32>>();
        let all = PointGrid::new(&contour.points, &indices(contour.points.len()), CELL);
        let limbs = limbs.map(|of_vertex| {
            let by_target = PointGrid::new(targets, &indices(targets.len()), CELL);
            let of_point: Vec<Region> = contour
                .points
                .iter()
                .map(|&p| {
                    by_target
                        .nearest(p, i64::MAX)
                        .map_or(Region::Trunk, |k| of_vertex[pinned[k as usize] as usize])
                })
                .collect();
            let mut meeting = HashMap::new();
            for &limb in of_vertex.iter().filter(|&&limb| limb != Region::Trunk) {
                meeting.entry(limb).or_insert_with(|| {
                    let along: Vec<u32> = (0..of_point.len() as u32)
                        .filter(|&i| limb.meets(of_point[i as usize]))
                        .collect();
                    PointGrid::new(&contour.points, &along, CELL)
                });
            }
            OutlineLimbs {
                of_vertex,
                of_point,
                meeting,
            }
        });
        Outline {
            contour,
            all,
            limbs,
        }
    }

    /// The contour point a vertex, or an edge's middle, at `p` is pulled to; `ends` are the
    /// vertex, or the edge's two ends.
    fn nearest(&self, ends: &[u32], p: Vec2) -> Option<Vec2> {
        let nearest = self.all.nearest(p, i64::MAX)?;
        let chosen = match &self.limbs {
            Some(limbs) => {
                let own = ends
                    .iter()
                    .map(|&v| limbs.of_vertex[v as usize])
                    .find(|&limb| limb != Region::Trunk)
                    .unwrap_or(Region::Trunk);
                if own.meets(limbs.of_point[nearest as usize]) {
                    nearest
                } else {
                    limbs.meeting[&own].nearest(p, i64::MAX).unwrap_or(nearest)
                }
            }
            None => nearest,
        };
        Some(self.contour.points[chosen as usize])
    }
}

/// For each corner of the `folded` triangles that `movable` allows: where the triangle's
/// rest shape (its corner in the frame of the opposite edge), laid on that edge as it now
/// is, puts it; the mean where several triangles ask.
fn unfolding_places(
    folded: &[usize],
    triangles: &[[u32; 3]],
    rest: &[Vec2],
    fitted: &[Vec2],
    movable: impl Fn(u32) -> bool,
) -> Vec<(u32, Vec2)> {
    let mut wanted: HashMap<u32, (Vec2, f32)> = HashMap::new();
    for &t in folded {
        let tri = triangles[t];
        for k in 0..3 {
            let (i, j, v) = (tri[(k + 1) % 3], tri[(k + 2) % 3], tri[k]);
            if !movable(v) {
                continue;
            }
            let (ri, rj) = (rest[i as usize], rest[j as usize]);
            let e = rj - ri;
            if e.length_squared() < 1e-12 {
                continue;
            }
            // rest[v] = ri + x·e + y·R90·e.
            let d = rest[v as usize] - ri;
            let (x, y) = (d.dot(e), e.perp_dot(d));
            let (x, y) = (x / e.length_squared(), y / e.length_squared());
            // A sliver seen edge-on says nothing of where its corner belongs.
            if y.abs() < 0.05 || x.abs() > 3.0 || y.abs() > 3.0 {
                continue;
            }
            let (fi, fj) = (fitted[i as usize], fitted[j as usize]);
            let f = fj - fi;
            let entry = wanted.entry(v).or_insert((Vec2::ZERO, 0.0));
            entry.0 += fi + f * x + f.perp() * y;
            entry.1 += 1.0;
        }
    }
    let mut places: Vec<(u32, Vec2)> = wanted
        .into_iter()
        .map(|(v, (sum, count))| (v, sum / count))
        .collect();
    // Held vertices are numbered in this order: keep it the same from run to run.
    places.sort_by_key(|&(v, _)| v);
    places
}

/// The grid's cell size (pixels) for the nearest contour point.
const CELL: f32 = 8.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vertex_outside_is_pulled_to_the_outline_of_a_limb_its_own_meets() {
        // The outline of a head (its right side at x = 10) and a raised arm (its left side
        // at x = 20) with a gap between them, joined by the torso below (y = 50).
        let mut points: Vec<Vec2> = (0..=40)
            .flat_map(|y| [Vec2::new(10.0, y as f32), Vec2::new(20.0, y as f32)])
            .collect();
        points.extend((10..=20).map(|x| Vec2::new(x as f32, 50.0)));
        let contour = ContourLoop { points };
        let pinned = [0, 1, 2];
        let targets = [
            Vec2::new(10.0, 20.0),
            Vec2::new(20.0, 20.0),
            Vec2::new(15.0, 50.0),
        ];
        // Vertex 3 is the arm's, spilt into the gap nearer the head; vertex 4 the torso's.
        let limbs = [
            Region::Limb(0),
            Region::Limb(1),
            Region::Trunk,
            Region::Limb(1),
            Region::Trunk,
        ];
        let at = Vec2::new(13.0, 20.0);
        let outline = Outline::new(&contour, &pinned, &targets, Some(&limbs));
        assert_eq!(outline.nearest(&[3], at), Some(Vec2::new(20.0, 20.0)));
        assert_eq!(outline.nearest(&[4], at), Some(Vec2::new(10.0, 20.0)));
        // An edge from the torso to the arm goes by the arm.
        assert_eq!(outline.nearest(&[4, 3], at), Some(Vec2::new(20.0, 20.0)));
        // Without limbs (a rigid template), the nearest.
        let plain = Outline::new(&contour, &pinned, &targets, None);
        assert_eq!(plain.nearest(&[3], at), Some(Vec2::new(10.0, 20.0)));
    }

    #[test]
    fn a_folded_corner_is_asked_back_to_its_side_of_the_edge() {
        // At rest the corner 2 lies above edge 0→1; the fit pushed it below (folded).
        let rest = [Vec2::ZERO, Vec2::new(10.0, 0.0), Vec2::new(5.0, 5.0)];
        let fitted = [Vec2::ZERO, Vec2::new(20.0, 0.0), Vec2::new(10.0, -4.0)];
        let places = unfolding_places(&[0], &[[0, 1, 2]], &rest, &fitted, |v| v == 2);
        assert_eq!(places.len(), 1);
        let (v, place) = places[0];
        assert_eq!(v, 2);
        // The rest shape laid on the doubled edge: (10, 10).
        assert!(place.distance(Vec2::new(10.0, 10.0)) < 1e-4, "{place}");
    }
}
