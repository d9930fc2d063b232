//! Skin fitting (§4.2): the projected template mesh T_xy is deformed, with every silhouette
//! vertex pinned to its place on the contour, by the first, scale-free step of Igarashi,
//! Moscovich and Hughes 2005, "As-rigid-as-possible shape manipulation" (T_xy ⇒ I). Depth is
//! kept.
//!
//! Each triangle expresses each of its vertices in the frame of the opposite edge,
//! v_k = v_i + x·(v_j − v_i) + y·R90·(v_j − v_i); the fit minimises the squared error of those
//! relations over all triangles, a quadratic energy vᵀGv. With the pinned vertices c and the
//! free ones f, the minimiser solves G_ff·v_f = −G_fc·v_c. [`SkinSystem::factor`] assembles
//! G once and factors G_ff by sparse Cholesky (faer, symbolic analysis apart from the
//! numeric factorisation); [`SkinSystem::solve`] then only forms the right-hand side and does
//! the two triangular solves — what a drag costs.
//!
//! Vertices can also be *held*: a soft pull, weight [`HOLD_WEIGHT`], toward a given place.
//! The fit holds inside the picture's outline the inner and back-layer vertices that the
//! scale-free step would otherwise carry out across a hollow (under a pigtail, between an
//! arm and the head).

use bevy::math::Vec2;
use faer::{
    Mat, Side,
    linalg::solvers::Solve,
    sparse::{
        SparseColMat, Triplet,
        linalg::solvers::{Llt, SymbolicLlt},
    },
};
use thiserror::Error;

/// Why the skin system could not be set up.
#[derive(Debug, Error)]
pub enum SkinError {
    #[error("no silhouette vertex is pinned: the skin fit needs at least one constraint")]
    Unconstrained,
    #[error("the skin fit's system could not be factored: {0}")]
    Factorisation(String),
    #[error("{given} positions were given for {expected} pinned or held vertices")]
    TargetCount { given: usize, expected: usize },
}

/// Keeps G_ff positive definite where a piece of the mesh touches no pinned vertex (it then
/// stays where it was); far too small to move anything else.
const REGULARISATION: f64 = 1e-9;

/// The weight of a held vertex's pull against the shape energy (whose terms are about one
/// per triangle corner): strong enough to keep the vertex within a pixel or so of its place.
pub const HOLD_WEIGHT: f64 = 10.0;

/// Where each vertex sits in the unknowns.
#[derive(Clone, Copy, Debug)]
enum Slot {
    /// An unknown; a held vertex also has its index among the held.
    Free(usize, Option<usize>),
    Pinned(usize),
}

/// The factored skin-fitting system for one mesh and one set of pinned vertices.
pub struct SkinSystem {
    slots: Vec<Slot>,
    /// Rest positions (the projected template), for the regularisation's pull.
    rest: Vec<Vec2>,
    free_count: usize,
    pinned_count: usize,
    held_count: usize,
    /// G_fc: couples free unknowns (rows) to pinned ones (columns); 2 unknowns per vertex.
    coupling: SparseColMat<usize, f64>,
    cholesky: Llt<usize, f64>,
}

