//! Rasterising projected triangles into a coverage mask, with sub-pixel samples: the
//! template's silhouette in the fitting view, and the fitted mesh and its silhouette polygon
//! for the metrics.

use super::geometry::twice_signed_area;
use super::mask::CoverageMask;
use bevy::math::Vec2;

/// Samples per pixel along each axis for [`triangle_coverage`] and [`polygon_coverage`] (a
/// 4×4 grid).
const SAMPLES: u32 = 4;

/// The fraction of each pixel's samples covered by the union of `triangles` (pixel
/// coordinates, either winding), on a `width` × `height` picture. A sample on a triangle's
/// edge counts as covered.
pub fn triangle_coverage(width: u32, height: u32, triangles: &[[Vec2; 3]]) -> CoverageMask {
    // Each triangle's runs of samples set in rows of bits, a word at a time, and each
    // pixel's samples counted once at the end, so that overlapping triangles count a sample
    // once.
    let mut samples = SampleRows::new(width, height);
    sample_spans(width, height, triangles, SAMPLES, |_, row, first, last| {
        samples.set(row, first, last + 1)
    });
    samples.coverage()
}

/// Whether each pixel's centre is covered, row by row: a sixteenth of the work of
/// [`triangle_coverage`], for outlines that only have to be found, not measured.
pub fn centre_bitmap(width: u32, height: u32, triangles: &[[Vec2; 3]]) -> Vec<bool> {
    let mut covered = vec![false; (width * height) as usize];
    sample_spans(width, height, triangles, 1, |_, row, first, last| {
        let line = (row * width) as usize;
        covered[line + first as usize..=line + last as usize].fill(true);
    });
    covered
}

/// The coverage of `polygon` moved by `shift` (pixels) on a `width` × `height` picture, by the
/// even-odd rule on [`SAMPLES`] × [`SAMPLES`] samples a pixel, so that concave and
/// self-crossing outlines are right: a sample is inside where an odd number of the
/// polygon's edges cross its row strictly left of it.
pub fn polygon_coverage(width: u32, height: u32, polygon: &[Vec2], shift: Vec2) -> CoverageMask {
    let n = SAMPLES;
    let columns = width * n;
    let mut samples = SampleRows::new(width, height);
    // Sample column j's centre, as a pixel's column and its sample's offset in it.
    let centre = |j: u32| (j / n) as f32 + ((j % n) as f32 + 0.5) / n as f32;
    // The first sample column whose centre lies right of `x`.
    let first_right_of = |x: f32| {
        let mut j = ((x * n as f32 - 0.5).floor().max(0.0) as u32).min(columns);
        while j > 0 && centre(j - 1) > x {
            j -= 1;
        }
        while j < columns && centre(j) <= x {
            j += 1;
        }
        j
    };
    for row in 0..height * n {
        // Where the row crosses the polygon's edges, sorted.
        let y = (row as f32 + 0.5) / n as f32 - shift.y;
        let mut xs: Vec<f32> = (0..polygon.len())
            .filter_map(|i| {
                let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
                ((a.y > y) != (b.y > y))
                    .then(|| a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x) + shift.x)
            })
            .collect();
        xs.sort_by(f32::total_cmp);
        // Inside from just right of each odd-numbered crossing to the next one, inclusive.
        for pair in xs.chunks(2) {
            let from = first_right_of(pair[0]);
            let to = pair.get(1).map_or(columns, |&x| first_right_of(x));
            if from < to {
                samples.set(row, from, to);
            }
        }
    }
    samples.coverage()
}

/// Which of a picture's samples ([`SAMPLES`] × [`SAMPLES`] a pixel) are covered: a row of
/// bits a sample row, so that a pixel's samples in a row are bits of one word.
struct SampleRows {
    width: u32,
    height: u32,
    words: usize,
    bits: Vec<u64>,
}

const _: () = assert!(64 % SAMPLES == 0, "a pixel's samples in a row share a word");

impl SampleRows {
    fn new(width: u32, height: u32) -> SampleRows {
        let words = (width as usize * SAMPLES as usize).div_ceil(64);
        SampleRows {
            width,
            height,
            words,
            bits: vec![0; words * (height * SAMPLES) as usize],
        }
    }

