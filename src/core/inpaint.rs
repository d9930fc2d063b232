//! Picture completion (§3 leaves it to inpainting): the region the character covered is
//! filled from the rest of the picture, so the picture can stay behind as the scene's backdrop
//! while the character steps out of it.
//!
//! [`complete`] is exemplar-based completion as Wexler, Shechtman and Irani (2007,
//! "Space-time completion of video") pose it: the filled region should be made of patches
//! that each look like some patch of the known picture. It is solved coarse to fine over an
//! image pyramid; at each level the nearest known patch of every patch touching the hole is
//! found with PatchMatch (Barnes, Shechtman, Finkelstein and Goldman 2009: random guesses,
//! propagation of good matches to neighbours, and a random search around the best), and
//! each hole pixel becomes the similarity-weighted vote of the matched patches covering it.
//! Stripes, edges and paper grain therefore continue into the hole instead of blurring.
//!
//! [`diffusion_fill`] is the membrane (harmonic) fill — the smooth interpolation of the
//! hole's boundary colours — solved coarse to fine as well. It starts the exemplar fill at
//! its coarsest level, and it is the baseline the exemplar fill is measured against.

use super::mask::CoverageMask;
use bevy::math::Vec3;
use image::{Rgba, RgbaImage};
use thiserror::Error;

/// Patches are `2·PATCH_RADIUS + 1` pixels square.
const PATCH_RADIUS: i32 = 3;

/// The coarsest level is the first whose hole is no wider than this many patch widths
/// (measured as the largest distance from a hole pixel to the known picture).
const COARSEST_HOLE_PATCHES: f32 = 2.0;

/// Rounds of matching and voting at the coarsest level, and at every finer one (each finer
/// level starts from the coarser level's matches, so it needs fewer).
const COARSEST_ROUNDS: usize = 8;
const FINER_ROUNDS: usize = 3;

/// PatchMatch passes (propagation and random search) per round.
const MATCH_PASSES: usize = 2;

/// Gauss–Seidel sweeps of the membrane fill at each level.
const MEMBRANE_SWEEPS: usize = 40;

/// Which pixels to fill.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Hole {
    pub width: u32,
    pub height: u32,
    inside: Vec<bool>,
}

impl Hole {
    /// Every pixel the character touches (any coverage), grown by `margin` pixels so that
    /// its anti-aliased edge and outline strokes go too.
    pub fn around(mask: &CoverageMask, margin: u32) -> Hole {
        let (w, h) = (mask.width as i64, mask.height as i64);
        let touched: Vec<bool> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| mask.get(x, y) > 0.0)
            .collect();
        let m = margin as i64;
        // A square grown separably: first along rows, then along columns.
        let grow = |from: &[bool], step: (i64, i64)| -> Vec<bool> {
            (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| {
                    (-m..=m).any(|k| {
                        let (sx, sy) = (x + k * step.0, y + k * step.1);
                        sx >= 0 && sy >= 0 && sx < w && sy < h && from[(sy * w + sx) as usize]
                    })
                })
                .collect()
        };
        let rows = grow(&touched, (1, 0));
        Hole {
            width: mask.width,
            height: mask.height,
            inside: grow(&rows, (0, 1)),
        }
    }

    /// The pixels `inside` says, row by row.
    pub fn from_pixels(width: u32, height: u32, inside: Vec<bool>) -> Hole {
        assert_eq!(
            inside.len(),
            (width * height) as usize,
            "one flag per pixel"
        );
        Hole {
            width,
            height,
            inside,
        }
    }

    pub fn contains(&self, x: u32, y: u32) -> bool {
        x < self.width && y < self.height && self.inside[(y * self.width + x) as usize]
    }

    /// How many pixels are to be filled.
    pub fn area(&self) -> usize {
        self.inside.iter().filter(|&&h| h).count()
    }
}