impl SkinSystem {
    /// Assembles and factors the system. `rest` are the projected template positions (pixels),
    /// `triangles` its triangles, `bridges` extra edges tying touching pieces, `pinned` the
    /// vertices whose positions [`SkinSystem::solve`] will be given, and `held` the free
    /// vertices it will pull toward given places.
    pub fn factor(
        rest: &[Vec2],
        triangles: &[[u32; 3]],
        bridges: &[[u32; 2]],
        pinned: &[u32],
        held: &[u32],
    ) -> Result<SkinSystem, SkinError> {
        if pinned.is_empty() {
            return Err(SkinError::Unconstrained);
        }
        let mut slots = vec![Slot::Free(usize::MAX, None); rest.len()];
        for (k, &v) in pinned.iter().enumerate() {
            slots[v as usize] = Slot::Pinned(k);
        }
        for (k, &v) in held.iter().enumerate() {
            if let Slot::Free(_, hold) = &mut slots[v as usize] {
                *hold = Some(k);
            }
        }
        let mut free_count = 0;
        for slot in &mut slots {
            if let Slot::Free(index, _) = slot {
                *index = free_count;
                free_count += 1;
            }
        }
        // The unknown (row or column) of vertex `v`, coordinate `axis`.
        let unknown = |v: u32, axis: usize| match slots[v as usize] {
            Slot::Free(i, hold) => Slot::Free(2 * i + axis, hold),
            Slot::Pinned(k) => Slot::Pinned(2 * k + axis),
        };

        let mut free_free: Vec<Triplet<usize, usize, f64>> = Vec::new();
        let mut free_pinned: Vec<Triplet<usize, usize, f64>> = Vec::new();
        let mut add = |a: Slot, b: Slot, value: f64| match (a, b) {
            // Only the lower triangle of the symmetric G_ff.
            (Slot::Free(r, _), Slot::Free(c, _)) if r >= c => {
                free_free.push(Triplet::new(r, c, value))
            }
            (Slot::Free(r, _), Slot::Pinned(c)) => free_pinned.push(Triplet::new(r, c, value)),
            _ => {}
        };
        for tri in triangles {
            let local = triangle_energy(tri.map(|v| rest[v as usize]));
            for (i, &vi) in tri.iter().enumerate() {
                for (j, &vj) in tri.iter().enumerate() {
                    for a in 0..2 {
                        for b in 0..2 {
                            let value = local[2 * i + a][2 * j + b];
                            if value != 0.0 {
                                add(unknown(vi, a), unknown(vj, b), value);
                            }
                        }
                    }
                }
            }
        }
        // Bridges: ‖v_a − v_b‖², so touching pieces move together.
        for &[va, vb] in bridges {
            for axis in 0..2 {
                let (a, b) = (unknown(va, axis), unknown(vb, axis));
                add(a, a, 1.0);
                add(b, b, 1.0);
                add(a, b, -1.0);
                add(b, a, -1.0);
            }
        }
        for slot in &slots {
            if let Slot::Free(i, hold) = *slot {
                let weight = REGULARISATION + if hold.is_some() { HOLD_WEIGHT } else { 0.0 };
                free_free.push(Triplet::new(2 * i, 2 * i, weight));
                free_free.push(Triplet::new(2 * i + 1, 2 * i + 1, weight));
            }
        }

        let g_ff = SparseColMat::try_new_from_triplets(2 * free_count, 2 * free_count, &free_free)
            .map_err(|e| SkinError::Factorisation(format!("{e:?}")))?;
        let coupling =
            SparseColMat::try_new_from_triplets(2 * free_count, 2 * pinned.len(), &free_pinned)
                .map_err(|e| SkinError::Factorisation(format!("{e:?}")))?;
        let symbolic = SymbolicLlt::try_new(g_ff.symbolic(), Side::Lower)
            .map_err(|e| SkinError::Factorisation(format!("{e:?}")))?;
        let cholesky = Llt::try_new_with_symbolic(symbolic, g_ff.as_ref(), Side::Lower)
            .map_err(|e| SkinError::Factorisation(format!("{e:?}")))?;
        Ok(SkinSystem {
            slots,
            rest: rest.to_vec(),
            free_count,
            pinned_count: pinned.len(),
            held_count: held.len(),
            coupling,
            cholesky,
        })
    }

    /// Every vertex's fitted position, given the pinned vertices' positions and the held
    /// vertices' places (each in the order given to [`SkinSystem::factor`]).
    pub fn solve(
        &self,
        pinned_positions: &[Vec2],
        held_places: &[Vec2],
    ) -> Result<Vec<Vec2>, SkinError> {
        for (given, expected) in [
            (pinned_positions.len(), self.pinned_count),
            (held_places.len(), self.held_count),
        ] {
            if given != expected {
                return Err(SkinError::TargetCount { given, expected });
            }
        }
        // Right-hand side −G_fc·v_c, plus the pulls toward the held places and (the
        // regularisation's) toward the rest shape.
        let mut rhs = Mat::<f64>::zeros(2 * self.free_count, 1);
        for (v, slot) in self.slots.iter().enumerate() {
            if let Slot::Free(i, hold) = *slot {
                let mut pull = self.rest[v].as_dvec2() * REGULARISATION;
                if let Some(k) = hold {
                    pull += held_places[k].as_dvec2() * HOLD_WEIGHT;
                }
                rhs[(2 * i, 0)] = pull.x;
                rhs[(2 * i + 1, 0)] = pull.y;
            }
        }
        let symbolic = self.coupling.symbolic();
        let values = self.coupling.val();
        for column in 0..2 * self.pinned_count {
            let p = pinned_positions[column / 2];
            let c = if column % 2 == 0 { p.x } else { p.y } as f64;
            let range = symbolic.col_range(column);
            for (&row, &g) in symbolic.row_idx()[range.clone()].iter().zip(&values[range]) {
                rhs[(row, 0)] -= g * c;
            }
        }
        self.cholesky.solve_in_place(rhs.as_mut());
        Ok(self
            .slots
            .iter()
            .map(|slot| match *slot {
                Slot::Free(i, _) => Vec2::new(rhs[(2 * i, 0)] as f32, rhs[(2 * i + 1, 0)] as f32),
                Slot::Pinned(k) => pinned_positions[k],
            })
            .collect())
    }
}