    /// Covers samples `from..to` (sample columns) of sample row `row`.
    fn set(&mut self, row: u32, from: u32, to: u32) {
        let line = &mut self.bits[row as usize * self.words..][..self.words];
        let (from, last) = (from as usize, to as usize - 1);
        let (first_word, last_word) = (from / 64, last / 64);
        let head = u64::MAX << (from % 64);
        let tail = u64::MAX >> (63 - last % 64);
        if first_word == last_word {
            line[first_word] |= head & tail;
        } else {
            line[first_word] |= head;
            line[first_word + 1..last_word].fill(u64::MAX);
            line[last_word] |= tail;
        }
    }

    /// Each pixel's fraction of covered samples.
    fn coverage(&self) -> CoverageMask {
        let n = SAMPLES as usize;
        let pixel = (1u64 << n) - 1;
        let mut values = Vec::with_capacity((self.width * self.height) as usize);
        // By row index rather than chunks of the bits: a picture no pixel wide has no words.
        for y in 0..self.height as usize {
            let lines = &self.bits[y * n * self.words..(y + 1) * n * self.words];
            values.extend((0..self.width as usize).map(|x| {
                let (word, shift) = (x * n / 64, x * n % 64);
                let covered: u32 = lines
                    .chunks_exact(self.words)
                    .map(|line| ((line[word] >> shift) & pixel).count_ones())
                    .sum();
                covered as f32 / (n * n) as f32
            }));
        }
        CoverageMask::from_values(self.width, self.height, values)
    }
}

