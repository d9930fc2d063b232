//! Polygonising an implicit surface by surface nets (Gibson 1998, "Constrained elastic surface
//! nets"): one vertex in each grid cell that the surface crosses, one quad across each crossed
//! grid edge. On a field whose zero set lies inside the grid this gives a closed mesh; the
//! vertices are then relaxed and projected back onto the surface, so the triangles are even
//! and lie on the surface exactly.

use bevy::math::{IVec3, UVec3, Vec3};
use std::collections::HashMap;

/// A regular grid of sample points: `origin + spacing * (i, j, k)` for `i < size.x` etc.
#[derive(Clone, Copy, Debug)]
pub struct Grid {
    pub origin: Vec3,
    pub spacing: f32,
    pub size: UVec3,
}

impl Grid {
    fn point(&self, cell: IVec3) -> Vec3 {
        self.origin + cell.as_vec3() * self.spacing
    }

    fn linear(&self, cell: IVec3) -> usize {
        let s = self.size.as_ivec3();
        (cell.x + s.x * (cell.y + s.y * cell.z)) as usize
    }
}

/// A triangle mesh with vertices on the surface.
pub struct SurfaceMesh {
    pub positions: Vec<Vec3>,
    /// Counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// The eight corners of a cell, as offsets.
const CORNERS: [IVec3; 8] = [
    IVec3::new(0, 0, 0),
    IVec3::new(1, 0, 0),
    IVec3::new(0, 1, 0),
    IVec3::new(1, 1, 0),
    IVec3::new(0, 0, 1),
    IVec3::new(1, 0, 1),
    IVec3::new(0, 1, 1),
    IVec3::new(1, 1, 1),
];

/// The twelve cell edges, as pairs of corner numbers.
const EDGES: [(usize, usize); 12] = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// Polygonises the zero set of `field` sampled on `grid`.
///
/// `field` is negative inside. `relax_steps` rounds of moving each vertex halfway to the mean
/// of its neighbours, each followed by a projection onto the surface, even out the triangles.
pub fn polygonise(
    grid: Grid,
    field: impl Fn(Vec3) -> f32,
    gradient: impl Fn(Vec3) -> Vec3,
    relax_steps: usize,
) -> SurfaceMesh {
    let size = grid.size.as_ivec3();
    let mut samples = Vec::with_capacity((size.x * size.y * size.z) as usize);
    for k in 0..size.z {
        for j in 0..size.y {
            for i in 0..size.x {
                samples.push(field(grid.point(IVec3::new(i, j, k))));
            }
        }
    }
    let sample = |cell: IVec3| samples[grid.linear(cell)];

    // One vertex per crossed cell, at the mean of its edge crossings.
    let mut vertex_of_cell: HashMap<IVec3, u32> = HashMap::new();
    let mut positions = Vec::new();
    for k in 0..size.z - 1 {
        for j in 0..size.y - 1 {
            for i in 0..size.x - 1 {
                let cell = IVec3::new(i, j, k);
                let values = CORNERS.map(|c| sample(cell + c));
                let mut sum = Vec3::ZERO;
                let mut crossings = 0;
                for (a, b) in EDGES {
                    let (va, vb) = (values[a], values[b]);
                    if (va < 0.0) != (vb < 0.0) {
                        let t = va / (va - vb);
                        let pa = grid.point(cell + CORNERS[a]);
                        let pb = grid.point(cell + CORNERS[b]);
                        sum += pa + (pb - pa) * t;
                        crossings += 1;
                    }
                }
                if crossings > 0 {
                    vertex_of_cell.insert(cell, positions.len() as u32);
                    positions.push(sum / crossings as f32);
                }
            }
        }
    }

    // One quad per crossed grid edge, joining the four cells around it.
    let mut triangles = Vec::new();
    let axes = [IVec3::X, IVec3::Y, IVec3::Z];
    for k in 1..size.z - 1 {
        for j in 1..size.y - 1 {
            for i in 1..size.x - 1 {
                let start = IVec3::new(i, j, k);
                let inside = sample(start) < 0.0;
                for (axis_index, &axis) in axes.iter().enumerate() {
                    let end = start + axis;
                    if end.cmpge(size).any() || inside == (sample(end) < 0.0) {
                        continue;
                    }
                    let u = axes[(axis_index + 1) % 3];
                    let v = axes[(axis_index + 2) % 3];
                    let cells = [start, start - u, start - u - v, start - v];
                    let quad = cells.map(|c| vertex_of_cell[&c]);
                    // (u, v, axis) is right-handed, so this order faces +axis; flip it to face
                    // outwards, the way the field grows.
                    let quad = if inside {
                        quad
                    } else {
                        [quad[0], quad[3], quad[2], quad[1]]
                    };
                    triangles.extend(split_quad(&positions, quad));
                }
            }
        }
    }

    let mut mesh = SurfaceMesh {
        positions,
        triangles,
    };
    for _ in 0..relax_steps {
        relax(&mut mesh);
        project(&mut mesh, &field, &gradient);
    }
    project(&mut mesh, &field, &gradient);
    mesh
}

/// Two triangles of a quad, split along its shorter diagonal.
fn split_quad(positions: &[Vec3], [a, b, c, d]: [u32; 4]) -> [[u32; 3]; 2] {
    let p = |i: u32| positions[i as usize];
    if p(a).distance_squared(p(c)) <= p(b).distance_squared(p(d)) {
        [[a, b, c], [a, c, d]]
    } else {
        [[a, b, d], [b, c, d]]
    }
}

/// Moves each vertex halfway to the mean of its neighbours.
fn relax(mesh: &mut SurfaceMesh) {
    let mut sums = vec![Vec3::ZERO; mesh.positions.len()];
    let mut counts = vec![0u32; mesh.positions.len()];
    for tri in &mesh.triangles {
        for e in 0..3 {
            let (a, b) = (tri[e] as usize, tri[(e + 1) % 3] as usize);
            sums[a] += mesh.positions[b];
            sums[b] += mesh.positions[a];
            counts[a] += 1;
            counts[b] += 1;
        }
    }
    for ((p, sum), count) in mesh.positions.iter_mut().zip(sums).zip(counts) {
        if count > 0 {
            *p = (*p + sum / count as f32) * 0.5;
        }
    }
}

/// Newton steps along the gradient put each vertex on the zero set.
fn project(mesh: &mut SurfaceMesh, field: &impl Fn(Vec3) -> f32, gradient: &impl Fn(Vec3) -> Vec3) {
    for p in &mut mesh.positions {
        for _ in 0..4 {
            let g = gradient(*p);
            let g2 = g.length_squared();
            if g2 < 1e-12 {
                break;
            }
            *p -= g * (field(*p) / g2);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn sphere_becomes_a_closed_mesh_on_its_surface() {
        let radius = 0.3;
        let field = |p: Vec3| p.length() - radius;
        let gradient = |p: Vec3| p.normalize_or_zero();
        let grid = Grid {
            origin: Vec3::splat(-0.4),
            spacing: 0.04,
            size: UVec3::splat(21),
        };
        let mesh = polygonise(grid, field, gradient, 2);
        assert!(mesh.positions.len() > 100);
        for p in &mesh.positions {
            assert!((p.length() - radius).abs() < 1e-4, "{p} is off the sphere");
        }
        let mut edges = HashSet::new();
        for t in &mesh.triangles {
            // Outward: the face normal agrees with the position on a sphere about the origin.
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
            for e in 0..3 {
                assert!(edges.insert((t[e], t[(e + 1) % 3])));
            }
        }
        assert!(
            edges.iter().all(|&(a, b)| edges.contains(&(b, a))),
            "not closed"
        );
    }
}
