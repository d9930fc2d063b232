//! Skin fitting (§4.2): the projected template mesh T_xy is deformed with every silhouette
//! vertex pinned to its place on the contour; depth is kept. Three shape energies are offered
//! ([`SkinEnergy`]), each a quadratic (or a short sequence of quadratics) factored once for a
//! set of pinned vertices, so that moving a correspondence only re-solves.
//!
//! * The paper's: the first, scale-free step of Igarashi, Moscovich and Hughes 2005,
//!   "As-rigid-as-possible shape manipulation" (T_xy ⇒ I). Each triangle expresses each of
//!   its vertices in the frame of the opposite edge, v_k = v_i + x·(v_j − v_i) +
//!   y·R90·(v_j − v_i), and the fit minimises the squared error of those relations: every
//!   triangle keeps its shape up to a similarity.
//! * The cotangent Laplacian: every edge keeps its projected vector, weighted by the
//!   cotangents of the opposite angles on the template's surface (Pinkall and Polthier 1993;
//!   the harmonic deformation of Laplacian mesh editing).
//! * As rigid as possible: Igarashi's scale adjustment after the first step — each
//!   triangle's rest shape fitted to the result by a rotation, then the mesh solved so its
//!   edges match the fitted triangles' (their steps 2a and 2b), which is one round of the
//!   local/global iteration of Sorkine and Alexa 2007: triangles keep their size as well as
//!   their shape.
//!
//! Vertices can also be *held*: a soft pull, weight
//! [`HOLD_WEIGHT`](crate::core::solve::HOLD_WEIGHT), toward a given place. The fit holds
//! inside the picture's outline the inner and back-layer vertices that the fit would
//! otherwise carry out across a hollow (under a pigtail, between an arm and the head).

use crate::core::solve::{EnergyMatrix, FactoredEnergy, SolveError, TriangleBlock};
use bevy::math::{Vec2, Vec3};
use faer::c64;
use std::sync::Arc;

/// Local/global rounds of the as-rigid-as-possible energy after the scale-free start; each
/// costs one more solve. One is Igarashi et al.'s method exactly; more did not help on the
/// project's test drawings (see docs/findings.md).
pub const RIGID_ROUNDS: usize = 1;

/// The cotangent weights are kept within these bounds: an obtuse angle's negative weight
/// would make the energy indefinite, and a needle triangle's huge one ill-conditioned.
const COTANGENT_RANGE: (f64, f64) = (1e-2, 1e2);

/// Which shape energy the skin fit minimises.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SkinEnergy {
    /// Igarashi et al.'s scale-free step, as the paper fits: triangles keep their shape up to
    /// a similarity.
    #[default]
    ScaleFree,
    /// The cotangent Laplacian: edges keep their projected vectors (no rotation).
    Cotangent,
    /// Igarashi et al.'s full method ([`RIGID_ROUNDS`] local/global rounds after the first
    /// step): triangles keep their shape and size, rotating freely.
    Rigid,
}

impl SkinEnergy {
    pub const ALL: [SkinEnergy; 3] = [
        SkinEnergy::ScaleFree,
        SkinEnergy::Cotangent,
        SkinEnergy::Rigid,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SkinEnergy::ScaleFree => "scale-free",
            SkinEnergy::Cotangent => "cotangent",
            SkinEnergy::Rigid => "as-rigid-as-possible",
        }
    }
}

/// The mesh the skin fit deforms, in the fitting view.
#[derive(Clone, Copy, Debug)]
pub struct SkinMesh<'a> {
    /// Projected vertex positions: x, y in pixels (the rest shape) and depth in pixels.
    pub positions: &'a [Vec3],
    pub triangles: &'a [[u32; 3]],
    /// Extra edges tying pieces that touch.
    pub bridges: &'a [[u32; 2]],
}

/// The factored skin-fitting system for one mesh, one energy and one set of pinned and held
/// vertices.
#[derive(Clone)]
pub struct SkinSystem {
    /// The scale-free step, or the cotangent energy.
    first: Arc<FactoredEnergy>,
    /// The cotangent energy's linear term (its rest edges); empty for the others.
    linear: Vec<c64>,
    /// For as-rigid-as-possible: the edge energy of the scale adjustment.
    rigid: Option<RigidRounds>,
}

