//! The contour loop C (§3): the outline of the character cut out of the picture, as a closed,
//! evenly resampled polygon with sub-pixel accuracy.
//!
//! The mask's coverage (alpha, or a separate mask) is thresholded at one half to find the
//! character's largest connected region; its outer boundary (the loop enclosing the most
//! area: holes' loops lie inside it) is traced by marching squares on the coverage itself,
//! so edge pixels place the outline between pixel centres. Loops run counter-clockwise as
//! seen on screen (x right, y down).

use super::mask::{CoverageMask, THRESHOLD};
use bevy::math::Vec2;
use thiserror::Error;

/// A closed polygon in picture pixels; the last point connects back to the first.
#[derive(Clone, Debug, PartialEq)]
pub struct ContourLoop {
    pub points: Vec<Vec2>,
}

impl ContourLoop {
    /// The signed area (shoelace) in picture coordinates: negative for a loop that runs
    /// counter-clockwise on screen, since y points down.
    pub fn signed_area(&self) -> f32 {
        let n = self.points.len();
        (0..n)
            .map(|i| self.points[i].perp_dot(self.points[(i + 1) % n]))
            .sum::<f32>()
            * 0.5
    }

    pub fn perimeter(&self) -> f32 {
        let n = self.points.len();
        (0..n)
            .map(|i| self.points[i].distance(self.points[(i + 1) % n]))
            .sum()
    }

    /// The same outline with points every `spacing` pixels of arc length (the last gap takes
    /// the remainder), starting at the first point.
    pub fn resampled(&self, spacing: f32) -> ContourLoop {
        let perimeter = self.perimeter();
        let count = ((perimeter / spacing).round() as usize).max(3);
        let step = perimeter / count as f32;
        let n = self.points.len();
        let mut points = Vec::with_capacity(count);
        let (mut edge, mut along) = (0, 0.0);
        for k in 0..count {
            let target = k as f32 * step;
            // Walk to the edge holding `target`, then interpolate on it.
            loop {
                let (a, b) = (self.points[edge % n], self.points[(edge + 1) % n]);
                let length = a.distance(b);
                if along + length >= target || edge >= n {
                    let t = if length > 0.0 {
                        (target - along) / length
                    } else {
                        0.0
                    };
                    points.push(a.lerp(b, t.clamp(0.0, 1.0)));
                    break;
                }
                along += length;
                edge += 1;
            }
        }
        ContourLoop { points }
    }

    /// The arc length from the first point to each point.
    pub fn arc_lengths(&self) -> Vec<f32> {
        let mut along = 0.0;
        let mut lengths = Vec::with_capacity(self.points.len());
        for (i, p) in self.points.iter().enumerate() {
            if i > 0 {
                along += self.points[i - 1].distance(*p);
            }
            lengths.push(along);
        }
        lengths
    }

    /// The point at arc length `s` from the first point (taken round the loop).
    pub fn point_at(&self, s: f32) -> Vec2 {
        self.points_at(&[s])[0]
    }

    /// The points at each of the arc lengths `arcs` (taken round the loop), the loop measured
    /// once for them all: a silhouette fit asks for a thousand. The loop must have a point.
    pub fn points_at(&self, arcs: &[f32]) -> Vec<Vec2> {
        let along = self.arc_lengths();
        let perimeter = self.perimeter();
        arcs.iter()
            .map(|&s| point_at_arc(&self.points, &along, perimeter, s))
            .collect()
    }