/// Every run of samples each triangle covers, on a grid of `n` × `n` samples a pixel over a
/// `width` × `height` picture: `span(triangle, sample row, first sample column, last)`.
/// Sample (column c, row r) sits at ((c + ½)/n, (r + ½)/n); one on an edge is covered.
///
/// Each triangle is filled one sample row at a time: the row's covered span is where the
/// three edges' half-planes overlap.
pub fn sample_spans(
    width: u32,
    height: u32,
    triangles: &[[Vec2; 3]],
    n: u32,
    mut span: impl FnMut(usize, u32, u32, u32),
) {
    let size = Vec2::new(width as f32, height as f32);
    let samples = n as f32;
    for (t, &[a, b, c]) in triangles.iter().enumerate() {
        let area = twice_signed_area([a, b, c]);
        if !area.is_finite() || area == 0.0 {
            continue;
        }
        let lo = a.min(b).min(c).floor().max(Vec2::ZERO);
        let hi = a.max(b).max(c).ceil().min(size);
        if lo.x >= hi.x || lo.y >= hi.y {
            continue;
        }
        // Inside edge p→q is one side of the line x = p.x + (y − p.y)·slope through it
        // (its slope found once, not a division per row): with the edge's rise and run
        // signed by the winding, x at least that where the rise is negative, at most that
        // where it is positive; a level edge leaves a row all in (run·(y − p.y) ≥ 0) or out.
        let sign = area.signum();
        let edges = [(a, b), (b, c), (c, a)].map(|(p, q)| {
            let rise = q.y - p.y;
            (p, (q.x - p.x) / rise, sign * rise, sign * (q.x - p.x))
        });
        for row in lo.y as u32 * n..hi.y as u32 * n {
            let y = (row as f32 + 0.5) / samples;
            let (mut x0, mut x1) = (lo.x, hi.x);
            let mut empty = false;
            for &(p, slope, rise, run) in &edges {
                if rise < 0.0 {
                    x0 = x0.max(p.x + (y - p.y) * slope);
                } else if rise > 0.0 {
                    x1 = x1.min(p.x + (y - p.y) * slope);
                } else if run * (y - p.y) < 0.0 {
                    empty = true;
                }
            }
            // The sample columns whose centres (column + ½)/n lie in [x0, x1].
            let first = (x0 * samples - 0.5).ceil().max(0.0);
            let last = (x1 * samples - 0.5).floor().min((width * n) as f32 - 1.0);
            if !empty && first <= last {
                span(t, row, first as u32, last as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_triangles_cover_their_union_once() {
        let square = [
            [
                Vec2::new(2.0, 2.0),
                Vec2::new(10.0, 2.0),
                Vec2::new(10.0, 10.0),
            ],
            [
                Vec2::new(2.0, 2.0),
                Vec2::new(10.0, 10.0),
                Vec2::new(2.0, 10.0),
            ],
            // The same square again, wound the other way.
            [
                Vec2::new(2.0, 2.0),
                Vec2::new(2.0, 10.0),
                Vec2::new(10.0, 10.0),
            ],
        ];
        let coverage = triangle_coverage(12, 12, &square);
        let total: f32 = (0..12)
            .flat_map(|y| (0..12).map(move |x| (x, y)))
            .map(|(x, y)| coverage.get(x, y))
            .sum();
        assert!((total - 64.0).abs() < 1e-3, "{total}");
        let half = triangle_coverage(
            4,
            4,
            &[[Vec2::ZERO, Vec2::new(4.0, 0.0), Vec2::new(0.0, 4.0)]],
        );
        assert!(
            (half.get(1, 2) - 0.5).abs() < 0.2,
            "a pixel on the diagonal is partly covered"
        );
    }

    #[test]
    fn sample_rows_count_each_covered_sample_once() {
        // Spans inside a word, across words and across a whole word, some overlapping,
        // against a grid of flags: 64 × 2 pixels, 256 × 8 samples.
        let spans = [
            (1, 3, 9),
            (1, 60, 70),
            (2, 100, 230),
            (2, 120, 130),
            (5, 0, 1),
            (7, 255, 256),
            (7, 0, 256),
        ];
        let mut rows = SampleRows::new(64, 2);
        let mut flags = [[false; 256]; 8];
        for (row, from, to) in spans {
            rows.set(row, from, to);
            flags[row as usize][from as usize..to as usize].fill(true);
        }
        let coverage = rows.coverage();
        for y in 0..2 {
            for x in 0..64 {
                let covered = flags[y * 4..y * 4 + 4]
                    .iter()
                    .flat_map(|row| &row[x * 4..x * 4 + 4])
                    .filter(|&&f| f)
                    .count();
                let expected = covered as f32 / 16.0;
                assert_eq!(coverage.get(x as i64, y as i64), expected, "({x}, {y})");
            }
        }
    }

    #[test]
    fn a_picture_no_pixel_wide_is_covered_nowhere() {
        let triangle = [[Vec2::ZERO, Vec2::new(4.0, 0.0), Vec2::new(0.0, 4.0)]];
        let coverage = triangle_coverage(0, 3, &triangle);
        assert_eq!((coverage.width, coverage.height), (0, 3));
        assert_eq!(coverage.get(0, 0), 0.0);
        let polygon = polygon_coverage(0, 3, &triangle[0], Vec2::ZERO);
        assert_eq!((polygon.width, polygon.height), (0, 3));
    }

    #[test]
    fn a_polygon_covers_the_samples_left_of_an_odd_number_of_its_edges() {
        // A star, moved, against each sample's count of the edges crossing its row to its
        // left.
        let star: Vec<Vec2> = (0..10)
            .map(|k| {
                let angle = k as f32 * std::f32::consts::TAU / 10.0;
                let radius = if k % 2 == 0 { 9.3 } else { 3.7 };
                Vec2::new(8.2, 7.6) + radius * Vec2::new(angle.cos(), angle.sin())
            })
            .collect();
        let shift = Vec2::new(2.0, 3.0);
        let coverage = polygon_coverage(21, 22, &star, shift);
        let n = SAMPLES;
        let inside = |px: f32, py: f32| {
            let left = (0..star.len())
                .filter(|&i| {
                    let (a, b) = (star[i] + shift, star[(i + 1) % star.len()] + shift);
                    (a.y > py) != (b.y > py) && a.x + (py - a.y) / (b.y - a.y) * (b.x - a.x) < px
                })
                .count();
            left % 2 == 1
        };
        for y in 0..22 {
            for x in 0..21 {
                let covered = (0..n * n)
                    .filter(|k| {
                        let at = |i: u32, pixel: u32| pixel as f32 + (i as f32 + 0.5) / n as f32;
                        inside(at(k % n, x), at(k / n, y))
                    })
                    .count();
                let expected = covered as f32 / (n * n) as f32;
                assert_eq!(coverage.get(x as i64, y as i64), expected, "({x}, {y})");
            }
        }
        assert!(coverage.get(10, 10) == 1.0 && coverage.get(0, 0) == 0.0);
    }

    #[test]
    fn centre_bitmap_marks_covered_pixel_centres() {
        // The triangle's hypotenuse runs through the centres of the diagonal pixels.
        let covered = centre_bitmap(
            4,
            4,
            &[[Vec2::ZERO, Vec2::new(4.0, 0.0), Vec2::new(0.0, 4.0)]],
        );
        let at = |x: usize, y: usize| covered[y * 4 + x];
        assert!(at(0, 0) && at(2, 0) && at(1, 2));
        assert!(!at(3, 3) && !at(2, 2));
    }
}
