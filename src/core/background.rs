//! The character's coverage found without a mask (§3's "automatic background estimate"): for
//! a drawing on paper, or a character on any plain background, whose outline is drawn or
//! stands out from what is around it.
//!
//! The background's colour is modelled as a smooth surface over the picture (a quadratic in
//! x and y for each channel, so that uneven lighting across photographed paper is not taken
//! for ink), fitted first to the picture's border and then again to every pixel found to be
//! background. Ink is whatever stands out from that surface by more than the background's
//! own noise allows. Then, after the way AnimatedDrawings segments a drawing: the ink is
//! thickened to close small gaps in its strokes, everything reached from the border without
//! crossing ink is background, the rest is the character (its enclosed paper included),
//! thinned back by as much as the ink was thickened, and only the largest piece is kept.

use super::mask::CoverageMask;
use super::regions::{NO_PIECE, largest_piece, pieces, reached_from_border};
use image::RgbaImage;

/// How far (RGB distance) a pixel must stand from the background, at the least, to be ink.
const MIN_CONTRAST: f32 = 30.0;

/// The contrast threshold in units of the background's own noise (its median deviation from
/// the fitted surface).
const NOISE_FACTOR: f32 = 6.0;

/// How far strokes are thickened to close gaps, as a fraction of the picture's larger side.
const GAP_CLOSING: f32 = 0.004;

/// The character's coverage in `picture`, estimated from its background.
pub fn estimate_mask(picture: &RgbaImage) -> CoverageMask {
    let (width, height) = picture.dimensions();
    let (w, h) = (width as usize, height as usize);
    let side = width.max(height) as f32;
    let colours: Vec<[f32; 3]> = picture
        .pixels()
        .map(|p| [p.0[0], p.0[1], p.0[2]].map(f32::from))
        .collect();
    let on_border: Vec<bool> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            x == 0 || y == 0 || x == w - 1 || y == h - 1
        })
        .collect();
    // The background surface from the border, then from all that it shows to be background.
    let mut contrast = ink_against(&colours, w, h, &on_border);
    let background: Vec<bool> = contrast.ink().iter().map(|&i| !i).collect();
    if background.iter().any(|&b| b) {
        contrast = ink_against(&colours, w, h, &background);
    }
    let ink = contrast.ink();

    let reach = ((GAP_CLOSING * side).round() as usize).max(1);
    let closed = grow(&ink, w, h, reach);
    let background = reached_from_border(&closed, w, h);
    let mut character: Vec<bool> = background.iter().map(|&b| !b).collect();
    open_enclosed_background(&mut character, &ink, &closed, &contrast, w, h);
    let thinned: Vec<bool> = grow(
        &character.iter().map(|&c| !c).collect::<Vec<_>>(),
        w,
        h,
        reach,
    )
    .into_iter()
    .map(|outside| !outside)
    .collect();
    let kept = largest_piece(&thinned, w, h);
    CoverageMask::from_values(
        width,
        height,
        kept.iter().map(|&k| if k { 1.0 } else { 0.0 }).collect(),
    )
}

/// Refits of the background surface, each without the samples the last one fitted worst.
const TRIMMED_FITS: usize = 3;