    /// The arc length of the point of the loop nearest to `p`.
    pub fn arc_position(&self, p: Vec2) -> f32 {
        let n = self.points.len();
        let (mut best, mut best_s, mut along) = (f32::INFINITY, 0.0, 0.0);
        for i in 0..n {
            let (a, b) = (self.points[i], self.points[(i + 1) % n]);
            let ab = b - a;
            let length = ab.length();
            let t = if length > 0.0 {
                ((p - a).dot(ab) / (length * length)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = p.distance_squared(a + ab * t);
            if d < best {
                best = d;
                best_s = along + t * length;
            }
            along += length;
        }
        best_s
    }

    /// The point of the loop nearest to `p`: where a point dragged to `p` along the loop
    /// goes.
    pub fn nearest_point(&self, p: Vec2) -> Vec2 {
        self.point_at(self.arc_position(p))
    }

    /// The bounding box's corners (least and greatest coordinates).
    pub fn bounds(&self) -> (Vec2, Vec2) {
        self.points.iter().fold(
            (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }
}

/// The point at arc length `s` (taken round the loop) of the closed polygon `points`, whose
/// points lie at arc lengths `along` on a loop of `perimeter`.
pub(crate) fn point_at_arc(points: &[Vec2], along: &[f32], perimeter: f32, s: f32) -> Vec2 {
    let s = s.rem_euclid(perimeter.max(f32::MIN_POSITIVE));
    let i = along.partition_point(|&a| a <= s).saturating_sub(1);
    let (a, b) = (points[i], points[(i + 1) % points.len()]);
    let length = a.distance(b);
    if length > 0.0 {
        a.lerp(b, ((s - along[i]) / length).min(1.0))
    } else {
        a
    }
}

/// What was wrong with a mask.
#[derive(Debug, Error, PartialEq)]
pub enum ContourError {
    #[error(
        "the mask is empty: no pixel reaches half coverage; give the picture an alpha channel with the character opaque, or a mask with the character white"
    )]
    Empty,
    #[error(
        "the mask covers the whole picture: nothing is cut out; make the background transparent (or black in a separate mask), or have the mask estimated from the background (`--mask auto`, `MaskSource::Automatic`), so the character's outline can be found"
    )]
    Full,
}

/// Default spacing of contour points, in pixels.
pub const DEFAULT_SPACING: f32 = 2.0;

/// The contour loop of the character's largest region, resampled every `spacing` pixels.
pub fn contour_loop(mask: &CoverageMask, spacing: f32) -> Result<ContourLoop, ContourError> {
    // No other region is that large: only the largest is traced.
    let mut parts = part_contours(mask, spacing, usize::MAX)?;
    Ok(parts.swap_remove(0))
}

/// One contour loop for each separate region of at least `min_pixels` pixels (occluding parts
/// drawn apart, §3), largest first. The largest region is always returned.
pub fn part_contours(
    mask: &CoverageMask,
    spacing: f32,
    min_pixels: usize,
) -> Result<Vec<ContourLoop>, ContourError> {
    let regions = Regions::of(mask.width as usize, mask.height as usize, |i| {
        mask.values()[i] >= THRESHOLD
    });
    let covered: usize = regions.sizes.iter().sum();
    if covered == 0 {
        return Err(ContourError::Empty);
    }
    if covered == (mask.width * mask.height) as usize {
        return Err(ContourError::Full);
    }
    let mut loops = Vec::new();
    for (rank, region) in regions.largest_first().into_iter().enumerate() {
        if rank > 0 && regions.sizes[region as usize] < min_pixels {
            break;
        }
        let field = region_field(mask, &regions, region);
        loops.push(outer_boundary(&field).resampled(spacing));
    }
    Ok(loops)
}

/// The 4-connected regions of covered pixels, found on the rows' runs of covered pixels
/// (union–find over runs that overlap the row above) rather than pixel by pixel: each run's
/// region (numbered in scan order of the regions' first pixels), each region's size and its
/// first pixel in scan order (which has no pixel of the region above it or to its left).
pub(crate) struct Regions {
    width: usize,
    runs: Vec<Run>,
    pub sizes: Vec<usize>,
    pub firsts: Vec<usize>,
}

/// Covered pixels `start..end` (indices row by row), all in one row, and their region.
struct Run {
    start: usize,
    end: usize,
    region: u32,
}

