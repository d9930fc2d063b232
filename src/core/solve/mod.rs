//! Quadratic energies over 2D vertex positions and their sparse solves: assembled once for a
//! set of pinned vertices, factored for any set of held ones, then minimised for any pinned
//! positions and held places by one right-hand side and two triangular solves
//! (`quadratic`); on large meshes from a single-precision copy of the factor on two
//! threads (`supernodal`). The skin fit (§4.2) poses its problems here; nothing here knows
//! of the fit.

mod quadratic;
mod supernodal;

pub use quadratic::{EnergyMatrix, FactoredEnergy, TriangleBlock};

use thiserror::Error;

/// The weight of a held vertex's pull against the energy (whose terms are about one per
/// triangle corner): strong enough to keep the vertex within a pixel or so of its place.
pub const HOLD_WEIGHT: f64 = 10.0;

/// The weight of every vertex's pull toward its rest position, ε·|z − z_rest|²: it keeps
/// H_ff positive definite where a piece of the mesh touches no pinned vertex (the piece then
/// stays where it was), and is far too small to move anything else.
pub const REGULARISATION: f64 = 1e-9;

/// Why a system could not be set up or solved.
#[derive(Debug, Error, PartialEq)]
pub enum SolveError {
    #[error("no vertex is pinned: the system needs at least one constraint")]
    Unconstrained,
    #[error("the system could not be factored: {0}")]
    Factorisation(String),
    #[error("{given} positions were given for {expected} pinned vertices or holds")]
    TargetCount { given: usize, expected: usize },
    #[error("vertices {} and {} were held as an edge, but no triangle or bridge joins them", .0[0], .0[1])]
    HoldOffMesh([u32; 2]),
}

/// A test mesh: a grid of vertices split into triangles.
#[cfg(test)]
pub(crate) mod test_grid {
    use bevy::math::Vec3;

    /// A grid of `n`×`n` vertices, 10 px apart, split into triangles.
    pub fn grid(n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let positions = (0..n * n)
            .map(|i| Vec3::new((i % n) as f32, (i / n) as f32, 0.0) * 10.0)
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

    /// Triangle t's share of a test energy: a Laplacian and a complex relation
    /// |z_a + c₁·z_b + c₂·z_c|² (Hermitian, not real; positive semidefinite).
    pub fn complex_block(t: usize) -> [[faer::c64; 3]; 3] {
        use faer::c64;
        let turn = 0.1 * (t % 7) as f64;
        let relation = [
            c64::new(1.0, 0.0),
            c64::new(-0.6, 0.2 + turn),
            c64::new(-0.4, -0.2 - turn),
        ];
        std::array::from_fn(|a| {
            std::array::from_fn(|b| {
                let laplacian = if a == b { 2.0 } else { -1.0 };
                relation[a].conj() * relation[b] + c64::new(laplacian, 0.0)
            })
        })
    }

    /// The vertices on the grid's border.
    pub fn border(n: u32) -> Vec<u32> {
        (0..n * n)
            .filter(|i| i % n == 0 || i % n == n - 1 || i / n == 0 || i / n == n - 1)
            .collect()
    }
}