#[derive(Clone)]
struct RigidRounds {
    edges: Arc<FactoredEnergy>,
    rest: Arc<Vec<c64>>,
    triangles: Arc<Vec<[u32; 3]>>,
}

/// `factor` with `held` places: updated where it is when nothing else shares it, or else
/// a copy of it updated (or the energy factored afresh, as [`FactoredEnergy::with_holds`]
/// judges).
fn holding(
    factor: Arc<FactoredEnergy>,
    held: &[[u32; 2]],
) -> Result<Arc<FactoredEnergy>, SolveError> {
    Ok(Arc::new(match Arc::try_unwrap(factor) {
        Ok(alone) => alone.into_holds(held)?,
        Err(shared) => shared.with_holds(held)?,
    }))
}

impl SkinSystem {
    /// Assembles and factors the system; `pinned` are the vertices whose positions
    /// [`SkinSystem::solve`] will be given.
    pub fn factor(
        mesh: &SkinMesh,
        energy: SkinEnergy,
        pinned: &[u32],
    ) -> Result<SkinSystem, SolveError> {
        let rest: Vec<Vec2> = mesh.positions.iter().map(|p| p.truncate()).collect();
        let corners = |t: usize| mesh.triangles[t].map(|v| complex(rest[v as usize]));
        let assemble = |block: &dyn Fn(usize) -> TriangleBlock| {
            EnergyMatrix::assemble(&rest, mesh.triangles, block, mesh.bridges, pinned)?.factor(&[])
        };
        Ok(match energy {
            SkinEnergy::ScaleFree | SkinEnergy::Rigid => {
                let first = assemble(&|t| scale_free_block(corners(t)))?;
                // The scale adjustment's edge energy has the same pattern: its analysis is
                // shared.
                let rigid = (energy == SkinEnergy::Rigid)
                    .then(|| {
                        first
                            .matrix()
                            .with_energy(mesh.triangles, |_| edge_block([1.0; 3]), mesh.bridges)?
                            .factor(&[])
                            .map(|edges| RigidRounds {
                                edges: Arc::new(edges),
                                rest: Arc::new(rest.iter().map(|&p| complex(p)).collect()),
                                triangles: Arc::new(mesh.triangles.to_vec()),
                            })
                    })
                    .transpose()?;
                SkinSystem {
                    first: Arc::new(first),
                    linear: Vec::new(),
                    rigid,
                }
            }
            SkinEnergy::Cotangent => {
                let weights: Vec<[f64; 3]> = mesh
                    .triangles
                    .iter()
                    .map(|t| cotangent_weights(t.map(|v| mesh.positions[v as usize])))
                    .collect();
                let rest_edge = |t: usize, i: usize, j: usize| {
                    let [a, b] = [i, j].map(|k| corners(t)[k]);
                    b - a
                };
                SkinSystem {
                    first: Arc::new(assemble(&|t| edge_block(weights[t]))?),
                    linear: edge_linear_term(rest.len(), mesh.triangles, &weights, rest_edge),
                    rigid: None,
                }
            }
        })
    }

    /// The same system with `held` vertices (`[v, v]`) and edge middles (`[a, b]`) pulled
    /// toward places the solve will be given: only the numeric factorisation is repeated, or
    /// where `held` adds a few to this system's holds, the factor updated with them.
    pub fn with_holds(&self, held: &[[u32; 2]]) -> Result<SkinSystem, SolveError> {
        // The copy shares this system's factors: each is copied only where it is updated.
        self.clone().into_holds(held)
    }

    /// [`SkinSystem::with_holds`], updating this system's factors where they are (where no
    /// other system shares them) rather than copies of them.
    pub fn into_holds(self, held: &[[u32; 2]]) -> Result<SkinSystem, SolveError> {
        let rigid = match self.rigid {
            Some(rounds) => Some(RigidRounds {
                edges: holding(rounds.edges, held)?,
                ..rounds
            }),
            None => None,
        };
        Ok(SkinSystem {
            first: holding(self.first, held)?,
            linear: self.linear,
            rigid,
        })
    }

    /// The bytes of the factors' values: a solve reads the first factor forward and back,
    /// and the as-rigid-as-possible energy's edge factor as well in each round.
    pub fn factor_bytes(&self) -> usize {
        self.first.factor_bytes() + self.rigid.as_ref().map_or(0, |r| r.edges.factor_bytes())
    }