impl Regions {
    /// The regions of the pixels of a `width` × `height` grid (row by row) that are `covered`.
    pub fn of(width: usize, height: usize, covered: impl Fn(usize) -> bool) -> Regions {
        let mut runs: Vec<Run> = Vec::new();
        // Each run's parent in the union–find, toward the earliest run of its region.
        let mut parent: Vec<usize> = Vec::new();
        fn root(parent: &mut [usize], mut r: usize) -> usize {
            while parent[r] != r {
                parent[r] = parent[parent[r]];
                r = parent[r];
            }
            r
        }
        let mut row_above = 0..0;
        for y in 0..height {
            let line = y * width;
            let first_run = runs.len();
            let mut x = 0;
            while x < width {
                let start = x;
                while x < width && covered(line + x) {
                    x += 1;
                }
                if x > start {
                    runs.push(Run {
                        start: line + start,
                        end: line + x,
                        region: 0,
                    });
                    parent.push(parent.len());
                }
                // Pixel x is not covered (or past the row): the next run starts after it.
                x += 1;
            }
            // Runs of this row and the row above that share a column are one region.
            let mut above = row_above.start;
            for r in first_run..runs.len() {
                let (start, end) = (runs[r].start - line, runs[r].end - line);
                while above < row_above.end && runs[above].end - (line - width) <= start {
                    above += 1;
                }
                let mut q = above;
                while q < row_above.end && runs[q].start - (line - width) < end {
                    let (a, b) = (root(&mut parent, q), root(&mut parent, r));
                    parent[a.max(b)] = a.min(b);
                    q += 1;
                }
            }
            row_above = first_run..runs.len();
        }
        let (mut sizes, mut firsts) = (Vec::new(), Vec::new());
        for r in 0..runs.len() {
            let earliest = root(&mut parent, r);
            let region = if earliest == r {
                sizes.push(0);
                firsts.push(runs[r].start);
                sizes.len() - 1
            } else {
                runs[earliest].region as usize
            };
            runs[r].region = region as u32;
            sizes[region] += runs[r].end - runs[r].start;
        }
        Regions {
            width,
            runs,
            sizes,
            firsts,
        }
    }

    /// The pixels of `region`, as (x, y, length) runs along the rows.
    pub fn runs_of(&self, region: u32) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        self.runs
            .iter()
            .filter(move |run| run.region == region)
            .map(|run| {
                (
                    run.start % self.width,
                    run.start / self.width,
                    run.end - run.start,
                )
            })
    }

    /// Region numbers, largest first; equal sizes keep their scan order, so the result is
    /// deterministic.
    pub fn largest_first(&self) -> Vec<u32> {
        let mut order: Vec<u32> = (0..self.sizes.len() as u32).collect();
        order.sort_by_key(|&r| std::cmp::Reverse(self.sizes[r as usize]));
        order
    }
}

/// The coverage of one region on a grid padded by one empty pixel on each side (so every
/// boundary closes). Pixels of other regions count as background, but the region's own soft
/// edge pixels keep their coverage.
struct Field {
    width: i64,
    height: i64,
    values: Vec<f32>,
}

impl Field {
    fn get(&self, x: i64, y: i64) -> f32 {
        self.values[(y * self.width + x) as usize]
    }
}

/// The largest coverage that still counts as background.
const BELOW_THRESHOLD: f32 = THRESHOLD * 0.999;

fn region_field(mask: &CoverageMask, regions: &Regions, region: u32) -> Field {
    let (mw, mh) = (mask.width as usize, mask.height as usize);
    let (w, h) = (mw + 2, mh + 2);
    let mut member = vec![false; w * h];
    for (x, y, length) in regions.runs_of(region) {
        let at = (y + 1) * w + x + 1;
        member[at..at + length].fill(true);
    }
    let mut values = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let coverage = mask.get(x as i64 - 1, y as i64 - 1);
            values[i] = if member[i] {
                coverage
            } else if coverage > 0.0 && touches(&member, w, h, x, y) {
                // Background beside the region keeps its soft coverage, so that the edge is
                // placed between pixel centres; another region's pixels stay background.
                coverage.min(BELOW_THRESHOLD)
            } else {
                0.0
            };
        }
    }
    Field {
        width: w as i64,
        height: h as i64,
        values,
    }
}

fn touches(member: &[bool], w: usize, h: usize, x: usize, y: usize) -> bool {
    let i = y * w + x;
    (x + 1 < w && member[i + 1])
        || (x > 0 && member[i - 1])
        || (y + 1 < h && member[i + w])
        || (y > 0 && member[i - w])
}

/// The grid edges the boundary crosses, each numbered once: the edge from pixel centre
/// `(x, y)` to its right (`horizontal`) or lower neighbour is `2·(y·width + x) + horizontal`,
/// so that edges in number order run as a scan of the grid.
struct Crossings {
    /// Each grid edge's crossing number, or [`Crossings::NONE`].
    number: Vec<u32>,
    /// Each crossing's grid edge, its point and the (up to) two crossings it joins.
    edges: Vec<usize>,
    points: Vec<Vec2>,
    links: Vec<[u32; 2]>,
}

