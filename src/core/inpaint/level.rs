//! One level of the completion's pyramid: its colours and hole, how a coarser level is made
//! from it, the membrane fill, the patch distance and the vote.

use super::field::Matches;
use super::{Hole, InpaintError, PATCH_RADIUS};
use bevy::math::Vec4;
use image::RgbaImage;
use rayon::prelude::*;

/// Gauss–Seidel sweeps of the membrane fill at each level.
const MEMBRANE_SWEEPS: usize = 40;

/// The picture's rows are voted on in this many bands at once.
const VOTE_BANDS: usize = 16;

/// The side of a patch, in pixels.
const PATCH_WIDTH: i32 = 2 * PATCH_RADIUS + 1;

/// Colours and the hole. A colour is linear in the picture's 0–1 values, with a fourth lane
/// of one: a pixel is one SIMD vector, the lane adds nothing to a distance, and a weighted
/// sum of colours carries its total weight in it.
pub(super) struct Level {
    width: i32,
    height: i32,
    colour: Vec<Vec4>,
    hole: Vec<bool>,
}

/// Centres of patches, each kind in scan order.
pub(super) struct Patches {
    /// Those that lie wholly in the known picture: where matches may point.
    pub(super) sources: Vec<(i32, i32)>,
    /// Those that touch the hole (over their in-bounds pixels): whose colours are chosen.
    pub(super) targets: Vec<(i32, i32)>,
}

/// How a coarser level's hole is made from a finer one's.
#[derive(Clone, Copy)]
pub(super) enum Halving {
    /// Known where any finer pixel is known (the colour is their mean): for the membrane.
    KnownIfAny,
    /// In the hole where any finer pixel is: for patches, which must hold known colours only.
    HoleIfAny,
}

impl Level {
    pub(super) fn of(picture: &RgbaImage, hole: &Hole) -> Result<Level, InpaintError> {
        let (width, height) = picture.dimensions();
        if (hole.width, hole.height) != (width, height) {
            return Err(InpaintError::SizeMismatch {
                width,
                height,
                hole_width: hole.width,
                hole_height: hole.height,
            });
        }
        if hole.inside.iter().all(|&h| h) {
            return Err(InpaintError::NothingKnown);
        }
        Ok(Level {
            width: width as i32,
            height: height as i32,
            colour: picture
                .as_raw()
                .par_chunks(4)
                .map(|p| Vec4::new(p[0] as f32, p[1] as f32, p[2] as f32, 255.0) / 255.0)
                .collect(),
            hole: hole.inside.clone(),
        })
    }

    pub(super) fn width(&self) -> i32 {
        self.width
    }

    pub(super) fn height(&self) -> i32 {
        self.height
    }

    /// How many pixels the level has.
    pub(super) fn len(&self) -> usize {
        self.hole.len()
    }

    pub(super) fn index(&self, x: i32, y: i32) -> usize {
        (y * self.width + x) as usize
    }

    pub(super) fn in_bounds(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && x < self.width && y < self.height
    }

    /// Whether every hole pixel has a known pixel within `distance` pixels (chessboard):
    /// the known picture grown by that much covers the level.
    pub(super) fn hole_within(&self, distance: usize) -> bool {
        let known: Vec<bool> = self.hole.par_iter().map(|&hole| !hole).collect();
        grown(&known, self.width as usize, distance)
            .into_iter()
            .all(|covered| covered)
    }

    pub(super) fn halved(&self, rule: Halving) -> Level {
        let (width, height) = ((self.width + 1) / 2, (self.height + 1) / 2);
        let (colour, hole) = (0..width * height)
            .into_par_iter()
            .map(|i| {
                let (x, y) = (i % width, i / width);
                let (mut all, mut known) = ((Vec4::ZERO, 0), (Vec4::ZERO, 0));
                for (cx, cy) in
                    [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(dx, dy)| (2 * x + dx, 2 * y + dy))
                {
                    if !self.in_bounds(cx, cy) {
                        continue;
                    }
                    let c = self.index(cx, cy);
                    all = (all.0 + self.colour[c], all.1 + 1);
                    if !self.hole[c] {
                        known = (known.0 + self.colour[c], known.1 + 1);
                    }
                }
                let hole = match rule {
                    Halving::KnownIfAny => known.1 == 0,
                    Halving::HoleIfAny => known.1 < all.1,
                };
                let (sum, count) = if known.1 == 0 { all } else { known };
                (sum / count as f32, hole)
            })
            .unzip();
        Level {
            width,
            height,
            colour,
            hole,
        }
    }

