//! Picture completion (§3 leaves it to inpainting): the region the character covered is
//! filled from the rest of the picture, so the picture can stay behind as the scene's backdrop
//! while the character steps out of it.
//!
//! [`complete`] is exemplar-based completion as Wexler, Shechtman and Irani (2007,
//! "Space-time completion of video") pose it: the filled region should be made of patches
//! that each look like some patch of the known picture. It is solved coarse to fine over an
//! image pyramid ([`level`]); at each level the nearest known patch of every patch touching
//! the hole is found with PatchMatch ([`field`]: Barnes, Shechtman, Finkelstein and Goldman
//! 2009), and each hole pixel becomes the vote of the matched patches covering it, weighted
//! by their similarity once measured. Stripes, edges and paper grain therefore continue into the hole instead of
//! blurring.
//!
//! [`diffusion_fill`] is the membrane (harmonic) fill — the smooth interpolation of the
//! hole's boundary colours — solved coarse to fine as well. It starts the exemplar fill at
//! its coarsest level, and it is the baseline the exemplar fill is measured against.
//!
//! The work is spent where it pays: the coarsest level, where the hole is a few patches
//! wide, searches the whole picture for many rounds and so settles what goes where; each
//! finer level inherits its matches and sharpens them in one pass, searching only near
//! them; the finest, with four times the pixels of the one below, only votes. Matching and
//! voting run on all cores, in bands whose number does not depend on theirs, so a picture
//! completes the same way whatever the number of cores.

mod field;
mod level;

use super::mask::CoverageMask;
use field::Matches;
use image::RgbaImage;
use level::{Halving, Level};
use thiserror::Error;

/// Patches are `2·PATCH_RADIUS + 1` pixels square.
const PATCH_RADIUS: i32 = 3;

/// The coarsest level is the first whose hole is no wider than this many patch widths
/// (measured as the largest distance from a hole pixel to the known picture).
const COARSEST_HOLE_PATCHES: usize = 2;

/// A level with fewer known patches than this is too coarse to match from.
const MIN_SOURCES: usize = 64;

/// Rounds of matching (PatchMatch's two passes, forward and back) and voting at the
/// coarsest level, where the matches start at random.
const COARSEST_ROUNDS: usize = 8;

/// How far (pixels) the random search of a level finer than the coarsest strays from a
/// patch's inherited match: the coarser levels have already searched the whole picture.
const FINER_SEARCH_RADIUS: i32 = 4;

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
        let touched: Vec<bool> = mask.values().iter().map(|&c| c > 0.0).collect();
        Hole {
            width: mask.width,
            height: mask.height,
            inside: level::grown(&touched, mask.width as usize, margin as usize),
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
    loop {
        let last = pyramid.last().expect("not empty");
        if last.hole_within(COARSEST_HOLE_PATCHES * (2 * PATCH_RADIUS as usize + 1)) {
            break;
        }
        let coarser = last.halved(Halving::HoleIfAny);
        if coarser.patches().sources.len() < MIN_SOURCES {
            break;
        }
        pyramid.push(coarser);
    }
    let mut level = pyramid.pop().expect("at least the picture itself");
    level.fill_membrane();
    let Some(mut matches) = Matches::random(&level, 1) else {
        // No patch of the picture is wholly known (it, or the strip given, is only a few
        // pixels across): there is nothing to copy from, and the smooth fill stands.
        return Ok(level.into_picture(picture));
    };
    let whole_picture = level.width().max(level.height());
    level.refine(&mut matches, COARSEST_ROUNDS, 2, whole_picture);
    while let Some(mut finer) = pyramid.pop() {
        matches = matches.upsampled(&finer);
        finer.vote(&matches);
        // The finest level only votes with the matches it inherits (its sources are the
        // picture's own patches at full resolution, so the vote brings back the grain);
        // every other is sharpened by one pass first.
        if !pyramid.is_empty() {
            finer.refine(&mut matches, 1, 1, FINER_SEARCH_RADIUS);
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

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
    fn a_picture_completes_the_same_on_any_number_of_threads() {
        // Noise, so that many patches are nearly as good a match and any difference in
        // the order of the search would show.
        let mut state = 7u32;
        let picture = RgbaImage::from_fn(120, 90, |_, _| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let [r, g, b, _] = state.to_le_bytes();
            Rgba([r, g, b, 255])
        });
        let hole = square_hole(120, 90, 25, 70);
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a thread pool")
                .install(|| complete(&picture, &hole).expect("completes"))
        };
        let one = on(1);
        assert_ne!(one, picture, "the hole was filled");
        assert!(on(3) == one, "three threads fill it as one does");
    }

    #[test]
    fn a_picture_too_small_for_a_whole_patch_gets_the_smooth_fill() {
        let picture = stripes(30, 5);
        let hole = square_hole(30, 5, 1, 4);
        assert_eq!(complete(&picture, &hole), diffusion_fill(&picture, &hole));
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