impl Crossings {
    const NONE: u32 = u32::MAX;

    /// The crossing on grid edge `edge`, added (at `point(edge)`) if new.
    fn at(&mut self, edge: usize, point: impl Fn(usize) -> Vec2) -> u32 {
        if self.number[edge] == Crossings::NONE {
            self.number[edge] = self.points.len() as u32;
            self.edges.push(edge);
            self.points.push(point(edge));
            self.links.push([Crossings::NONE; 2]);
        }
        self.number[edge]
    }

    fn link(&mut self, a: u32, b: u32) {
        for (from, to) in [(a, b), (b, a)] {
            let slots = &mut self.links[from as usize];
            let free = if slots[0] == Crossings::NONE { 0 } else { 1 };
            slots[free] = to;
        }
    }
}

/// Marching squares over the field at [`THRESHOLD`]; returns the longest loop, oriented
/// counter-clockwise on screen, in the picture's pixel coordinates (pixel centres at +0.5).
fn outer_boundary(field: &Field) -> ContourLoop {
    let w = field.width;
    let edge = |x: i64, y: i64, horizontal: bool| 2 * (y * w + x) as usize + horizontal as usize;
    let point = |e: usize| -> Vec2 {
        let (x, y, horizontal) = ((e / 2) as i64 % w, (e / 2) as i64 / w, e % 2 == 1);
        let (x1, y1) = if horizontal { (x + 1, y) } else { (x, y + 1) };
        let (a, b) = (field.get(x, y), field.get(x1, y1));
        let t = ((THRESHOLD - a) / (b - a)).clamp(0.0, 1.0);
        // The padding shifts the grid by one pixel; pixel centres sit at +0.5.
        Vec2::new(
            x as f32 + (x1 - x) as f32 * t - 0.5,
            y as f32 + (y1 - y) as f32 * t - 0.5,
        )
    };
    let mut crossings = Crossings {
        number: vec![Crossings::NONE; 2 * field.values.len()],
        edges: Vec::new(),
        points: Vec::new(),
        links: Vec::new(),
    };
    let inside: Vec<u8> = field
        .values
        .iter()
        .map(|&v| (v >= THRESHOLD) as u8)
        .collect();
    let row = |y: i64| &inside[(y * w) as usize..((y + 1) * w) as usize];
    for y in 0..field.height - 1 {
        let (upper, lower) = (row(y), row(y + 1));
        for x in 0..w - 1 {
            let xs = x as usize;
            let corners = upper[xs] + upper[xs + 1] + lower[xs + 1] + lower[xs];
            if corners == 0 || corners == 4 {
                continue;
            }
            let (tl, tr, br, bl) = (
                upper[xs] == 1,
                upper[xs + 1] == 1,
                lower[xs + 1] == 1,
                lower[xs] == 1,
            );
            let (top, right) = (edge(x, y, true), edge(x + 1, y, false));
            let (bottom, left) = (edge(x, y + 1, true), edge(x, y, false));
            let mut crossed = [0; 4];
            let mut count = 0;
            for (differs, e) in [(tl != tr, top), (tr != br, right), (br != bl, bottom)]
                .into_iter()
                .chain([(bl != tl, left)])
            {
                if differs {
                    crossed[count] = e;
                    count += 1;
                }
            }
            let pairs = match count {
                2 => [(crossed[0], crossed[1]), (0, 0)],
                // A saddle: the centre's mean decides whether the diagonal inside pixels
                // connect; connect them (keeps the region in one piece) when it is inside.
                _ => {
                    let centre = [(0, 0), (1, 0), (1, 1), (0, 1)]
                        .iter()
                        .map(|&(dx, dy)| field.get(x + dx, y + dy))
                        .sum::<f32>()
                        / 4.0;
                    if (centre >= THRESHOLD) == tl {
                        [(top, right), (bottom, left)]
                    } else {
                        [(top, left), (bottom, right)]
                    }
                }
            };
            for &(a, b) in &pairs[..count / 2] {
                let (a, b) = (crossings.at(a, point), crossings.at(b, point));
                crossings.link(a, b);
            }
        }
    }

    // Walk each loop through the crossing points, starting from crossings in scan order;
    // keep the one enclosing the most area, the outer boundary (the others are holes'
    // boundaries, which it encloses).
    let mut visited = vec![false; crossings.points.len()];
    let mut best = ContourLoop { points: Vec::new() };
    let mut best_area = 0.0;
    let mut starts: Vec<u32> = (0..crossings.points.len() as u32).collect();
    starts.sort_unstable_by_key(|&c| crossings.edges[c as usize]);
    for start in starts {
        if visited[start as usize] {
            continue;
        }
        let mut ring = vec![crossings.points[start as usize]];
        visited[start as usize] = true;
        let (mut previous, mut current) = (start, crossings.links[start as usize][0]);
        while current != start {
            visited[current as usize] = true;
            ring.push(crossings.points[current as usize]);
            let [first, second] = crossings.links[current as usize];
            let next = if first != previous && first != Crossings::NONE {
                first
            } else if second != Crossings::NONE {
                second
            } else {
                previous
            };
            previous = current;
            current = next;
            if ring.len() > crossings.points.len() {
                break;
            }
        }
        let ring = ContourLoop { points: ring };
        let area = ring.signed_area().abs();
        if area > best_area {
            best_area = area;
            best = ring;
        }
    }
    let mut contour = best;
    if contour.signed_area() > 0.0 {
        contour.points.reverse();
    }
    contour
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Each pixel's region by a flood fill, numbered in scan order of the regions' first
    /// pixels: what [`Regions`] must agree with.
    fn flood_filled(width: usize, height: usize, covered: &[bool]) -> Vec<Option<usize>> {
        let mut label = vec![None; width * height];
        let mut regions = 0;
        for start in 0..width * height {
            if !covered[start] || label[start].is_some() {
                continue;
            }
            let mut stack = vec![start];
            label[start] = Some(regions);
            while let Some(i) = stack.pop() {
                let (x, y) = (i % width, i / width);
                let neighbours = [
                    (x + 1 < width).then(|| i + 1),
                    (x > 0).then(|| i - 1),
                    (y + 1 < height).then(|| i + width),
                    (y > 0).then(|| i - width),
                ];
                for n in neighbours.into_iter().flatten() {
                    if covered[n] && label[n].is_none() {
                        label[n] = Some(regions);
                        stack.push(n);
                    }
                }
            }
            regions += 1;
        }
        label
    }

    proptest! {
        #[test]
        fn regions_of_runs_are_the_flood_filled_regions(
            (width, height, covered) in (1usize..10, 1usize..10).prop_flat_map(|(w, h)| {
                (Just(w), Just(h), proptest::collection::vec(any::<bool>(), w * h))
            })
        ) {
            let regions = Regions::of(width, height, |i| covered[i]);
            let expected = flood_filled(width, height, &covered);
            let mut found = vec![None; width * height];
            for region in 0..regions.sizes.len() {
                let mut size = 0;
                for (x, y, length) in regions.runs_of(region as u32) {
                    let start = y * width + x;
                    for pixel in &mut found[start..start + length] {
                        prop_assert!(pixel.is_none());
                        *pixel = Some(region);
                        size += 1;
                    }
                }
                prop_assert_eq!(size, regions.sizes[region]);
                prop_assert_eq!(expected[regions.firsts[region]], Some(region));
            }
            prop_assert_eq!(found, expected);
        }
    }

    #[test]
    fn points_at_wrap_round_the_loop_and_pass_repeated_points() {
        // A 10 × 10 square with its second corner given twice.
        let square = ContourLoop {
            points: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(10.0, 0.0),
                Vec2::new(10.0, 0.0),
                Vec2::new(10.0, 10.0),
                Vec2::new(0.0, 10.0),
            ],
        };
        let arcs = [0.0, 5.0, 10.0, 15.0, 40.0, -1.0, 43.0, 80.0 + 25.0];
        let expected = [
            Vec2::new(0.0, 0.0),
            Vec2::new(5.0, 0.0),
            Vec2::new(10.0, 0.0),
            Vec2::new(10.0, 5.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(5.0, 10.0),
        ];
        for ((&s, p), e) in arcs.iter().zip(square.points_at(&arcs)).zip(expected) {
            assert!(p.distance(e) < 1e-4, "at {s}: {p}, not {e}");
            assert_eq!(square.point_at(s), p);
        }
    }
}