    /// Every vertex's fitted position, given the pinned vertices' positions and the held
    /// vertices' places (each in the order given).
    pub fn solve(
        &self,
        pinned_positions: &[Vec2],
        held_places: &[Vec2],
    ) -> Result<Vec<Vec2>, SolveError> {
        let mut fitted = self
            .first
            .solve(pinned_positions, held_places, &self.linear)?;
        if let Some(rigid) = &self.rigid {
            for _ in 0..RIGID_ROUNDS {
                fitted = rigid.round(&fitted, pinned_positions, held_places)?;
            }
        }
        Ok(fitted)
    }
}

impl RigidRounds {
    /// One local/global round: each triangle's rest shape rotated to fit `current` best
    /// (the rotation of the 2D Procrustes problem over its edges: the phase of Σ conj(e)·f),
    /// then the positions whose edges match those rotated edges best.
    fn round(
        &self,
        current: &[Vec2],
        pinned_positions: &[Vec2],
        held_places: &[Vec2],
    ) -> Result<Vec<Vec2>, SolveError> {
        let edge = |p: &dyn Fn(u32) -> c64, t: usize, i: usize, j: usize| {
            let tri = self.triangles[t];
            p(tri[j]) - p(tri[i])
        };
        let rest = |v: u32| self.rest[v as usize];
        let now = |v: u32| complex(current[v as usize]);
        let rotations: Vec<c64> = (0..self.triangles.len())
            .map(|t| {
                let turn: c64 = TRIANGLE_EDGES
                    .iter()
                    .map(|&(i, j)| edge(&rest, t, i, j).conj() * edge(&now, t, i, j))
                    .sum();
                let size = turn.norm();
                if size > 0.0 {
                    turn / size
                } else {
                    c64::new(1.0, 0.0)
                }
            })
            .collect();
        let linear = edge_linear_term(
            self.rest.len(),
            &self.triangles,
            &vec![[1.0; 3]; self.triangles.len()],
            |t, i, j| rotations[t] * edge(&rest, t, i, j),
        );
        self.edges.solve(pinned_positions, held_places, &linear)
    }
}

fn complex(p: Vec2) -> c64 {
    c64::new(p.x as f64, p.y as f64)
}

/// A triangle's edges as corner pairs (i, j), the k-th opposite corner k.
const TRIANGLE_EDGES: [(usize, usize); 3] = [(1, 2), (2, 0), (0, 1)];

/// The block of Σ_edges w·|z_j − z_i − d|² (its quadratic part; the targets d enter the
/// linear term), with the weight of the edge opposite corner k in `weights[k]`.
fn edge_block(weights: [f64; 3]) -> TriangleBlock {
    let mut m = [[c64::new(0.0, 0.0); 3]; 3];
    for (k, (i, j)) in TRIANGLE_EDGES.into_iter().enumerate() {
        let w = c64::new(weights[k], 0.0);
        m[i][i] += w;
        m[j][j] += w;
        m[i][j] -= w;
        m[j][i] -= w;
    }
    m
}

/// The linear term b of Σ_t Σ_edges w·|z_j − z_i − d|², one value per vertex, for the
/// target edge vectors `target(t, i, j)`.
fn edge_linear_term(
    vertex_count: usize,
    triangles: &[[u32; 3]],
    weights: &[[f64; 3]],
    target: impl Fn(usize, usize, usize) -> c64,
) -> Vec<c64> {
    let mut linear = vec![c64::new(0.0, 0.0); vertex_count];
    for (t, tri) in triangles.iter().enumerate() {
        for (k, (i, j)) in TRIANGLE_EDGES.into_iter().enumerate() {
            let d = target(t, i, j) * weights[t][k];
            linear[tri[j] as usize] += d;
            linear[tri[i] as usize] -= d;
        }
    }
    linear
}

/// Half the cotangent of each corner's angle on the surface, the weight of the opposite
/// edge, kept within [`COTANGENT_RANGE`].
fn cotangent_weights(corners: [Vec3; 3]) -> [f64; 3] {
    std::array::from_fn(|k| {
        let (i, j) = TRIANGLE_EDGES[k];
        let p = corners[k].as_dvec3();
        let (a, b) = (corners[i].as_dvec3() - p, corners[j].as_dvec3() - p);
        let cotangent = a.dot(b) / a.cross(b).length().max(f64::MIN_POSITIVE);
        (0.5 * cotangent).clamp(COTANGENT_RANGE.0, COTANGENT_RANGE.1)
    })
}

