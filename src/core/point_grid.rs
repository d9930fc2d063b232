//! A uniform grid of cells over a set of points, for nearest-point queries that look only
//! at the cells round the query: the silhouette's snapping of traced outline points to
//! template vertices, and the skin fit's nearest contour point for every vertex that left
//! the outline.

use bevy::math::Vec2;

/// A grid over some of the points; cell `c`'s members are `members[starts[c]..starts[c + 1]]`.
pub(crate) struct PointGrid<'a> {
    points: &'a [Vec2],
    cell: f32,
    /// The corner of cell (0, 0): a multiple of `cell`.
    origin: Vec2,
    columns: i64,
    rows: i64,
    starts: Vec<usize>,
    members: Vec<u32>,
}

impl<'a> PointGrid<'a> {
    /// A grid of `cell`-sized cells over `members` of `points` (finite).
    pub(crate) fn new(points: &'a [Vec2], members: &[u32], cell: f32) -> Self {
        let at = |m: &u32| points[*m as usize];
        let least = members.iter().map(at).fold(Vec2::INFINITY, Vec2::min);
        let most = members.iter().map(at).fold(Vec2::NEG_INFINITY, Vec2::max);
        let (origin, columns, rows) = if members.is_empty() {
            (Vec2::ZERO, 0, 0)
        } else {
            let origin = (least / cell).floor() * cell;
            let span = ((most - origin) / cell).floor();
            (origin, span.x as i64 + 1, span.y as i64 + 1)
        };
        let cell_of = |m: u32| {
            let c = ((points[m as usize] - origin) / cell).floor();
            (c.y as i64 * columns + c.x as i64) as usize
        };
        // Counting sort of the members by cell.
        let mut starts = vec![0usize; (columns * rows) as usize + 1];
        for &m in members {
            starts[cell_of(m) + 1] += 1;
        }
        for c in 1..starts.len() {
            starts[c] += starts[c - 1];
        }
        let mut filled = starts.clone();
        let mut sorted = vec![0u32; members.len()];
        for &m in members {
            let c = cell_of(m);
            sorted[filled[c]] = m;
            filled[c] += 1;
        }
        PointGrid {
            points,
            cell,
            origin,
            columns,
            rows,
            starts,
            members: sorted,
        }
    }

    /// The member nearest `p` (ties to the lower index, so the answer is the same from run
    /// to run), searching square rings of cells outward from `p`'s own, at most `reach`
    /// rings from it; `None` where none lies within them, or `p` is not finite.
    pub(crate) fn nearest(&self, p: Vec2, reach: i64) -> Option<u32> {
        if !p.is_finite() || self.members.is_empty() {
            return None;
        }
        let here = ((p - self.origin) / self.cell).floor();
        let (cx, cy) = (here.x as i64, here.y as i64);
        // The rings before the grid's nearest cell are empty; the last reaches its farthest.
        let gap = |c: i64, count: i64| (-c).max(c - (count - 1)).max(0);
        let first = gap(cx, self.columns).max(gap(cy, self.rows));
        let last = [cx, self.columns - 1 - cx, cy, self.rows - 1 - cy]
            .map(i64::abs)
            .into_iter()
            .max()
            .unwrap_or(0)
            .min(reach);
        let mut best: Option<(f32, u32)> = None;
        let visit = |best: &mut Option<(f32, u32)>, x: i64, y: i64| {
            let c = (y * self.columns + x) as usize;
            for &m in &self.members[self.starts[c]..self.starts[c + 1]] {
                let d = self.points[m as usize].distance_squared(p);
                if best.is_none_or(|(bd, bm)| d < bd || (d == bd && m < bm)) {
                    *best = Some((d, m));
                }
            }
        };
        for ring in first..=last {
            let columns = (cx - ring).max(0)..=(cx + ring).min(self.columns - 1);
            for y in (cy - ring).max(0)..=(cy + ring).min(self.rows - 1) {
                if y == cy - ring || y == cy + ring {
                    // The ring's top and bottom rows whole.
                    columns.clone().for_each(|x| visit(&mut best, x, y));
                } else {
                    // Its other rows at both ends.
                    for x in [cx - ring, cx + ring] {
                        if columns.contains(&x) {
                            visit(&mut best, x, y);
                        }
                    }
                }
            }
            // Every cell of the next ring is at least `ring` cells away.
            if best.is_some_and(|(d, _)| d <= (ring as f32 * self.cell).powi(2)) {
                break;
            }
        }
        best.map(|(_, m)| m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_finds_the_nearest_point() {
        // A circle of 500 points, radius 100; every query's answer against all points.
        let points: Vec<Vec2> = (0..500)
            .map(|i| {
                let a = i as f32 / 500.0 * std::f32::consts::TAU;
                Vec2::new(120.0 + 100.0 * a.cos(), 130.0 + 100.0 * a.sin())
            })
            .collect();
        let all: Vec<u32> = (0..500).collect();
        let grid = PointGrid::new(&points, &all, 8.0);
        for k in 0..400 {
            let p = Vec2::new((k * 37 % 400) as f32 - 60.0, (k * 53 % 390) as f32 - 50.0);
            let brute = points
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.distance_squared(p).total_cmp(&b.1.distance_squared(p)))
                .unwrap()
                .0 as u32;
            assert_eq!(grid.nearest(p, i64::MAX), Some(brute), "{p}");
        }
        // Far away: the nearest point on the circle, straight towards its centre.
        let far = grid.nearest(Vec2::new(120.0, 1.0e6), i64::MAX).unwrap();
        assert!(points[far as usize].distance(Vec2::new(120.0, 230.0)) < 1.5);
        // Out of reach, not finite, or an empty grid: none.
        assert_eq!(grid.nearest(Vec2::new(120.0, 1.0e6), 8), None);
        assert_eq!(grid.nearest(Vec2::NAN, i64::MAX), None);
        assert_eq!(
            PointGrid::new(&points, &[], 8.0).nearest(Vec2::ZERO, i64::MAX),
            None
        );
    }
}
