//! The silhouette loop S (§3): the template's vertices along the outer boundary of its
//! projection in the fitting view, in order.
//!
//! The projection is rasterised finely (pixel centres only: the outline is snapped to
//! vertices, so sub-pixel coverage would buy nothing) and its outer outline traced (as the
//! contour loop is, so both loops run the same way round); each outline point is then snapped to the nearest
//! vertex on a contour-generator edge (an edge between a triangle facing the viewer and one
//! facing away, or a border edge), and repeats and back-tracking spurs are removed.

use super::contour::contour_loop;
use super::raster::centre_coverage;
use super::template::TriMesh;
use super::view::FittingView;
use bevy::math::Vec2;
use std::collections::HashMap;
use thiserror::Error;

/// Silhouette vertices, counter-clockwise on screen (as the contour loop).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SilhouetteLoop {
    pub vertices: Vec<u32>,
}

/// Why no silhouette loop could be found.
#[derive(Debug, Error, PartialEq)]
pub enum SilhouetteError {
    #[error("the template's projection is empty or degenerate in the fitting view")]
    Degenerate,
}

/// Height (raster pixels) the projection is traced at: fine enough to pass every silhouette
/// vertex of a 20k-vertex template (the mannequin's loop has 965 vertices traced at this
/// height, 962 at 1600).
const TRACE_HEIGHT: f32 = 1200.0;

/// The longest back-and-forth (in traced outline points, half a raster pixel apart) treated
/// as a spur of the outline.
const SPUR_POINTS: usize = 64;

/// The silhouette loop of `mesh` seen through `view`.
pub fn silhouette_loop(
    mesh: &TriMesh,
    view: &FittingView,
) -> Result<SilhouetteLoop, SilhouetteError> {
    let projected: Vec<Vec2> = mesh.positions.iter().map(|&p| view.project_xy(p)).collect();
    let (lo, hi) = projected.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let span = hi - lo;
    if !(span.x > 0.0 && span.y > 0.0 && span.is_finite()) {
        return Err(SilhouetteError::Degenerate);
    }
    // Raster frame: the projection scaled to TRACE_HEIGHT with a margin.
    let zoom = TRACE_HEIGHT / span.y.max(span.x);
    let margin = 4.0;
    let to_raster = |p: Vec2| (p - lo) * zoom + Vec2::splat(margin);
    let raster: Vec<Vec2> = projected.iter().map(|&p| to_raster(p)).collect();
    let size = (span * zoom + Vec2::splat(2.0 * margin)).ceil();
    let triangles: Vec<[Vec2; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| raster[i as usize]))
        .collect();
    let coverage = centre_coverage(size.x as u32, size.y as u32, &triangles);
    let outline = contour_loop(&coverage, 0.5).map_err(|_| SilhouetteError::Degenerate)?;

    let candidates = generator_vertices(mesh, &raster);
    let index = PointGrid::new(&raster, &candidates, 4.0);
    let mut vertices: Vec<u32> = Vec::new();
    // Each loop vertex's position in the loop and the outline point where it was added.
    let mut position_in_loop: HashMap<u32, (usize, usize)> = HashMap::new();
    for (step, point) in outline.points.iter().enumerate() {
        let Some(v) = index.nearest(point) else {
            continue;
        };
        if vertices.last() == Some(&v) {
            continue;
        }
        if let Some(&(earlier, added_at)) = position_in_loop.get(&v) {
            // Back at a vertex passed a moment ago: drop the spur in between. A vertex met
            // again much later (the loop closing on its start) is simply not repeated.
            if step - added_at <= SPUR_POINTS {
                for dropped in vertices.drain(earlier + 1..) {
                    position_in_loop.remove(&dropped);
                }
            }
            continue;
        }
        position_in_loop.insert(v, (vertices.len(), step));
        vertices.push(v);
    }
    if vertices.len() < 3 {
        return Err(SilhouetteError::Degenerate);
    }
    Ok(SilhouetteLoop { vertices })
}

/// Vertices on contour-generator edges: where a triangle facing the viewer meets one facing
/// away, or on a border edge. Every outer-boundary vertex of the projection is one of these.
fn generator_vertices(mesh: &TriMesh, raster: &[Vec2]) -> Vec<u32> {
    // Facing in raster coordinates (y down): counter-clockwise in the template is clockwise
    // here, so the sign only has to differ between the two sides of an edge.
    let facing: Vec<bool> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| raster[i as usize]);
            (b - a).perp_dot(c - a) < 0.0
        })
        .collect();
    let mut sides: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            let entry = sides.entry((a.min(b), a.max(b))).or_insert((0, 0));
            if facing[t] {
                entry.0 += 1;
            } else {
                entry.1 += 1;
            }
        }
    }
    let mut on_generator = vec![false; mesh.positions.len()];
    for (&(a, b), &(front, back)) in &sides {
        if (front > 0 && back > 0) || front + back == 1 {
            on_generator[a as usize] = true;
            on_generator[b as usize] = true;
        }
    }
    (0..mesh.positions.len() as u32)
        .filter(|&v| on_generator[v as usize])
        .collect()
}

/// A uniform grid over some of the points, for nearest-point queries.
struct PointGrid<'a> {
    points: &'a [Vec2],
    cell: f32,
    cells: HashMap<(i64, i64), Vec<u32>>,
}

impl<'a> PointGrid<'a> {
    fn new(points: &'a [Vec2], members: &[u32], cell: f32) -> Self {
        let mut cells: HashMap<(i64, i64), Vec<u32>> = HashMap::new();
        for &m in members {
            let p = points[m as usize] / cell;
            cells
                .entry((p.x.floor() as i64, p.y.floor() as i64))
                .or_default()
                .push(m);
        }
        PointGrid {
            points,
            cell,
            cells,
        }
    }

    /// The nearest member, searching rings of cells outward (up to 8 cells away).
    fn nearest(&self, p: &Vec2) -> Option<u32> {
        let (cx, cy) = (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
        );
        let mut best: Option<(f32, u32)> = None;
        for ring in 0..=8i64 {
            for dy in -ring..=ring {
                for dx in -ring..=ring {
                    if dx.abs().max(dy.abs()) != ring {
                        continue;
                    }
                    for &m in self.cells.get(&(cx + dx, cy + dy)).into_iter().flatten() {
                        let d = self.points[m as usize].distance_squared(*p);
                        // Ties go to the lower index, so the result is deterministic.
                        if best.is_none_or(|(bd, bm)| d < bd || (d == bd && m < bm)) {
                            best = Some((d, m));
                        }
                    }
                }
            }
            // Anything in a further ring is at least `ring * cell` away.
            if let Some((d, _)) = best
                && d.sqrt() <= ring as f32 * self.cell
            {
                break;
            }
        }
        best.map(|(_, m)| m)
    }
}