    /// Fills the hole with the membrane interpolant of its boundary: the coarser level's fill
    /// brought up, then Gauss–Seidel sweeps of "each hole pixel is the mean of its four
    /// neighbours" (known pixels fixed).
    pub(super) fn fill_membrane(&mut self) {
        if !self.hole.iter().any(|&h| h) {
            return;
        }
        if self.width > 1 || self.height > 1 {
            let mut coarser = self.halved(Halving::KnownIfAny);
            coarser.fill_membrane();
            for y in 0..self.height {
                for x in 0..self.width {
                    let i = self.index(x, y);
                    if self.hole[i] {
                        self.colour[i] = coarser.colour[coarser.index(x / 2, y / 2)];
                    }
                }
            }
        }
        for _ in 0..MEMBRANE_SWEEPS {
            for y in 0..self.height {
                for x in 0..self.width {
                    let i = self.index(x, y);
                    if !self.hole[i] {
                        continue;
                    }
                    let (mut sum, mut count) = (Vec4::ZERO, 0.0);
                    for (nx, ny) in [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)] {
                        if self.in_bounds(nx, ny) {
                            sum += self.colour[self.index(nx, ny)];
                            count += 1.0;
                        }
                    }
                    self.colour[i] = sum / count;
                }
            }
        }
    }

    /// The level's known patches and those touching its hole.
    pub(super) fn patches(&self) -> Patches {
        let near_hole = grown(&self.hole, self.width as usize, PATCH_RADIUS as usize);
        let r = PATCH_RADIUS;
        let near = |y: i32, x: i32| near_hole[self.index(x, y)];
        Patches {
            sources: (r..self.height - r)
                .into_par_iter()
                .flat_map_iter(|y| {
                    (r..self.width - r)
                        .filter(move |&x| !near(y, x))
                        .map(move |x| (x, y))
                })
                .collect(),
            targets: (0..self.height)
                .into_par_iter()
                .flat_map_iter(|y| {
                    (0..self.width)
                        .filter(move |&x| near(y, x))
                        .map(move |x| (x, y))
                })
                .collect(),
        }
    }

    /// Squared colour distance between the patch at `target` (over its in-bounds pixels) and
    /// the known patch at `source`, given up once above `limit`.
    pub(super) fn distance(&self, target: (i32, i32), source: (i32, i32), limit: f32) -> f32 {
        let r = PATCH_RADIUS;
        let interior = target.0 >= r
            && target.1 >= r
            && target.0 < self.width - r
            && target.1 < self.height - r;
        let mut total = 0.0;
        for dy in -r..=r {
            let ty = target.1 + dy;
            let row = if interior {
                // The common case: two runs of the patch's width, compared lane-wise.
                let t = self.index(target.0 - r, ty);
                let s = self.index(source.0 - r, source.1 + dy);
                let width = PATCH_WIDTH as usize;
                squared_difference(&self.colour[t..t + width], &self.colour[s..s + width])
            } else if (0..self.height).contains(&ty) {
                (-r..=r)
                    .filter(|dx| (0..self.width).contains(&(target.0 + dx)))
                    .map(|dx| {
                        let a = self.colour[self.index(target.0 + dx, ty)];
                        let b = self.colour[self.index(source.0 + dx, source.1 + dy)];
                        (a - b).length_squared()
                    })
                    .sum()
            } else {
                0.0
            };
            total += row;
            if total > limit {
                return total;
            }
        }
        total
    }

    /// Rounds of matching every target patch to its nearest known patch (`passes`
    /// PatchMatch passes, forward and back in turn, searching within `search_radius` pixels
    /// of each match) and voting.
    pub(super) fn refine(
        &mut self,
        matches: &mut Matches,
        rounds: usize,
        passes: usize,
        search_radius: i32,
    ) {
        for _ in 0..rounds {
            // The vote changed the targets' colours: their matches' distances are measured
            // afresh before they are improved on.
            matches.measure(self);
            for pass in 0..passes {
                matches.improve(self, pass % 2 == 1, search_radius);
            }
            self.vote(matches);
        }
    }

    /// Each hole pixel becomes the weighted mean of what the matched patches covering it put
    /// there; a match counts more the closer it is (Wexler et al.'s similarity weight, with
    /// its scale the matches' median distance), but in a level's first vote, before its
    /// inherited matches are measured, all count alike. The picture's rows are voted on in bands at
    /// once, each band spreading into its rows the patches that reach them (a colour's
    /// fourth lane, one, sums their weight).
    pub(super) fn vote(&mut self, matches: &Matches) {
        let weights = matches.weights();
        let pairs = matches.pairs();
        let width = self.width as usize;
        let r = PATCH_RADIUS;
        let rows_per_band = (self.height as usize).div_ceil(VOTE_BANDS).max(1);
        let mut sum = vec![Vec4::ZERO; self.len()];
        sum.par_chunks_mut(rows_per_band * width)
            .enumerate()
            .for_each(|(b, sum)| {
                let top = (b * rows_per_band) as i32;
                let bottom = top + (sum.len() / width) as i32;
                // The targets are in scan order: those reaching these rows are a run.
                let first = pairs.partition_point(|m| m.target.1 < top - r);
                let last = pairs.partition_point(|m| m.target.1 < bottom + r);
                for (m, w) in pairs[first..last].iter().zip(&weights[first..last]) {
                    let left = (m.target.0 - r).max(0);
                    let right = (m.target.0 + r).min(self.width - 1);
                    let run = (right - left + 1) as usize;
                    for dy in -r..=r {
                        let y = m.target.1 + dy;
                        if y < top || y >= bottom {
                            continue;
                        }
                        let to = (y - top) as usize * width + left as usize;
                        let from = self.index(m.source.0 + left - m.target.0, m.source.1 + dy);
                        for (sum, &colour) in sum[to..to + run]
                            .iter_mut()
                            .zip(&self.colour[from..from + run])
                        {
                            *sum += colour * *w;
                        }
                    }
                }
            });
        self.colour
            .par_iter_mut()
            .zip(&self.hole)
            .zip(sum)
            .for_each(|((colour, &hole), sum)| {
                if hole && sum.w > 0.0 {
                    *colour = sum / sum.w;
                }
            });
    }

    /// The picture with this level's hole pixels written in (its alpha kept).
    pub(super) fn into_picture(self, picture: &RgbaImage) -> RgbaImage {
        let mut out = picture.clone();
        let pixels: &mut [u8] = &mut out;
        pixels
            .par_chunks_mut(4)
            .zip(&self.colour)
            .zip(&self.hole)
            .for_each(|((pixel, colour), &hole)| {
                if hole {
                    let c = (*colour * 255.0)
                        .round()
                        .clamp(Vec4::ZERO, Vec4::splat(255.0));
                    pixel[..3].copy_from_slice(&[c.x as u8, c.y as u8, c.z as u8]);
                }
            });
        out
    }
}