/// Why a picture could not be completed.
#[derive(Debug, Error, PartialEq)]
pub enum InpaintError {
    #[error(
        "the hole is {hole_width}×{hole_height} pixels but the picture is {width}×{height}; make the mask from this picture"
    )]
    SizeMismatch {
        width: u32,
        height: u32,
        hole_width: u32,
        hole_height: u32,
    },
    #[error(
        "the hole covers the whole picture, so nothing is left to fill it from; give a mask of the character only"
    )]
    NothingKnown,
}

/// The picture with the hole filled from the rest of it, patch by patch.
pub fn complete(picture: &RgbaImage, hole: &Hole) -> Result<RgbaImage, InpaintError> {
    let finest = Level::of(picture, hole)?;
    if hole.area() == 0 {
        return Ok(picture.clone());
    }
    // The pyramid: a coarser pixel is in the hole if any pixel it covers is, so that known
    // coarse pixels hold known colours only.
    let mut pyramid = vec![finest];
    while pyramid.last().expect("not empty").hole_width()
        > COARSEST_HOLE_PATCHES * (2 * PATCH_RADIUS + 1) as f32
    {
        let coarser = pyramid
            .last()
            .expect("not empty")
            .halved(Halving::HoleIfAny);
        if coarser.sources().len() < 64 {
            break;
        }
        pyramid.push(coarser);
    }
    let mut level = pyramid.pop().expect("at least the picture itself");
    level.fill_membrane();
    let mut matches = Matches::random(&level, 1);
    level.refine(&mut matches, COARSEST_ROUNDS);
    while let Some(mut finer) = pyramid.pop() {
        matches = matches.upsampled(&finer);
        finer.vote(&matches);
        finer.refine(&mut matches, FINER_ROUNDS);
        level = finer;
    }
    Ok(level.into_picture(picture))
}

/// The picture with the hole filled smoothly from its boundary (the membrane interpolant).
pub fn diffusion_fill(picture: &RgbaImage, hole: &Hole) -> Result<RgbaImage, InpaintError> {
    let mut level = Level::of(picture, hole)?;
    level.fill_membrane();
    Ok(level.into_picture(picture))
}

/// One level of the pyramid: colours (linear in the picture's 0–1 values) and the hole.
#[derive(Clone)]
struct Level {
    width: i32,
    height: i32,
    colour: Vec<Vec3>,
    hole: Vec<bool>,
}

/// How a coarser level's hole is made from a finer one's.
#[derive(Clone, Copy, PartialEq)]
enum Halving {
    /// Known where any finer pixel is known (the colour is their mean): for the membrane.
    KnownIfAny,
    /// In the hole where any finer pixel is: for patches, which must hold known colours only.
    HoleIfAny,
}

