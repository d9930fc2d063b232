//! The width of the outline's stroke, measured from the picture. Strokes are ink, darker
//! than the paper outside and the paint inside, so the stroke is the dark band of depths
//! (pixels in from the outside) near the outline: it ends where the median brightness at a
//! depth comes back halfway from the darkest depth's to the brightest beyond it. A line
//! drawing's strokes are 3 to 15 pixels wide, and its mask often takes in a few pixels of
//! paper outside them (the real drawings' masks do); the band is measured from the mask's
//! edge, so those are counted in.

use super::chessboard_distance;
use image::RgbaImage;

/// The least width returned: the outline's own anti-aliased pixels.
const LEAST: u32 = 3;

/// A band less than this much (8-bit luminance) darker than what lies beyond it is no stroke.
const CONTRAST: f32 = 30.0;

/// The stroke's width (pixels from the outside, chessboard) along the outline of the
/// character whose pixels of `image` are `known`, `height` pixels tall, looked for within a
/// twentieth of the height; at least 3.
pub fn stroke_width(image: &RgbaImage, known: &[bool], height: u32) -> u32 {
    let limit = (height / 20).max(LEAST) as usize;
    let depth = depths(image.width(), image.height(), known, limit as u32);
    // Each depth's luminances, counted: its median is read off the counts.
    let mut by_depth: Vec<[u32; 256]> = vec![[0; 256]; limit + 1];
    for (p, &d) in image.pixels().zip(&depth) {
        if d > 0 {
            let [r, g, b, _] = p.0;
            let luminance = (0.299 * r as f32 + 0.587 * g as f32 + 0.114 * b as f32) as u8;
            by_depth[d as usize][luminance as usize] += 1;
        }
    }
    let brightness: Vec<f32> = by_depth[1..].iter().map(median).collect();
    let Some(darkest) = (0..brightness.len())
        .filter(|&d| brightness[d].is_finite())
        .min_by(|&a, &b| brightness[a].total_cmp(&brightness[b]))
    else {
        return LEAST;
    };
    let beyond = brightness[darkest..]
        .iter()
        .copied()
        .filter(|b| b.is_finite())
        .fold(f32::NEG_INFINITY, f32::max);
    if beyond - brightness[darkest] < CONTRAST {
        return LEAST;
    }
    let halfway = (brightness[darkest] + beyond) / 2.0;
    let end = (darkest..brightness.len())
        .find(|&d| brightness[d] >= halfway)
        .unwrap_or(brightness.len());
    // `brightness[d]` is depth d + 1's: the stroke is depths 1 to `end`.
    (end as u32).max(LEAST)
}

/// The median of the values `counts` counts (the upper of the middle two for an even
/// number), or NaN for none.
fn median(counts: &[u32; 256]) -> f32 {
    let middle = counts.iter().sum::<u32>() / 2;
    let mut below = 0;
    for (value, &count) in counts.iter().enumerate() {
        below += count;
        if below > middle {
            return value as f32;
        }
    }
    f32::NAN
}

/// Each pixel's depth inside the `known` region: 1 for a known pixel with an unknown
/// 8-neighbour (or on the image's edge), 2 for one next to those, and so on up to `limit`;
/// 0 for unknown pixels and those deeper than `limit`. A known pixel's depth is its
/// chessboard distance to the nearest unknown one, or past the image's edge.
fn depths(width: u32, height: u32, known: &[bool], limit: u32) -> Vec<u32> {
    let unknown: Vec<bool> = known.iter().map(|&k| !k).collect();
    let (w, h) = (width as usize, height as usize);
    chessboard_distance(width, height, &unknown)
        .into_iter()
        .enumerate()
        .map(|(i, d)| {
            let (x, y) = (i % w, i / w);
            let past_edge = (x + 1).min(y + 1).min(w - x).min(h - y) as u32;
            let depth = d.min(past_edge);
            if depth <= limit { depth } else { 0 }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn a_drawn_ring_is_as_wide_as_it_was_drawn() {
        // A 60 × 60 white square with a 6-pixel dark frame round it, on grey.
        let (known, image): (Vec<bool>, Vec<Rgba<u8>>) = (0..3600)
            .map(|i| {
                let (x, y) = ((i % 60) as f32 - 29.5, (i / 60) as f32 - 29.5);
                let r = x.abs().max(y.abs());
                let colour = match r {
                    r if r < 22.0 => Rgba([250, 250, 250, 255]),
                    r if r < 28.0 => Rgba([40, 30, 120, 255]),
                    _ => Rgba([128, 128, 128, 255]),
                };
                (r < 28.0, colour)
            })
            .unzip();
        let image = RgbaImage::from_fn(60, 60, |x, y| image[(y * 60 + x) as usize]);
        assert_eq!(stroke_width(&image, &known, 300), 6);
        // With two pixels of the grey paper inside the mask, the stroke is two deeper.
        let wider: Vec<bool> = (0..3600)
            .map(|i| {
                ((i % 60) as f32 - 29.5)
                    .abs()
                    .max(((i / 60) as f32 - 29.5).abs())
                    < 30.0
            })
            .collect();
        assert_eq!(stroke_width(&image, &wider, 300), 8);
        // All one colour: nothing to find.
        let plain = RgbaImage::from_pixel(60, 60, Rgba([40, 30, 120, 255]));
        assert_eq!(stroke_width(&plain, &known, 300), LEAST);
    }
}