/// The 6×6 matrix (unknowns x0 y0 x1 y1 x2 y2) of one triangle's scale-free energy: the sum
/// of aaᵀ over the six residuals, each vertex against the frame of its opposite edge.
fn triangle_energy(corners: [Vec2; 3]) -> [[f64; 6]; 6] {
    let mut m = [[0.0f64; 6]; 6];
    let [a, b, c] = corners.map(|p| p.as_dvec2());
    let scale2 = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let (pi, pj, pk) = (
            corners[i].as_dvec2(),
            corners[j].as_dvec2(),
            corners[k].as_dvec2(),
        );
        let e = pj - pi;
        let length2 = e.length_squared();
        // An edge far shorter than the others (a sliver seen edge-on) would give relations
        // with huge coefficients and an ill-conditioned system: it says nothing of the shape.
        if length2 <= 1e-6 * scale2 {
            continue;
        }
        // pk = pi + x·e + y·R90·e, with R90·(a, b) = (−b, a).
        let d = pk - pi;
        let x = d.dot(e) / length2;
        let y = d.perp_dot(e) / -length2;
        // Residual r = vk − (1 − x)·vi − x·vj − y·R90·(vj − vi), per coordinate:
        // r_x = xk − (1−x)·xi − x·xj + y·(yj − yi)
        // r_y = yk − (1−x)·yi − x·yj − y·(xj − xi)
        let mut rx = [0.0f64; 6];
        rx[2 * k] = 1.0;
        rx[2 * i] = -(1.0 - x);
        rx[2 * j] = -x;
        rx[2 * j + 1] = y;
        rx[2 * i + 1] = -y;
        let mut ry = [0.0f64; 6];
        ry[2 * k + 1] = 1.0;
        ry[2 * i + 1] = -(1.0 - x);
        ry[2 * j + 1] = -x;
        ry[2 * j] = -y;
        ry[2 * i] = y;
        for a in [rx, ry] {
            for r in 0..6 {
                for c in 0..6 {
                    m[r][c] += a[r] * a[c];
                }
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of `n`×`n` vertices, 10 px apart, split into triangles.
    fn grid(n: u32) -> (Vec<Vec2>, Vec<[u32; 3]>) {
        let positions = (0..n * n)
            .map(|i| Vec2::new((i % n) as f32, (i / n) as f32) * 10.0)
            .collect();
        let mut triangles = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let a = y * n + x;
                triangles.push([a, a + 1, a + n + 1]);
                triangles.push([a, a + n + 1, a + n]);
            }
        }
        (positions, triangles)
    }

    fn border(n: u32) -> Vec<u32> {
        (0..n * n)
            .filter(|i| i % n == 0 || i % n == n - 1 || i / n == 0 || i / n == n - 1)
            .collect()
    }

    #[test]
    fn a_similarity_of_the_border_moves_the_inside_by_the_same_similarity() {
        let (rest, triangles) = grid(6);
        let pinned = border(6);
        let system = SkinSystem::factor(&rest, &triangles, &[], &pinned, &[]).unwrap();
        // Rotate by 30°, scale by 2 and move: the scale-free energy is zero for it.
        let similarity = |p: Vec2| Vec2::from_angle(0.5).rotate(p) * 2.0 + Vec2::new(100.0, -40.0);
        let targets: Vec<Vec2> = pinned
            .iter()
            .map(|&v| similarity(rest[v as usize]))
            .collect();
        let fitted = system.solve(&targets, &[]).unwrap();
        for (v, p) in fitted.iter().enumerate() {
            assert!(p.distance(similarity(rest[v])) < 1e-3, "vertex {v}: {p}");
        }
    }

    #[test]
    fn only_the_right_hand_side_changes_between_solves() {
        let (rest, triangles) = grid(5);
        let pinned = border(5);
        let system = SkinSystem::factor(&rest, &triangles, &[], &pinned, &[]).unwrap();
        let stretched: Vec<Vec2> = pinned
            .iter()
            .map(|&v| rest[v as usize] * Vec2::new(1.5, 1.0))
            .collect();
        let a = system.solve(&stretched, &[]).unwrap();
        let again = system.solve(&stretched, &[]).unwrap();
        assert_eq!(a, again);
        // A non-similar stretch: the middle vertex lands inside, near the stretched middle.
        let middle = a[12];
        assert!(middle.distance(Vec2::new(30.0, 20.0)) < 1.0, "{middle}");
        assert!(matches!(
            system.solve(&stretched[1..], &[]),
            Err(SkinError::TargetCount { .. })
        ));
    }
}