impl Level {
    fn of(picture: &RgbaImage, hole: &Hole) -> Result<Level, InpaintError> {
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
                .pixels()
                .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0)
                .collect(),
            hole: hole.inside.clone(),
        })
    }

    fn index(&self, x: i32, y: i32) -> usize {
        (y * self.width + x) as usize
    }

    fn in_bounds(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && x < self.width && y < self.height
    }

    /// The largest distance (pixels, chessboard) from a hole pixel to a known one: a
    /// breadth-first search outward from every known pixel at once.
    fn hole_width(&self) -> f32 {
        let mut distance = vec![u32::MAX; self.hole.len()];
        let mut frontier: Vec<(i32, i32)> = Vec::new();
        for y in 0..self.height {
            for x in 0..self.width {
                if !self.hole[self.index(x, y)] {
                    distance[self.index(x, y)] = 0;
                    frontier.push((x, y));
                }
            }
        }
        let mut farthest = 0;
        while !frontier.is_empty() {
            let mut next = Vec::new();
            for (x, y) in frontier {
                let d = distance[self.index(x, y)] + 1;
                for (nx, ny) in self.neighbours(x, y) {
                    let n = self.index(nx, ny);
                    if distance[n] == u32::MAX {
                        distance[n] = d;
                        farthest = d;
                        next.push((nx, ny));
                    }
                }
            }
            frontier = next;
        }
        farthest as f32
    }

    /// The in-bounds 8-neighbours of a pixel.
    fn neighbours(&self, x: i32, y: i32) -> impl Iterator<Item = (i32, i32)> + '_ {
        (-1..=1)
            .flat_map(move |dy| (-1..=1).map(move |dx| (x + dx, y + dy)))
            .filter(move |&(nx, ny)| (nx, ny) != (x, y) && self.in_bounds(nx, ny))
    }

    fn halved(&self, rule: Halving) -> Level {
        let (width, height) = ((self.width + 1) / 2, (self.height + 1) / 2);
        let mut colour = vec![Vec3::ZERO; (width * height) as usize];
        let mut hole = vec![false; (width * height) as usize];
        for y in 0..height {
            for x in 0..width {
                let (mut all, mut known) = ((Vec3::ZERO, 0), (Vec3::ZERO, 0));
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
                let i = (y * width + x) as usize;
                hole[i] = match rule {
                    Halving::KnownIfAny => known.1 == 0,
                    Halving::HoleIfAny => known.1 < all.1,
                };
                let (sum, count) = if known.1 == 0 { all } else { known };
                colour[i] = sum / count as f32;
            }
        }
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
    fn fill_membrane(&mut self) {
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
                    let (mut sum, mut count) = (Vec3::ZERO, 0.0);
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

    /// Centres of the patches that lie wholly in the known picture: where matches may point.
    fn sources(&self) -> Vec<(i32, i32)> {
        let r = PATCH_RADIUS;
        // Known pixels' running count, so each patch is checked in constant time.
        let (w, h) = (self.width as usize + 1, self.height as usize + 1);
        let mut sum = vec![0u32; w * h];
        for y in 0..self.height as usize {
            for x in 0..self.width as usize {
                let known = !self.hole[y * self.width as usize + x] as u32;
                sum[(y + 1) * w + x + 1] =
                    known + sum[y * w + x + 1] + sum[(y + 1) * w + x] - sum[y * w + x];
            }
        }
        let full = ((2 * r + 1) * (2 * r + 1)) as u32;
        let mut centres = Vec::new();
        for y in r..self.height - r {
            for x in r..self.width - r {
                let (x0, y0, x1, y1) = (
                    (x - r) as usize,
                    (y - r) as usize,
                    (x + r + 1) as usize,
                    (y + r + 1) as usize,
                );
                let known =
                    sum[y1 * w + x1] + sum[y0 * w + x0] - sum[y0 * w + x1] - sum[y1 * w + x0];
                if known == full {
                    centres.push((x, y));
                }
            }
        }
        centres
    }

    /// Centres of the patches that touch the hole: those whose colours are being chosen.
    fn targets(&self) -> Vec<(i32, i32)> {
        let r = PATCH_RADIUS;
        let mut near = vec![false; self.hole.len()];
        for y in 0..self.height {
            for x in 0..self.width {
                if !self.hole[self.index(x, y)] {
                    continue;
                }
                for ty in (y - r).max(0)..=(y + r).min(self.height - 1) {
                    for tx in (x - r).max(0)..=(x + r).min(self.width - 1) {
                        near[(ty * self.width + tx) as usize] = true;
                    }
                }
            }
        }
        (0..self.height)
            .flat_map(|y| (0..self.width).map(move |x| (x, y)))
            .filter(|&(x, y)| near[self.index(x, y)])
            .collect()
    }

    /// Squared colour distance between the patch at `target` (over its in-bounds pixels) and
    /// the known patch at `source`, given up once above `limit`.
    fn distance(&self, target: (i32, i32), source: (i32, i32), limit: f32) -> f32 {
        let r = PATCH_RADIUS;
        let mut total = 0.0;
        for dy in -r..=r {
            let ty = target.1 + dy;
            if ty < 0 || ty >= self.height {
                continue;
            }
            for dx in -r..=r {
                let tx = target.0 + dx;
                if tx < 0 || tx >= self.width {
                    continue;
                }
                let a = self.colour[self.index(tx, ty)];
                let b = self.colour[self.index(source.0 + dx, source.1 + dy)];
                total += (a - b).length_squared();
            }
            if total > limit {
                return total;
            }
        }
        total
    }

    /// Rounds of matching every target patch to its nearest known patch and voting.
    fn refine(&mut self, matches: &mut Matches, rounds: usize) {
        for _ in 0..rounds {
            for pass in 0..MATCH_PASSES {
                matches.improve(self, pass % 2 == 1);
            }
            self.vote(matches);
        }
    }

    /// Each hole pixel becomes the weighted mean of what the matched patches covering it put
    /// there; a match counts more the closer it is (Wexler et al.'s similarity weight, with
    /// its scale the matches' median distance).
    fn vote(&mut self, matches: &Matches) {
        let mut distances: Vec<f32> = matches.pairs.iter().map(|m| m.distance).collect();
        let middle = distances.len() / 2;
        let scale = if distances.is_empty() {
            1.0
        } else {
            *distances
                .select_nth_unstable_by(middle, |a, b| a.total_cmp(b))
                .1
        }
        .max(1e-6);
        let mut sum = vec![Vec3::ZERO; self.hole.len()];
        let mut weight = vec![0.0f32; self.hole.len()];
        let r = PATCH_RADIUS;
        for m in &matches.pairs {
            let w = (-m.distance / (2.0 * scale)).exp();
            for dy in -r..=r {
                for dx in -r..=r {
                    let (tx, ty) = (m.target.0 + dx, m.target.1 + dy);
                    if !self.in_bounds(tx, ty) {
                        continue;
                    }
                    let i = self.index(tx, ty);
                    if self.hole[i] {
                        sum[i] += self.colour[self.index(m.source.0 + dx, m.source.1 + dy)] * w;
                        weight[i] += w;
                    }
                }
            }
        }
        for (i, colour) in self.colour.iter_mut().enumerate() {
            if self.hole[i] && weight[i] > 0.0 {
                *colour = sum[i] / weight[i];
            }
        }
    }

    /// The picture with this level's hole pixels written in (its alpha kept).
    fn into_picture(self, picture: &RgbaImage) -> RgbaImage {
        let mut out = picture.clone();
        for (i, pixel) in out.pixels_mut().enumerate() {
            if self.hole[i] {
                let c = (self.colour[i] * 255.0)
                    .round()
                    .clamp(Vec3::ZERO, Vec3::splat(255.0));
                *pixel = Rgba([c.x as u8, c.y as u8, c.z as u8, pixel[3]]);
            }
        }
        out
    }
}

/// One target patch's match.
#[derive(Clone, Copy, Debug)]
struct Match {
    target: (i32, i32),
    source: (i32, i32),
    distance: f32,
}

/// The nearest-neighbour field: a known patch for every target patch of one level.
struct Matches {
    pairs: Vec<Match>,
    /// The known patches' centres, and whether each pixel is one.
    sources: Vec<(i32, i32)>,
    is_source: Vec<bool>,
    /// Each pixel's target number, or `usize::MAX`.
    target_at: Vec<usize>,
    random: XorShift,
}

impl Matches {
    fn empty(level: &Level, seed: u64) -> Matches {
        let sources = level.sources();
        let mut is_source = vec![false; level.hole.len()];
        for &(x, y) in &sources {
            is_source[level.index(x, y)] = true;
        }
        let targets = level.targets();
        let mut target_at = vec![usize::MAX; level.hole.len()];
        for (k, &(x, y)) in targets.iter().enumerate() {
            target_at[level.index(x, y)] = k;
        }
        Matches {
            pairs: targets
                .into_iter()
                .map(|target| Match {
                    target,
                    source: target,
                    distance: f32::INFINITY,
                })
                .collect(),
            sources,
            is_source,
            target_at,
            random: XorShift(seed | 1),
        }
    }

    /// Every target matched to a random known patch.
    fn random(level: &Level, seed: u64) -> Matches {
        let mut matches = Matches::empty(level, seed);
        for k in 0..matches.pairs.len() {
            let source = matches.random_source();
            let target = matches.pairs[k].target;
            matches.pairs[k] = Match {
                target,
                source,
                distance: level.distance(target, source, f32::INFINITY),
            };
        }
        matches
    }

    fn random_source(&mut self) -> (i32, i32) {
        self.sources[self.random.below(self.sources.len())]
    }

    /// These matches doubled onto the next finer level: each target takes its coarse
    /// parent's source, shifted by its place within the parent (or a random one if that is
    /// not a known patch here).
    fn upsampled(&self, finer: &Level) -> Matches {
        let mut matches = Matches::empty(finer, self.random.0.rotate_left(17));
        let coarse_width = (finer.width + 1) / 2;
        for k in 0..matches.pairs.len() {
            let target = matches.pairs[k].target;
            let parent = self.target_at[(target.1 / 2 * coarse_width + target.0 / 2) as usize];
            let guess = (parent != usize::MAX).then(|| {
                let s = self.pairs[parent].source;
                (2 * s.0 + target.0 % 2, 2 * s.1 + target.1 % 2)
            });
            let source = match guess {
                Some((x, y)) if finer.in_bounds(x, y) && matches.is_source[finer.index(x, y)] => {
                    (x, y)
                }
                _ => matches.random_source(),
            };
            // Not yet measured: the first vote weighs every match alike.
            matches.pairs[k] = Match {
                target,
                source,
                distance: 0.0,
            };
        }
        matches
    }

    /// One PatchMatch pass in scan order (or reversed): each target tries its neighbours'
    /// matches shifted by one pixel, then random sources in shrinking windows around its
    /// best.
    fn improve(&mut self, level: &Level, reverse: bool) {
        let count = self.pairs.len();
        let step: i32 = if reverse { 1 } else { -1 };
        for n in 0..count {
            let k = if reverse { count - 1 - n } else { n };
            let mut best = self.pairs[k];
            best.distance = level.distance(best.target, best.source, f32::INFINITY);
            let consider = |best: &mut Match, source: (i32, i32), is_source: &[bool]| {
                if !level.in_bounds(source.0, source.1)
                    || !is_source[level.index(source.0, source.1)]
                    || source == best.source
                {
                    return;
                }
                let d = level.distance(best.target, source, best.distance);
                if d < best.distance {
                    best.source = source;
                    best.distance = d;
                }
            };
            // Propagation from the neighbours already visited this pass.
            for (dx, dy) in [(step, 0), (0, step)] {
                let (nx, ny) = (best.target.0 + dx, best.target.1 + dy);
                if !level.in_bounds(nx, ny) {
                    continue;
                }
                let neighbour = self.target_at[level.index(nx, ny)];
                if neighbour != usize::MAX {
                    let s = self.pairs[neighbour].source;
                    consider(&mut best, (s.0 - dx, s.1 - dy), &self.is_source);
                }
            }
            // Random search around the best, in windows halving from the whole picture.
            let mut radius = level.width.max(level.height);
            while radius >= 1 {
                let (ox, oy) = (
                    self.random.below((2 * radius + 1) as usize) as i32 - radius,
                    self.random.below((2 * radius + 1) as usize) as i32 - radius,
                );
                let around = (best.source.0 + ox, best.source.1 + oy);
                consider(&mut best, around, &self.is_source);
                radius /= 2;
            }
            self.pairs[k] = best;
        }
    }
}

/// Marsaglia's xorshift64: deterministic, so a picture completes the same way every time.
struct XorShift(u64);

impl XorShift {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Vertical stripes, 6 pixels each of two colours.
    fn stripes(width: u32, height: u32) -> RgbaImage {
        RgbaImage::from_fn(width, height, |x, _| {
            if (x / 6) % 2 == 0 {
                Rgba([200, 60, 40, 255])
            } else {
                Rgba([40, 80, 200, 255])
            }
        })
    }

    fn square_hole(width: u32, height: u32, from: u32, to: u32) -> Hole {
        let inside = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .map(|(x, y)| (from..to).contains(&x) && (from..to).contains(&y))
            .collect();
        Hole::from_pixels(width, height, inside)
    }

    fn mean_error(a: &RgbaImage, b: &RgbaImage, hole: &Hole) -> f32 {
        let mut total = 0.0;
        for (x, y, p) in a.enumerate_pixels() {
            if hole.contains(x, y) {
                let q = b.get_pixel(x, y);
                total += (0..3)
                    .map(|c| (p[c] as f32 - q[c] as f32).abs())
                    .sum::<f32>()
                    / 3.0;
            }
        }
        total / hole.area() as f32
    }

    #[test]
    fn stripes_continue_through_the_hole_where_diffusion_blurs_them() {
        let truth = stripes(96, 96);
        let hole = square_hole(96, 96, 30, 66);
        let mut picture = truth.clone();
        for (x, y, p) in picture.enumerate_pixels_mut() {
            if hole.contains(x, y) {
                *p = Rgba([0, 0, 0, 255]);
            }
        }
        let completed = complete(&picture, &hole).expect("completes");
        let smooth = diffusion_fill(&picture, &hole).expect("fills");
        let (exemplar, membrane) = (
            mean_error(&completed, &truth, &hole),
            mean_error(&smooth, &truth, &hole),
        );
        assert!(
            exemplar < membrane / 2.0,
            "exemplar error {exemplar}, membrane {membrane}"
        );
        // Every filled pixel is one of the two stripe colours, or close to one.
        let stripe_colours = [[200, 60, 40], [40, 80, 200]];
        let near_a_stripe = completed
            .enumerate_pixels()
            .filter(|&(x, y, _)| hole.contains(x, y))
            .filter(|(_, _, p)| {
                stripe_colours
                    .iter()
                    .any(|c| (0..3).all(|k| (p[k] as i32 - c[k]).abs() < 30))
            })
            .count();
        assert!(
            near_a_stripe as f32 > 0.9 * hole.area() as f32,
            "{near_a_stripe}"
        );
    }

    #[test]
    fn the_membrane_fill_of_a_linear_ramp_is_the_ramp() {
        let truth = RgbaImage::from_fn(64, 64, |x, _| Rgba([(x * 4) as u8, 100, 50, 255]));
        let hole = square_hole(64, 64, 20, 44);
        let filled = diffusion_fill(&truth, &hole).expect("fills");
        assert!(mean_error(&filled, &truth, &hole) < 2.0);
    }

    #[test]
    fn known_pixels_are_kept_and_bad_holes_are_refused() {
        let picture = stripes(40, 40);
        let hole = square_hole(40, 40, 10, 20);
        let completed = complete(&picture, &hole).expect("completes");
        for (x, y, p) in picture.enumerate_pixels() {
            if !hole.contains(x, y) {
                assert_eq!(completed.get_pixel(x, y), p);
            }
        }
        assert_eq!(
            complete(&picture, &square_hole(30, 40, 0, 1)),
            Err(InpaintError::SizeMismatch {
                width: 40,
                height: 40,
                hole_width: 30,
                hole_height: 40
            })
        );
        assert_eq!(
            complete(&picture, &square_hole(40, 40, 0, 40)),
            Err(InpaintError::NothingKnown)
        );
        assert_eq!(complete(&picture, &square_hole(40, 40, 0, 0)), Ok(picture));
    }
}
