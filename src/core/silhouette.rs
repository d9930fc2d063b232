//! The silhouette loop S (§3): the template's vertices along the outer boundary of its
//! projection in the fitting view, in order.
//!
//! The projection is rasterised finely (pixel centres only: the outline is snapped to
//! vertices, so sub-pixel coverage would buy nothing) and its outer outline traced (as the
//! contour loop is, so both loops run the same way round); each outline point is then snapped to the nearest
//! vertex on a contour-generator edge (an edge between a triangle facing the viewer and one
//! facing away, or a border edge), and repeats and back-tracking spurs are removed.

use super::contour::contour_loop;
use super::point_grid::PointGrid;
use super::raster::centre_coverage;
use super::template::TriMesh;
use super::view::FittingView;
use bevy::math::Vec2;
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

/// How many rings of the snapping grid's 4-pixel cells a traced outline point looks through
/// for its silhouette vertex.
const SNAP_RINGS: i64 = 8;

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
    let mut position_in_loop: Vec<Option<(usize, usize)>> = vec![None; mesh.positions.len()];
    for (step, point) in outline.points.iter().enumerate() {
        let Some(v) = index.nearest(*point, SNAP_RINGS) else {
            continue;
        };
        if vertices.last() == Some(&v) {
            continue;
        }
        if let Some((earlier, added_at)) = position_in_loop[v as usize] {
            // Back at a vertex passed a moment ago: drop the spur in between. A vertex met
            // again much later (the loop closing on its start) is simply not repeated.
            if step - added_at <= SPUR_POINTS {
                for dropped in vertices.drain(earlier + 1..) {
                    position_in_loop[dropped as usize] = None;
                }
            }
            continue;
        }
        position_in_loop[v as usize] = Some((vertices.len(), step));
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
    // Every edge of every triangle with the side it faces, packed as (low end, high end,
    // facing) in one integer: sorted, the sides of one edge are neighbours.
    let mut sides: Vec<u64> = Vec::with_capacity(3 * mesh.triangles.len());
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            sides.push((a.min(b) as u64) << 33 | (a.max(b) as u64) << 1 | facing[t] as u64);
        }
    }
    sides.sort_unstable();
    let mut on_generator = vec![false; mesh.positions.len()];
    for edge in sides.chunk_by(|p, q| p >> 1 == q >> 1) {
        let front = edge.iter().filter(|&&side| side & 1 == 1).count();
        if (front > 0 && front < edge.len()) || edge.len() == 1 {
            on_generator[(edge[0] >> 33) as usize] = true;
            on_generator[(edge[0] >> 1 & 0xffff_ffff) as usize] = true;
        }
    }
    (0..mesh.positions.len() as u32)
        .filter(|&v| on_generator[v as usize])
        .collect()
}