/// Which pixels are ink against the background surface fitted to the `samples` pixels. The
/// samples may include some of the character (where it touches the border): the fit is
/// repeated without those far from the last fit, so that the surface is the background's.
fn ink_against(colours: &[[f32; 3]], w: usize, h: usize, samples: &[bool]) -> Contrast {
    let at = |i: usize| {
        (
            (i % w) as f32 / w as f32 - 0.5,
            (i / w) as f32 / h as f32 - 0.5,
        )
    };
    let mut kept: Vec<usize> = (0..w * h).filter(|&i| samples[i]).collect();
    let mut surface = Surface::fit(kept.iter().map(|&i| (at(i), colours[i])));
    let contrast_to = |surface: &Surface, i: usize| {
        let (c, b) = (colours[i], surface.at(at(i)));
        (0..3).map(|k| (c[k] - b[k]).powi(2)).sum::<f32>().sqrt()
    };
    let mut noise = 0.0;
    for round in 0..=TRIMMED_FITS {
        let mut residuals: Vec<f32> = kept.iter().map(|&i| contrast_to(&surface, i)).collect();
        residuals.sort_by(f32::total_cmp);
        noise = residuals.get(residuals.len() / 2).copied().unwrap_or(0.0);
        if round == TRIMMED_FITS {
            break;
        }
        let cut = MIN_CONTRAST.max(NOISE_FACTOR * noise);
        kept.retain(|&i| contrast_to(&surface, i) <= cut);
        if kept.is_empty() {
            break;
        }
        surface = Surface::fit(kept.iter().map(|&i| (at(i), colours[i])));
    }
    Contrast {
        values: (0..w * h).map(|i| contrast_to(&surface, i)).collect(),
        threshold: MIN_CONTRAST.max(NOISE_FACTOR * noise),
    }
}

/// Each pixel's distance from the background surface, and the distance that makes ink.
struct Contrast {
    values: Vec<f32>,
    threshold: f32,
}

impl Contrast {
    fn ink(&self) -> Vec<bool> {
        self.values.iter().map(|&c| c > self.threshold).collect()
    }
}

/// A colour varying smoothly over the picture: per channel, a quadratic in the position
/// (x and y from −½ to ½ across the picture).
struct Surface([[f32; 6]; 3]);

impl Surface {
    fn terms((x, y): (f32, f32)) -> [f32; 6] {
        [1.0, x, y, x * x, x * y, y * y]
    }

    /// The least-squares surface through `samples` (position, colour).
    fn fit(samples: impl Iterator<Item = ((f32, f32), [f32; 3])>) -> Surface {
        let mut normal = [[0.0f64; 6]; 6];
        let mut rhs = [[0.0f64; 6]; 3];
        for (at, colour) in samples {
            let t = Surface::terms(at).map(f64::from);
            for r in 0..6 {
                for c in 0..6 {
                    normal[r][c] += t[r] * t[c];
                }
                for k in 0..3 {
                    rhs[k][r] += t[r] * f64::from(colour[k]);
                }
            }
        }
        // A little damping keeps the system solvable when the samples are few or lie on a
        // line; it pulls the curvature terms toward flat.
        for (r, row) in normal.iter_mut().enumerate() {
            row[r] += 1e-6 * (1.0 + row[r]);
        }
        Surface(rhs.map(|b| solve(normal, b).map(|v| v as f32)))
    }

    fn at(&self, p: (f32, f32)) -> [f32; 3] {
        let t = Surface::terms(p);
        self.0.map(|c| c.iter().zip(&t).map(|(a, b)| a * b).sum())
    }
}

/// `a⁻¹ b` by Gaussian elimination with partial pivoting (a is small and positive definite).
fn solve(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> [f64; 6] {
    for col in 0..6 {
        let pivot = (col..6)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .expect("rows below");
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (above, below) = a.split_at_mut(col + 1);
        let pivot_row = &above[col];
        for (offset, row) in below.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[col + 1 + offset] -= f * b[col];
        }
    }
    let mut x = [0.0; 6];
    for row in (0..6).rev() {
        let tail: f64 = (row + 1..6).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - tail) / a[row][row];
    }
    x
}

/// `set` grown by `reach` pixels in every direction (a square), in two sliding passes.
fn grow(set: &[bool], w: usize, h: usize, reach: usize) -> Vec<bool> {
    let pass = |input: &[bool], along_rows: bool| -> Vec<bool> {
        let (n, lines) = if along_rows { (w, h) } else { (h, w) };
        let at = |line: usize, i: usize| {
            if along_rows {
                line * w + i
            } else {
                i * w + line
            }
        };
        let mut out = vec![false; w * h];
        for line in 0..lines {
            // The distance back to the last set pixel, swept both ways.
            let mut since = usize::MAX;
            for i in 0..n {
                since = if input[at(line, i)] {
                    0
                } else {
                    since.saturating_add(1)
                };
                out[at(line, i)] = since <= reach;
            }
            since = usize::MAX;
            for i in (0..n).rev() {
                since = if input[at(line, i)] {
                    0
                } else {
                    since.saturating_add(1)
                };
                out[at(line, i)] |= since <= reach;
            }
        }
        out
    };
    pass(&pass(set, true), false)
}

