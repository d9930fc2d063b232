//! Keeping the skin inside the outline. Pinning the silhouette vertices to the contour does
//! not keep the rest of the projected mesh within it: where the picture's outline has a
//! hollow the template's has not (under a pigtail, between a raised arm and the head, below
//! a skirt's hem), the scale-free step carries inner and back-layer vertices out across it,
//! which both spills the character past its outline and folds triangles.
//!
//! So the fit is solved, every free vertex that landed outside the mask is held (a soft pull,
//! [`super::skin::HOLD_WEIGHT`]) at the nearest point just inside the contour, and the system
//! is factored again with those holds (numerically only: the matrix and its analysis stay),
//! for a few rounds until no free vertex is outside.
//! Vertices once held stay held, so each round's set grows and the fit settles.
//!
//! Then, for up to [`FOLD_ROUNDS`] rounds, the free corners of folded front-facing triangles
//! are held where their triangle's rest shape puts them, laid on the triangle's other two
//! corners as they now are: a folded triangle is pulled back to its own orientation. On the
//! real drawings this took the mean folded fraction from 4.6% to 4.0%.

use super::skin::{SkinEnergy, SkinError, SkinMesh, SkinSystem};
use crate::core::contour::{ContourLoop, CoverageMask};
use crate::core::metrics::folds;
use bevy::math::Vec2;
use std::collections::HashMap;

/// The most rounds of holding; each costs one factorisation.
pub const HOLD_ROUNDS: usize = 4;

/// How far inside the contour (pixels) a held vertex is pulled.
const INSET: f32 = 1.5;

/// How far outside the contour (pixels) a vertex may lie before it is held: the silhouette
/// itself is drawn with straight edges between contour points, so less is not a spill.
const TOLERANCE: f32 = 1.0;

/// The skin fit with the vertices it holds inside the outline.
pub struct HeldSkin {
    /// The last system factored: a drag re-solves it.
    pub system: SkinSystem,
    /// The held vertices and their places (pixels).
    pub held: Vec<u32>,
    pub places: Vec<Vec2>,
    /// Every vertex's fitted position (pixels).
    pub fitted: Vec<Vec2>,
}

/// The skin fit (§4.2) of `mesh` with `energy` and `pinned` vertices at `targets`, then
/// rounds of holding inside `mask` the free vertices that came out of it, then rounds of
/// holding folded triangles' corners.
pub fn fit_inside(
    mesh: &SkinMesh,
    energy: SkinEnergy,
    pinned: &[u32],
    targets: &[Vec2],
    mask: &CoverageMask,
    contour: &ContourLoop,
) -> Result<HeldSkin, SkinError> {
    let mut is_constrained = vec![false; mesh.positions.len()];
    for &v in pinned {
        is_constrained[v as usize] = true;
    }
    let mut held: Vec<u32> = Vec::new();
    let mut places: Vec<Vec2> = Vec::new();
    let mut system = SkinSystem::factor(mesh, energy, pinned)?;
    let mut fitted = system.solve(targets, &places)?;
    for _ in 0..HOLD_ROUNDS {
        // The place to hold a vertex at, if it is out past the tolerance.
        let hold_at = |p: Vec2| {
            if mask.get(p.x.floor() as i64, p.y.floor() as i64) >= 0.5 {
                return None;
            }
            let nearest = nearest_point(contour, p);
            (nearest.distance(p) > TOLERANCE)
                .then(|| nearest + (nearest - p).normalize_or_zero() * INSET)
        };
        // Held vertices still outside are pulled again from where they are now.
        for (k, &v) in held.iter().enumerate() {
            if let Some(place) = hold_at(fitted[v as usize]) {
                places[k] = place;
            }
        }
        let before = held.len();
        for (v, &p) in fitted.iter().enumerate() {
            if is_constrained[v] {
                continue;
            }
            if let Some(place) = hold_at(p) {
                is_constrained[v] = true;
                held.push(v as u32);
                places.push(place);
            }
        }
        if held.len() == before {
            break;
        }
        system = system.with_holds(&held)?;
        fitted = system.solve(targets, &places)?;
    }
    // Then folds: each free corner of a folded triangle is held where the triangle's rest
    // shape, set on its other two corners as they now are, puts it.
    let rest: Vec<Vec2> = mesh.positions.iter().map(|p| p.truncate()).collect();
    let mut fold_holds: HashMap<u32, usize> = HashMap::new();
    for _ in 0..FOLD_ROUNDS {
        let (_, folded) = folds(&rest, &fitted, mesh.triangles);
        let wanted = unfolding_places(&folded, mesh.triangles, &rest, &fitted, |v| {
            !is_constrained[v as usize] || fold_holds.contains_key(&v)
        });
        if wanted.is_empty() {
            break;
        }
        let before = held.len();
        for (v, place) in wanted {
            match fold_holds.get(&v) {
                Some(&k) => places[k] = place,
                None => {
                    fold_holds.insert(v, held.len());
                    is_constrained[v as usize] = true;
                    held.push(v);
                    places.push(place);
                }
            }
        }
        // Only new holds change the matrix; moved places are only a new right-hand side.
        if held.len() > before {
            system = system.with_holds(&held)?;
        }
        fitted = system.solve(targets, &places)?;
    }
    Ok(HeldSkin {
        system,
        held,
        places,
        fitted,
    })
}

/// Rounds of holding folded triangles' corners; each costs a numeric factorisation. More
/// did not help on the real drawings (eight: mannequin char1 1.77% folded against 1.46%).
pub const FOLD_ROUNDS: usize = 3;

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

/// The contour point nearest `p`.
fn nearest_point(contour: &ContourLoop, p: Vec2) -> Vec2 {
    contour
        .points
        .iter()
        .copied()
        .min_by(|a, b| a.distance_squared(p).total_cmp(&b.distance_squared(p)))
        .unwrap_or(p)
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn the_nearest_contour_point_is_found() {
        let contour = ContourLoop {
            points: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(0.0, 10.0),
                Vec2::new(10.0, 10.0),
                Vec2::new(10.0, 0.0),
            ],
        };
        assert_eq!(
            nearest_point(&contour, Vec2::new(14.0, 13.0)),
            Vec2::new(10.0, 10.0)
        );
    }
}