/// One triangle's scale-free block: each corner k against the frame of its opposite edge,
/// z_k = z_i + w·(z_j − z_i) at rest, so its residual z_k − (1 − w)·z_i − w·z_j with
/// coefficients c adds conj(c_a)·c_b to entry (a, b).
fn scale_free_block(corners: [c64; 3]) -> TriangleBlock {
    let mut m = [[c64::new(0.0, 0.0); 3]; 3];
    let size2: f64 = TRIANGLE_EDGES
        .iter()
        .map(|&(i, j)| (corners[j] - corners[i]).norm_sqr())
        .sum();
    for (k, (i, j)) in TRIANGLE_EDGES.into_iter().enumerate() {
        let e = corners[j] - corners[i];
        // An edge far shorter than the others (a sliver seen edge-on) would give relations
        // with huge coefficients and an ill-conditioned system: it says nothing of the shape.
        if e.norm_sqr() <= 1e-6 * size2 {
            continue;
        }
        // w = x + iy with z_k − z_i = x·e + y·(i·e): i·e is e turned by 90°.
        let w = (corners[k] - corners[i]) / e;
        let one = c64::new(1.0, 0.0);
        let mut c = [c64::new(0.0, 0.0); 3];
        c[k] = one;
        c[i] = -(one - w);
        c[j] = -w;
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] += c[a].conj() * c[b];
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::solve::test_grid::{border, grid};

    /// The scale-free system of an `n`×`n` grid with its border pinned: the grid's
    /// positions, the pinned vertices and the system.
    fn scale_free_grid(n: u32) -> (Vec<Vec3>, Vec<u32>, SkinSystem) {
        let (positions, triangles) = grid(n);
        let pinned = border(n);
        let system = SkinSystem::factor(
            &mesh(&positions, &triangles),
            SkinEnergy::ScaleFree,
            &pinned,
        )
        .unwrap();
        (positions, pinned, system)
    }

    fn mesh<'a>(positions: &'a [Vec3], triangles: &'a [[u32; 3]]) -> SkinMesh<'a> {
        SkinMesh {
            positions,
            triangles,
            bridges: &[],
        }
    }

    /// Solves with `pinned` moved by `motion` and returns each vertex's distance from where
    /// `motion` takes it, the worst first.
    fn worst_miss(
        energy: SkinEnergy,
        n: u32,
        pinned: &[u32],
        motion: impl Fn(Vec2) -> Vec2,
    ) -> f32 {
        let (positions, triangles) = grid(n);
        let system = SkinSystem::factor(&mesh(&positions, &triangles), energy, pinned).unwrap();
        let targets: Vec<Vec2> = pinned
            .iter()
            .map(|&v| motion(positions[v as usize].truncate()))
            .collect();
        let fitted = system.solve(&targets, &[]).unwrap();
        fitted
            .iter()
            .zip(&positions)
            .map(|(p, rest)| p.distance(motion(rest.truncate())))
            .fold(0.0, f32::max)
    }

    #[test]
    fn each_energy_reproduces_the_motions_it_is_blind_to() {
        let pinned = border(6);
        let shift = |p: Vec2| p + Vec2::new(100.0, -40.0);
        let turn = |p: Vec2| Vec2::from_angle(0.5).rotate(p) + Vec2::new(100.0, -40.0);
        let similarity = |p: Vec2| Vec2::from_angle(0.5).rotate(p) * 2.0 + Vec2::new(100.0, -40.0);
        for energy in SkinEnergy::ALL {
            assert!(worst_miss(energy, 6, &pinned, shift) < 1e-3, "{energy:?}");
        }
        assert!(worst_miss(SkinEnergy::ScaleFree, 6, &pinned, similarity) < 1e-3);
        assert!(worst_miss(SkinEnergy::Rigid, 6, &pinned, turn) < 1e-3);
        // The cotangent Laplacian is exact for every affine map of a planar mesh's border
        // (linear precision); here within the floor put under the right angles' weights.
        let shear = |p: Vec2| Vec2::new(p.x + 0.5 * p.y, 1.5 * p.y);
        assert!(worst_miss(SkinEnergy::Cotangent, 6, &pinned, shear) < 0.1);
    }

    #[test]
    fn the_rigid_energy_keeps_triangle_sizes_that_the_scale_free_step_lets_grow() {
        // Two neighbours on one edge pinned twice as far apart: the scale-free step doubles
        // the whole grid, the rigid energy keeps the far corner near its rest distance.
        let double = |p: Vec2| p * 2.0;
        assert!(worst_miss(SkinEnergy::ScaleFree, 5, &[0, 1], double) < 1e-2);
        let (positions, triangles) = grid(5);
        let system =
            SkinSystem::factor(&mesh(&positions, &triangles), SkinEnergy::Rigid, &[0, 1]).unwrap();
        let fitted = system
            .solve(&[Vec2::ZERO, Vec2::new(20.0, 0.0)], &[])
            .unwrap();
        let reach = fitted[24].distance(fitted[0]);
        let rest = positions[24].distance(positions[0]);
        assert!((reach / rest - 1.0).abs() < 0.25, "{reach} against {rest}");
    }

    #[test]
    fn cotangent_weights_follow_the_opposite_angles() {
        // A right isosceles triangle: the right angle's edge gets the floor, the others ½.
        let w = cotangent_weights([Vec3::ZERO, Vec3::X, Vec3::Y]);
        assert_eq!(w[0], COTANGENT_RANGE.0);
        assert!(
            (w[1] - 0.5).abs() < 1e-9 && (w[2] - 0.5).abs() < 1e-9,
            "{w:?}"
        );
    }

    #[test]
    fn a_held_edge_brings_its_middle_to_the_place_and_a_held_vertex_itself() {
        let (positions, pinned, system) = scale_free_grid(5);
        let targets: Vec<Vec2> = pinned
            .iter()
            .map(|&v| positions[v as usize].truncate())
            .collect();
        // Vertices 12 and 13 share an edge (the middle row); vertex 6 alone.
        let held = system.with_holds(&[[12, 13], [6, 6]]).unwrap();
        let (edge_place, vertex_place) = (Vec2::new(25.0, 14.0), Vec2::new(13.0, 11.0));
        let fitted = held.solve(&targets, &[edge_place, vertex_place]).unwrap();
        let middle = (fitted[12] + fitted[13]) * 0.5;
        // At rest the edge's middle is (25, 20) and vertex 6 at (10, 10): each is pulled a
        // good part of the way against the shape energy of a grid pinned all round it.
        let pulled =
            |now: Vec2, rest: Vec2, place: Vec2| now.distance(place) < 0.75 * rest.distance(place);
        assert!(
            pulled(middle, Vec2::new(25.0, 20.0), edge_place),
            "{middle}"
        );
        assert!(
            pulled(fitted[6], Vec2::new(10.0, 10.0), vertex_place),
            "{}",
            fitted[6]
        );
        // An edge from free vertex 6 to pinned vertex 1 (at (10, 0)) held with its middle at
        // (12, 6) asks vertex 6 for 2·(12, 6) − (10, 0) = (14, 12): it moves that way.
        let half_pinned = system.with_holds(&[[6, 1]]).unwrap();
        let fitted = half_pinned
            .solve(&targets, &[Vec2::new(12.0, 6.0)])
            .unwrap();
        let (rest, asked) = (Vec2::new(10.0, 10.0), Vec2::new(14.0, 12.0));
        let way = (fitted[6] - rest).normalize();
        assert!(way.dot((asked - rest).normalize()) > 0.95, "{}", fitted[6]);
        // A hold on two vertices that share no triangle is refused.
        assert!(matches!(
            system.with_holds(&[[6, 18]]),
            Err(SolveError::HoldOffMesh([6, 18]))
        ));
    }

    #[test]
    fn only_the_right_hand_side_changes_between_solves() {
        let (positions, pinned, system) = scale_free_grid(5);
        let stretched: Vec<Vec2> = pinned
            .iter()
            .map(|&v| positions[v as usize].truncate() * Vec2::new(1.5, 1.0))
            .collect();
        let a = system.solve(&stretched, &[]).unwrap();
        let again = system.solve(&stretched, &[]).unwrap();
        assert_eq!(a, again);
        // A non-similar stretch: the middle vertex lands inside, near the stretched middle.
        let middle = a[12];
        assert!(middle.distance(Vec2::new(30.0, 20.0)) < 1.0, "{middle}");
        assert!(matches!(
            system.solve(&stretched[1..], &[]),
            Err(SolveError::TargetCount { .. })
        ));
    }
}