/// A character painted in colour is mostly ink (more than [`PAINTED`] of its area), so what
/// paper it encloses (between an arm and the body, between the legs) is background seen
/// through it: such pieces, each at least [`ENCLOSED_BACKGROUND`] of the character's area and
/// on average clearly the background's colour (not white paint a little off it), are taken
/// out; smaller ones, such as the whites of the eyes, stay. A line drawing is mostly paper
/// inside its strokes, and keeps it. `ink` is the ink as found, `closed` thickened.
fn open_enclosed_background(
    character: &mut [bool],
    ink: &[bool],
    closed: &[bool],
    contrast: &Contrast,
    w: usize,
    h: usize,
) {
    let area = character.iter().filter(|&&c| c).count();
    let inked = character.iter().zip(ink).filter(|&(&c, &i)| c && i).count();
    if inked as f32 <= PAINTED * area as f32 {
        return;
    }
    let paper: Vec<bool> = character
        .iter()
        .zip(closed)
        .map(|(&c, &i)| c && !i)
        .collect();
    let (labels, sizes) = pieces(&paper, w, h);
    let mut contrast_sums = vec![0.0f32; sizes.len()];
    for (&label, &c) in labels.iter().zip(&contrast.values) {
        if label != NO_PIECE {
            contrast_sums[label as usize] += c;
        }
    }
    let least = ENCLOSED_BACKGROUND * area as f32;
    let open: Vec<bool> = sizes
        .iter()
        .zip(&contrast_sums)
        .map(|(&size, &sum)| {
            size as f32 >= least && sum / size as f32 <= PAPER_CONTRAST * contrast.threshold
        })
        .collect();
    for (c, label) in character.iter_mut().zip(labels) {
        if label != NO_PIECE && open[label as usize] {
            *c = false;
        }
    }
}

/// The least part of a character's area that is ink for it to be taken as painted. The
/// project's painted pictures are 76–79% ink and Kenney's cut-outs 87–90%; a line drawing
/// in thick strokes is less (AnimatedDrawings' char4, in pencil, 58%; char1 42%).
const PAINTED: f32 = 2.0 / 3.0;

/// The smallest enclosed piece of paper, as a fraction of a painted character's area, that
/// is taken for background.
const ENCLOSED_BACKGROUND: f32 = 0.005;

/// How far (a fraction of the ink threshold) an enclosed piece may stand from the background
/// on average and still be taken for it.
const PAPER_CONTRAST: f32 = 0.35;

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn an_outlined_shape_on_shaded_paper_is_found_with_its_inside() {
        // Paper darkening from left to right, a ring drawn in ink (with a one-pixel gap), and
        // an ink speck elsewhere.
        let picture = RgbaImage::from_fn(200, 160, |x, y| {
            let paper = 235.0 - 50.0 * x as f32 / 200.0;
            let d = ((x as f32 - 90.0).powi(2) + (y as f32 - 80.0).powi(2)).sqrt();
            let ink =
                ((d - 40.0).abs() < 2.0 && !(x == 90 && y < 60)) || (x / 3 == 60 && y / 3 == 10);
            let v = if ink { 60.0 } else { paper } as u8;
            Rgba([v, v, v, 255])
        });
        let mask = estimate_mask(&picture);
        let inside = |x: i64, y: i64| mask.get(x, y) > 0.5;
        assert!(inside(90, 80), "the paper inside the ring is the character");
        assert!(inside(90 + 41, 80), "the ring's stroke is");
        assert!(
            !inside(90 + 45, 80) && !inside(5, 5),
            "the paper outside is not"
        );
        assert!(!inside(181, 31), "a speck apart is dropped");
    }
}