/// The sum of squared differences of two runs of pixels.
fn squared_difference(a: &[Vec4], b: &[Vec4]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(&a, &b)| (a - b) * (a - b))
        .fold(Vec4::ZERO, |sum, d| sum + d)
        .element_sum()
}

/// `flags` (rows of `width`) grown by `radius` pixels: set where any flag within the square
/// `2·radius + 1` pixels wide about the pixel is. Separable: along each row a running
/// count, then each row the union of the rows within `radius`.
pub(super) fn grown(flags: &[bool], width: usize, radius: usize) -> Vec<bool> {
    let height = flags.len() / width.max(1);
    let mut along_rows = vec![false; flags.len()];
    along_rows
        .par_chunks_mut(width.max(1))
        .zip(flags.par_chunks(width.max(1)))
        .for_each(|(out, row)| {
            let mut count = row[..radius.min(width)].iter().filter(|&&f| f).count();
            for (x, out) in out.iter_mut().enumerate() {
                if x + radius < width && row[x + radius] {
                    count += 1;
                }
                if x > radius && row[x - radius - 1] {
                    count -= 1;
                }
                *out = count > 0;
            }
        });
    let mut grown = vec![false; flags.len()];
    grown
        .par_chunks_mut(width.max(1))
        .enumerate()
        .for_each(|(y, out)| {
            for from in y.saturating_sub(radius)..(y + radius + 1).min(height) {
                for (out, &set) in out.iter_mut().zip(&along_rows[from * width..][..width]) {
                    *out |= set;
                }
            }
        });
    grown
}

#[cfg(test)]
mod tests {
    use super::grown;

    #[test]
    fn growing_sets_every_pixel_within_the_square_and_no_other() {
        let (width, height) = (23, 17);
        // A few scattered flags, one on the border.
        let set = [(0, 5), (11, 8), (12, 8), (20, 1), (4, 16)];
        let flags: Vec<bool> = (0..width * height)
            .map(|i| set.contains(&(i % width, i / width)))
            .collect();
        for radius in [0, 1, 3, 30] {
            let grown = grown(&flags, width, radius);
            for (i, &is_set) in grown.iter().enumerate() {
                let (x, y) = (i % width, i / width);
                let near = set
                    .iter()
                    .any(|&(sx, sy)| sx.abs_diff(x) <= radius && sy.abs_diff(y) <= radius);
                assert_eq!(is_set, near, "pixel ({x}, {y}) at radius {radius}");
            }
        }
    }
}
