//! The nearest-neighbour field of one pyramid level: a known patch for every patch touching
//! the hole, found and improved by PatchMatch (Barnes, Shechtman, Finkelstein and Goldman
//! 2009: random guesses, propagation of good matches to neighbours, and a random search
//! around the best).

use super::level::{Level, Patches};
use rayon::prelude::*;

/// The targets are matched in this many bands of consecutive targets at once. It is fixed,
/// not the number of cores, so that the field (and the picture) come out the same whatever
/// the number of cores; a target on a band's edge takes its neighbour's match from the previous pass.
const BANDS: usize = 8;

/// What [`Matches`] holds for a pixel on which no target is centred.
const NO_TARGET: u32 = u32::MAX;

/// An odd multiplier that spreads consecutive target numbers over the seeds of random picks
/// (the 64-bit golden ratio).
const PICK: u64 = 0x9E37_79B9_7F4A_7C15;

/// One target patch's match.
#[derive(Clone, Copy, Debug)]
pub(super) struct Match {
    pub(super) target: (i32, i32),
    pub(super) source: (i32, i32),
    distance: f32,
}

/// The matches of one level.
pub(super) struct Matches {
    pairs: Vec<Match>,
    /// The known patches' centres, and whether each pixel is one.
    sources: Vec<(i32, i32)>,
    is_source: Vec<bool>,
    /// Each pixel's target number, or [`NO_TARGET`].
    target_at: Vec<u32>,
    /// Whether the distances are measured: the matches inherited from a coarser level
    /// are not (they were measured there, on other pixels).
    measured: bool,
    random: XorShift,
}

impl Matches {
    fn empty(level: &Level, seed: u64) -> Matches {
        let Patches { sources, targets } = level.patches();
        let mut is_source = vec![false; level.len()];
        for &(x, y) in &sources {
            is_source[level.index(x, y)] = true;
        }
        let mut target_at = vec![NO_TARGET; level.len()];
        for (k, &(x, y)) in targets.iter().enumerate() {
            target_at[level.index(x, y)] = k as u32;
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
            measured: false,
            random: XorShift(seed | 1),
        }
    }

    /// Every target matched to a random known patch; none where the level has no known
    /// patch to match to.
    pub(super) fn random(level: &Level, seed: u64) -> Option<Matches> {
        let mut matches = Matches::empty(level, seed);
        if matches.sources.is_empty() {
            return None;
        }
        for k in 0..matches.pairs.len() {
            matches.pairs[k].source = matches.random_source();
        }
        Some(matches)
    }

    fn random_source(&mut self) -> (i32, i32) {
        self.sources[self.random.below(self.sources.len())]
    }

    /// These matches doubled onto the next finer level: each target takes its coarse
    /// parent's source, shifted by its place within the parent (or a random one if that is
    /// not a known patch here).
    pub(super) fn upsampled(&self, finer: &Level) -> Matches {
        let seed = self.random.0.rotate_left(17);
        let mut matches = Matches::empty(finer, seed);
        let coarse_width = (finer.width() + 1) / 2;
        let (sources, is_source) = (&matches.sources, &matches.is_source);
        matches.pairs.par_iter_mut().enumerate().for_each(|(k, m)| {
            let target = m.target;
            let parent = self.target_at[(target.1 / 2 * coarse_width + target.0 / 2) as usize];
            let guess = (parent != NO_TARGET).then(|| {
                let s = self.pairs[parent as usize].source;
                (2 * s.0 + target.0 % 2, 2 * s.1 + target.1 % 2)
            });
            m.source = match guess {
                Some((x, y)) if finer.in_bounds(x, y) && is_source[finer.index(x, y)] => (x, y),
                // A random pick that depends on the target alone, whichever thread makes it.
                _ => {
                    sources[XorShift((seed ^ k as u64).wrapping_mul(PICK) | 1).below(sources.len())]
                }
            };
            m.distance = f32::INFINITY;
        });
        matches
    }

    /// The matches, their targets in scan order.
    pub(super) fn pairs(&self) -> &[Match] {
        &self.pairs
    }

    fn band_length(&self) -> usize {
        self.pairs.len().div_ceil(BANDS).max(1)
    }

    /// Each match's vote weight, by target number: Wexler et al.'s similarity weight, whose
    /// scale is the matches' median distance.
    pub(super) fn weights(&self) -> Vec<f32> {
        if !self.measured {
            // A vote before any measure (a level's first) weighs every match alike.
            return vec![1.0; self.pairs.len()];
        }
        let mut distances: Vec<f32> = self.pairs.iter().map(|m| m.distance).collect();
        let middle = distances.len() / 2;
        let scale = if distances.is_empty() {
            1.0
        } else {
            *distances
                .select_nth_unstable_by(middle, |a, b| a.total_cmp(b))
                .1
        }
        .max(1e-6);
        self.pairs
            .par_iter()
            .map(|m| (-m.distance / (2.0 * scale)).exp())
            .collect()
    }

    /// Every match's distance measured on the level as it now is.
    pub(super) fn measure(&mut self, level: &Level) {
        self.pairs.par_iter_mut().for_each(|m| {
            m.distance = level.distance(m.target, m.source, f32::INFINITY);
        });
        self.measured = true;
    }

    /// One PatchMatch pass in scan order (or reversed), band by band in parallel: each
    /// target tries its neighbours' matches shifted by one pixel, then random sources in
    /// windows halving from `search_radius` around its best.
    pub(super) fn improve(&mut self, level: &Level, reverse: bool, search_radius: i32) {
        let before: Vec<(i32, i32)> = self.pairs.iter().map(|m| m.source).collect();
        let band = self.band_length();
        let seeds: Vec<u64> = (0..BANDS).map(|_| self.random.next()).collect();
        let (target_at, is_source) = (&self.target_at, &self.is_source);
        let step: i32 = if reverse { 1 } else { -1 };
        self.pairs
            .par_chunks_mut(band)
            .zip(seeds)
            .enumerate()
            .for_each(|(b, (pairs, seed))| {
                let start = b * band;
                let mut random = XorShift(seed | 1);
                let count = pairs.len();
                for n in 0..count {
                    let k = if reverse { count - 1 - n } else { n };
                    let mut best = pairs[k];
                    let consider = |best: &mut Match, source: (i32, i32)| {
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
                    // Propagation from the neighbours already visited this pass (in this
                    // band; another band's as it was before the pass).
                    for (dx, dy) in [(step, 0), (0, step)] {
                        let (nx, ny) = (best.target.0 + dx, best.target.1 + dy);
                        if !level.in_bounds(nx, ny) {
                            continue;
                        }
                        let neighbour = target_at[level.index(nx, ny)];
                        if neighbour == NO_TARGET {
                            continue;
                        }
                        let neighbour = neighbour as usize;
                        let s = match neighbour.checked_sub(start) {
                            Some(j) if j < count => pairs[j].source,
                            _ => before[neighbour],
                        };
                        consider(&mut best, (s.0 - dx, s.1 - dy));
                    }
                    // Random search around the best, in windows halving from the radius.
                    let mut radius = search_radius;
                    while radius >= 1 {
                        let (ox, oy) = (
                            random.below((2 * radius + 1) as usize) as i32 - radius,
                            random.below((2 * radius + 1) as usize) as i32 - radius,
                        );
                        let around = (best.source.0 + ox, best.source.1 + oy);
                        consider(&mut best, around);
                        radius /= 2;
                    }
                    pairs[k] = best;
                }
            });
    }
}

/// Marsaglia's xorshift64: deterministic, so a picture completes the same way every time.
struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}
