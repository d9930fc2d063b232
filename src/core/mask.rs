//! The character's coverage of the picture, pixel by pixel: from the picture's alpha (a
//! cut-out), from a separate grey mask, or estimated from the background
//! ([`super::background`]). The contour loop (§3) is traced from it, and the fit keeps the
//! skin inside it.

use image::{GrayImage, RgbaImage};

/// Coverage of the character at each pixel, 0 (background) to 1 (character).
#[derive(Clone, Debug, PartialEq)]
pub struct CoverageMask {
    pub width: u32,
    pub height: u32,
    values: Vec<f32>,
}

/// Coverage at or above this counts as the character.
pub const THRESHOLD: f32 = 0.5;

impl CoverageMask {
    /// The picture's alpha channel.
    pub fn from_alpha(picture: &RgbaImage) -> Self {
        CoverageMask {
            width: picture.width(),
            height: picture.height(),
            values: picture.pixels().map(|p| p.0[3] as f32 / 255.0).collect(),
        }
    }

    /// A separate grey mask: white is the character.
    pub fn from_gray(mask: &GrayImage) -> Self {
        CoverageMask {
            width: mask.width(),
            height: mask.height(),
            values: mask.pixels().map(|p| p.0[0] as f32 / 255.0).collect(),
        }
    }

    /// A mask from coverage values, row by row.
    pub fn from_values(width: u32, height: u32, values: Vec<f32>) -> Self {
        assert_eq!(
            values.len(),
            (width * height) as usize,
            "one value per pixel"
        );
        CoverageMask {
            width,
            height,
            values,
        }
    }

    /// Every pixel's coverage, row by row.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The lowest row (the largest y) any pixel of which is covered, if any is.
    pub fn lowest_row(&self) -> Option<u32> {
        let width = self.width.max(1) as usize;
        (self.values.iter().rposition(|&v| v >= THRESHOLD)).map(|i| (i / width) as u32)
    }

    /// The coverage of any of `masks` (of one size) at each pixel: nothing where none is
    /// given.
    pub fn union(masks: &[&CoverageMask]) -> Option<CoverageMask> {
        let (first, rest) = masks.split_first()?;
        let mut union = (*first).clone();
        for mask in rest {
            for (u, &v) in union.values.iter_mut().zip(&mask.values) {
                *u = u.max(v);
            }
        }
        Some(union)
    }

    /// Coverage at pixel `(x, y)`; zero outside the picture.
    pub fn get(&self, x: i64, y: i64) -> f32 {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            0.0
        } else {
            self.values[(y * self.width as i64 + x) as usize]
        }
    }
}
