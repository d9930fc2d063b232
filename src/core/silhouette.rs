//! The silhouette loop S (§3): the template's vertices along the outer boundary of its
//! projection in the fitting view, in order.
//!
//! The projection is rasterised finely (pixel centres only: the outline is snapped to
//! vertices, so sub-pixel coverage would buy nothing) and the outer boundary of its largest
//! region followed along the pixels' edges, counter-clockwise on screen as the contour loop
//! runs; each point of it is then snapped to the nearest vertex on a contour-generator edge
//! (an edge between a triangle facing the viewer and one facing away, or a border edge), and
//! repeats and back-tracking spurs are removed. Following the boundary visits only the
//! pixels on it, where tracing the raster as a picture's contour is (labelled regions,
//! marching squares, resampling) visits every pixel and took a large share of the stage's
//! time (see docs/findings.md).

use super::buckets::Buckets;
use super::contour::{ContourLoop, Regions};
use super::geometry::twice_signed_area_of;
use super::point_grid::PointGrid;
use super::raster::centre_bitmap;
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
/// vertex of a 20k-vertex template. A coarser raster can miss some of them, and the loop
/// then strays from the outline (on the project's templates a lower height misplaced a foot
/// and lost part of a loop's area; see docs/findings.md).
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
    let (width, height) = (size.x as usize, size.y as usize);
    let covered = centre_bitmap(width as u32, height as u32, &triangles);
    let outline = outer_boundary(&covered, width, height).ok_or(SilhouetteError::Degenerate)?;

    let candidates = generator_vertices(mesh, &raster);
    let index = PointGrid::new(&raster, &candidates, 4.0);
    let mut vertices: Vec<u32> = Vec::new();
    // Each loop vertex's position in the loop and the outline point where it was added.
    let mut position_in_loop: Vec<Option<(usize, usize)>> = vec![None; mesh.positions.len()];
    for (step, point) in outline.iter().enumerate() {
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

/// The outer boundary of the largest 4-connected region of the `covered` pixels of a
/// `width` × `height` bitmap, counter-clockwise on screen: the corners and the middles of
/// the pixel edges between the region and the outside, half a pixel apart (pixel (x, y)
/// spans [x, x + 1] × [y, y + 1]). None if no pixel is covered.
fn outer_boundary(covered: &[bool], width: usize, height: usize) -> Option<Vec<Vec2>> {
    // The largest region's first pixel in scan order has the outside above it.
    let regions = Regions::of(width, height, |i| covered[i]);
    let first = regions.firsts[*regions.largest_first().first()? as usize];
    let inside = |x: i64, y: i64| {
        (0..width as i64).contains(&x)
            && (0..height as i64).contains(&y)
            && covered[y as usize * width + x as usize]
    };
    // The pixel beside corner (x, y) toward (±1, ±1).
    let pixel =
        |(x, y): (i64, i64), (qx, qy): (i64, i64)| inside(x + (qx - 1) / 2, y + (qy - 1) / 2);
    // Walk the pixel edges with the region on the right (y down, so heading +x it is
    // below), from the first pixel's top-left corner along its top edge. At each corner,
    // turn right where the pixel ahead on the right is outside (4-connected: a pixel
    // touching only by a corner is another region), left where both ahead are inside.
    let start = ((first % width) as i64, (first / width) as i64);
    let (mut corner, mut heading) = (start, (1i64, 0i64));
    let mut points = Vec::new();
    loop {
        points.push(Vec2::new(corner.0 as f32, corner.1 as f32));
        points.push(Vec2::new(
            corner.0 as f32 + 0.5 * heading.0 as f32,
            corner.1 as f32 + 0.5 * heading.1 as f32,
        ));
        corner = (corner.0 + heading.0, corner.1 + heading.1);
        let right = (-heading.1, heading.0);
        let ahead_right = pixel(corner, (heading.0 + right.0, heading.1 + right.1));
        let ahead_left = pixel(corner, (heading.0 - right.0, heading.1 - right.1));
        heading = if !ahead_right {
            right
        } else if ahead_left {
            (-right.0, -right.1)
        } else {
            heading
        };
        if corner == start && heading == (1, 0) {
            break;
        }
    }
    let mut outline = ContourLoop { points };
    if outline.signed_area() > 0.0 {
        outline.points.reverse();
    }
    Some(outline.points)
}

/// Vertices on contour-generator edges: where a triangle facing the viewer meets one facing
/// away, or on a border edge. Every outer-boundary vertex of the projection is one of these.
fn generator_vertices(mesh: &TriMesh, raster: &[Vec2]) -> Vec<u32> {
    // Facing in raster coordinates (y down): counter-clockwise in the template is clockwise
    // here, so the sign only has to differ between the two sides of an edge.
    let facing: Vec<bool> = mesh
        .triangles
        .iter()
        .map(|&t| twice_signed_area_of(raster, t) < 0.0)
        .collect();
    // Every edge of every triangle with the side it faces, grouped by its low end: within a
    // group, (high end, facing) packed in one number sorts the sides of one edge together.
    let mut sides: Vec<(u32, u32)> = Vec::with_capacity(3 * mesh.triangles.len());
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            sides.push((a.min(b), a.max(b) << 1 | facing[t] as u32));
        }
    }
    let by_low_end = Buckets::of(mesh.positions.len(), &sides);
    let mut on_generator = vec![false; mesh.positions.len()];
    for low in 0..by_low_end.len() {
        for edge in by_low_end.group(low).chunk_by(|p, q| p >> 1 == q >> 1) {
            let front = edge.iter().filter(|&&side| side & 1 == 1).count();
            if (front > 0 && front < edge.len()) || edge.len() == 1 {
                on_generator[low] = true;
                on_generator[(edge[0] >> 1) as usize] = true;
            }
        }
    }
    (0..mesh.positions.len() as u32)
        .filter(|&v| on_generator[v as usize])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bitmap from rows of `#` (covered) and `.`.
    fn bitmap(rows: &[&str]) -> (Vec<bool>, usize, usize) {
        let covered = rows
            .iter()
            .flat_map(|r| r.chars().map(|c| c == '#'))
            .collect();
        (covered, rows[0].len(), rows.len())
    }

    #[test]
    fn the_outer_boundary_follows_the_largest_region_round_its_notches() {
        // A U (7 pixels, with a notch from the top), a pixel touching it only by a corner
        // and a hole-free pair apart: the U is the largest 4-connected region.
        let (covered, width, height) =
            bitmap(&["........", ".#.#..##", ".#.#....", ".###....", "....#..."]);
        let outline = outer_boundary(&covered, width, height).unwrap();
        let area = ContourLoop {
            points: outline.clone(),
        }
        .signed_area();
        // Counter-clockwise on screen (negative in y-down coordinates), enclosing the U's 7
        // pixels; 16 pixel edges round it, two points each.
        assert!((area + 7.0).abs() < 1e-4, "area {area}");
        assert_eq!(outline.len(), 32);
        // Every point lies on the U's pixels' edges, none beyond them.
        for p in &outline {
            assert!(p.x >= 1.0 && p.x <= 4.0 && p.y >= 1.0 && p.y <= 4.0, "{p}");
        }
        // The notch is followed down to its bottom, between the U's arms.
        assert!(outline.contains(&Vec2::new(2.5, 3.0)));
        assert_eq!(outer_boundary(&[false; 6], 3, 2), None);
    }
}
