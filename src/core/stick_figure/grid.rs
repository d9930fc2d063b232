//! The character's coverage on a coarse working grid: one solid region (the largest piece,
//! its holes filled, so that its medial axis is a tree) and each cell's distance to the
//! outside. Working coarse keeps the estimate's cost independent of the picture's size.

use crate::core::mask::{CoverageMask, THRESHOLD};
use crate::core::regions::{largest_piece, reached_from_border};
use bevy::math::Vec2;

/// The grid's longest side, in cells: fine enough for a finger-wide arm of a figure that
/// fills its picture, coarse enough for the whole estimate to take a few milliseconds.
const LONGEST_SIDE: f32 = 200.0;

/// The figure on the grid, with a one-cell empty border so that every inside cell has four
/// neighbours.
pub(super) struct Grid {
    pub width: usize,
    pub inside: Vec<bool>,
    /// Distance of each cell's centre to the nearest outside cell's centre, in cells.
    pub radius: Vec<f32>,
    /// Grid cells per picture pixel.
    scale: f32,
}

impl Grid {
    /// The largest piece of `mask`, or `None` where nothing is covered.
    pub fn of(mask: &CoverageMask) -> Option<Grid> {
        let (picture_width, picture_height) = (mask.width as usize, mask.height as usize);
        let scale = (LONGEST_SIDE / picture_width.max(picture_height) as f32).min(1.0);
        let cells = |length: usize| ((length as f32 * scale).ceil() as usize).max(1) + 2;
        let (width, height) = (cells(picture_width), cells(picture_height));
        // Each cell's coverage is the mean of the pixels it holds, so a thin limb that no
        // single pixel centre decides still counts where it covers half of a cell.
        let mut sum = vec![0.0f32; width * height];
        let mut count = vec![0u32; width * height];
        // `floor(p × scale)` stays below `ceil(length × scale)` for every pixel `p < length`.
        let cell_of = |pixel: usize| (pixel as f32 * scale) as usize;
        for (y, row) in mask.values().chunks(picture_width.max(1)).enumerate() {
            let row_start = (cell_of(y) + 1) * width;
            for (x, value) in row.iter().enumerate() {
                let cell = row_start + cell_of(x) + 1;
                sum[cell] += value;
                count[cell] += 1;
            }
        }
        let covered: Vec<bool> = sum
            .iter()
            .zip(&count)
            .map(|(&s, &n)| n > 0 && s >= THRESHOLD * n as f32)
            .collect();
        if !covered.contains(&true) {
            return None;
        }
        // Its holes filled: inside is what the border does not reach around the piece.
        let piece = largest_piece(&covered, width, height);
        let inside: Vec<bool> = reached_from_border(&piece, width, height)
            .into_iter()
            .map(|outside| !outside)
            .collect();
        let radius = distance_to_outside(&inside, width, height);
        Some(Grid {
            width,
            inside,
            radius,
            scale,
        })
    }

    /// The picture position (pixels) of grid position `cell` (in cells, a cell's centre at
    /// its whole coordinates).
    pub fn picture_position(&self, cell: Vec2) -> Vec2 {
        // The border cell before the first: cell 1 covers pixels 0 to 1 / scale.
        (cell - Vec2::splat(0.5)) / self.scale
    }

    /// Cell `index`'s `(x, y)`, in cells.
    pub fn position(&self, index: usize) -> Vec2 {
        Vec2::new((index % self.width) as f32, (index / self.width) as f32)
    }

    /// The figure's size: the longer side of its bounding box, in cells.
    pub fn size(&self) -> f32 {
        let (mut low, mut high) = (Vec2::MAX, Vec2::MIN);
        for cell in (0..self.inside.len()).filter(|&c| self.inside[c]) {
            let p = self.position(cell);
            (low, high) = (low.min(p), high.max(p));
        }
        let extent = high - low + Vec2::ONE;
        extent.x.max(extent.y)
    }
}

/// The exact Euclidean distance of each cell to the nearest outside cell, by the lower
/// envelope of parabolas, one row and then one column at a time (Felzenszwalb and
/// Huttenlocher, "Distance Transforms of Sampled Functions", 2012).
fn distance_to_outside(inside: &[bool], width: usize, height: usize) -> Vec<f32> {
    let far = ((width * width + height * height) as f32) * 4.0;
    let mut squared: Vec<f32> = inside.iter().map(|&i| if i { far } else { 0.0 }).collect();
    let mut line = Vec::new();
    for y in 0..height {
        line.clear();
        line.extend_from_slice(&squared[y * width..(y + 1) * width]);
        let row = lower_envelope(&line);
        squared[y * width..(y + 1) * width].copy_from_slice(&row);
    }
    for x in 0..width {
        line.clear();
        line.extend((0..height).map(|y| squared[y * width + x]));
        for (y, value) in lower_envelope(&line).into_iter().enumerate() {
            squared[y * width + x] = value;
        }
    }
    squared.into_iter().map(f32::sqrt).collect()
}

/// `min over q of (p − q)² + f(q)` for every `p`: the one-dimensional squared distance.
fn lower_envelope(f: &[f32]) -> Vec<f32> {
    let n = f.len();
    let mut vertices = vec![0usize; n];
    let mut bounds = vec![0.0f32; n + 1];
    let mut k = 0;
    bounds[0] = f32::NEG_INFINITY;
    bounds[1] = f32::INFINITY;
    let meet = |q: usize, v: usize| {
        let (q, v) = (q as f32, v as f32);
        ((f[q as usize] + q * q) - (f[v as usize] + v * v)) / (2.0 * (q - v))
    };
    for q in 1..n {
        let mut s = meet(q, vertices[k]);
        while s <= bounds[k] {
            k -= 1;
            s = meet(q, vertices[k]);
        }
        k += 1;
        vertices[k] = q;
        bounds[k] = s;
        bounds[k + 1] = f32::INFINITY;
    }
    k = 0;
    (0..n)
        .map(|p| {
            while bounds[k + 1] < p as f32 {
                k += 1;
            }
            let d = p as f32 - vertices[k] as f32;
            d * d + f[vertices[k]]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_to_outside_is_euclidean() {
        // A 9×9 square of inside cells in an 11×11 grid: the centre is five cells from the
        // nearest outside cell, a corner cell one.
        let (width, height) = (11, 11);
        let inside: Vec<bool> = (0..width * height)
            .map(|i| (1..10).contains(&(i % width)) && (1..10).contains(&(i / width)))
            .collect();
        let radius = distance_to_outside(&inside, width, height);
        assert_eq!(radius[5 * width + 5], 5.0);
        assert_eq!(radius[width + 1], 1.0);
        assert_eq!(radius[0], 0.0);
    }
}
