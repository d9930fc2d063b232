//! Touching the texture up by hand (§4.5: the texture transferred from the picture is one
//! "the user can modify"): brush strokes painted on the picture's crop. They are kept in
//! picture pixels, as the texture's coordinates are, so a stroke shows where it was painted
//! on the front and, mirrored, on the back, and a refit (which moves the coordinates, not
//! the crop) keeps it where it is.

use bevy::math::Vec2;
use bevy::reflect::{Reflect, std_traits::ReflectDefault};
use image::RgbaImage;
use serde::{Deserialize, Serialize};

/// One stroke of the brush: a round brush of `radius` pixels along `points` (picture
/// pixels), in `colour` (sRGB, its alpha how much it covers), its edge smoothed over a
/// pixel. Where the stroke crosses itself it covers once.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BrushStroke {
    pub radius: f32,
    pub colour: [u8; 4],
    #[serde(with = "points")]
    pub points: Vec<Vec2>,
}

/// The strokes painted on a character's texture, in the order they were painted.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Reflect)]
#[reflect(opaque)]
#[reflect(Debug, Default, PartialEq)]
#[serde(transparent)]
pub struct TexturePaint(pub Vec<BrushStroke>);

/// The most pixel visits painting one list of strokes (a character's, or a part's) may
/// take: a few hundred times what a person's strokes over a whole drawing take, a second
/// or so. Painting visits every pixel of each segment's box, so a file of strokes can ask
/// for any amount of work.
pub const MAX_PAINT_WORK: f64 = 5e8;

impl TexturePaint {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// How many pixels painting the strokes visits at most (each segment's box, its radius
    /// around it; points that are not numbers make it infinite, as a radius that is not one
    /// paints nothing).
    pub fn work(&self) -> f64 {
        self.0
            .iter()
            .map(|stroke| {
                let reach = 2.0 * (stroke.radius.max(0.0) as f64 + 1.0);
                let segment = |a: Vec2, b: Vec2| {
                    let d = (b - a).abs().as_dvec2();
                    let work = (d.x + reach) * (d.y + reach);
                    if work.is_finite() {
                        work
                    } else {
                        f64::INFINITY
                    }
                };
                match stroke.points.as_slice() {
                    [] => 0.0,
                    [only] => segment(*only, *only),
                    points => points.windows(2).map(|w| segment(w[0], w[1])).sum(),
                }
            })
            .sum()
    }

    /// Paints the strokes in order onto `image`, a crop of the picture whose top-left
    /// corner is at `origin` in it.
    pub fn paint(&self, image: &mut RgbaImage, origin: (u32, u32)) {
        let offset = Vec2::new(origin.0 as f32, origin.1 as f32);
        for stroke in &self.0 {
            stroke.paint(image, offset);
        }
    }
}

/// How much of each pixel of a rectangle a stroke covers, 0 to 1.
pub struct StrokeCover {
    /// The rectangle's least corner and its size (pixels).
    pub corner: (u32, u32),
    pub size: (u32, u32),
    /// Row by row.
    pub values: Vec<f32>,
}

impl BrushStroke {
    /// The stroke's cover of each pixel it reaches on a `width` × `height` picture whose
    /// pixels lie at the stroke's points less `offset`; none where it reaches none.
    pub fn cover(&self, (width, height): (u32, u32), offset: Vec2) -> Option<StrokeCover> {
        let &first = self.points.first()?;
        let reach = self.radius.max(0.0) + 0.5;
        let (lo, hi) = self.points.iter().fold((first, first), |(lo, hi), &p| {
            (lo.min(p - offset), hi.max(p - offset))
        });
        let x0 = (lo.x - reach).floor().max(0.0) as u32;
        let y0 = (lo.y - reach).floor().max(0.0) as u32;
        let x1 = ((hi.x + reach).ceil().max(0.0) as u32).min(width);
        let y1 = ((hi.y + reach).ceil().max(0.0) as u32).min(height);
        if x0 >= x1 || y0 >= y1 {
            return None;
        }
        let span = (x1 - x0) as usize;
        let mut cover = vec![0.0f32; span * (y1 - y0) as usize];
        // Each segment (a lone point is one of no length) covers the pixels it reaches; the
        // stroke's cover is the most any segment gives.
        let segments = self
            .points
            .windows(2)
            .map(|w| (w[0], w[1]))
            .chain((self.points.len() == 1).then_some((first, first)));
        for (a, b) in segments {
            let (a, b) = (a - offset, b - offset);
            let (lo, hi) = (a.min(b) - reach, a.max(b) + reach);
            let sx0 = (lo.x.floor().max(x0 as f32) as u32).max(x0);
            let sy0 = (lo.y.floor().max(y0 as f32) as u32).max(y0);
            let sx1 = (hi.x.ceil().max(0.0) as u32).min(x1);
            let sy1 = (hi.y.ceil().max(0.0) as u32).min(y1);
            for y in sy0..sy1 {
                for x in sx0..sx1 {
                    let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    let reached = (reach - distance_to_segment(centre, a, b)).clamp(0.0, 1.0);
                    let at = (y - y0) as usize * span + (x - x0) as usize;
                    cover[at] = cover[at].max(reached);
                }
            }
        }
        Some(StrokeCover {
            corner: (x0, y0),
            size: (x1 - x0, y1 - y0),
            values: cover,
        })
    }

    /// The stroke's colour laid over `image`'s pixels by its cover (`image`'s pixel
    /// centres, the picture's less `offset`).
    fn paint(&self, image: &mut RgbaImage, offset: Vec2) {
        let Some(cover) = self.cover(image.dimensions(), offset) else {
            return;
        };
        let strength = self.colour[3] as f32 / 255.0;
        for (x, y, amount) in cover.pixels() {
            let amount = amount * strength;
            if amount <= 0.0 {
                continue;
            }
            let pixel = image.get_pixel_mut(x, y);
            for (channel, &brush) in pixel.0.iter_mut().zip(&self.colour).take(3) {
                let mixed = *channel as f32 + (brush as f32 - *channel as f32) * amount;
                *channel = mixed.round() as u8;
            }
        }
    }
}

impl StrokeCover {
    /// Each pixel of the rectangle and its cover.
    pub fn pixels(&self) -> impl Iterator<Item = (u32, u32, f32)> + '_ {
        let (width, (x0, y0)) = (self.size.0, self.corner);
        self.values
            .iter()
            .enumerate()
            .map(move |(i, &v)| (x0 + i as u32 % width, y0 + i as u32 / width, v))
    }
}

/// How far `p` is from the segment `a`–`b`.
fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let along = ab.length_squared();
    let t = if along > 0.0 {
        ((p - a).dot(ab) / along).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// A stroke's points as a file holds them: `(x, y)` pairs.
mod points {
    use bevy::math::Vec2;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(points: &[Vec2], serializer: S) -> Result<S::Ok, S::Error> {
        let pairs: Vec<(f32, f32)> = points.iter().map(|p| (p.x, p.y)).collect();
        pairs.serialize(serializer)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<Vec2>, D::Error> {
        let pairs = Vec::<(f32, f32)>::deserialize(deserializer)?;
        Ok(pairs.into_iter().map(|(x, y)| Vec2::new(x, y)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    fn grey() -> RgbaImage {
        RgbaImage::from_pixel(40, 30, Rgba([100, 100, 100, 255]))
    }

    #[test]
    fn a_stroke_covers_its_path_to_its_radius_and_nothing_past_it() {
        let mut image = grey();
        let paint = TexturePaint(vec![BrushStroke {
            radius: 3.0,
            colour: [250, 0, 0, 255],
            points: vec![Vec2::new(15.0, 20.5), Vec2::new(35.0, 20.5)],
        }]);
        // The crop starts at (5, 5) in the picture: the stroke runs along its row 15.
        paint.paint(&mut image, (5, 5));
        assert_eq!(image.get_pixel(10, 15).0, [250, 0, 0, 255], "on the path");
        assert_eq!(
            image.get_pixel(20, 13).0,
            [250, 0, 0, 255],
            "within the radius"
        );
        assert_eq!(image.get_pixel(20, 11).0, [100, 100, 100, 255], "past it");
        assert_eq!(
            image.get_pixel(2, 15).0,
            [100, 100, 100, 255],
            "before its start"
        );
        // The edge is smoothed: a pixel centre 3 px off the path is half painted.
        assert_eq!(image.get_pixel(20, 12).0, [175, 50, 50, 255]);
    }

    #[test]
    fn a_half_clear_stroke_covers_once_where_it_crosses_itself_and_later_strokes_go_over() {
        let mut image = grey();
        let colour = [200, 200, 0, 128];
        let crossing = BrushStroke {
            radius: 2.0,
            colour,
            points: vec![
                Vec2::new(5.0, 5.0),
                Vec2::new(25.0, 25.0),
                Vec2::new(25.0, 5.0),
                Vec2::new(5.0, 25.0),
            ],
        };
        TexturePaint(vec![crossing.clone()]).paint(&mut image, (0, 0));
        // Where it crosses itself (15, 15) it is as painted as anywhere on it.
        assert_eq!(image.get_pixel(15, 15), image.get_pixel(10, 10));
        assert_eq!(image.get_pixel(15, 15).0, [150, 150, 50, 255]);
        let over = BrushStroke {
            radius: 1.0,
            colour: [0, 0, 255, 255],
            points: vec![Vec2::new(10.5, 10.5)],
        };
        let mut both = grey();
        TexturePaint(vec![crossing, over]).paint(&mut both, (0, 0));
        assert_eq!(both.get_pixel(10, 10).0, [0, 0, 255, 255]);
        // A stroke off the crop paints nothing, and the file form keeps every field.
        let off = TexturePaint(vec![BrushStroke {
            radius: 4.0,
            colour,
            points: vec![Vec2::new(-50.0, -50.0)],
        }]);
        let mut untouched = grey();
        off.paint(&mut untouched, (0, 0));
        assert_eq!(untouched, grey());
        let text = ron::to_string(&off).unwrap();
        assert_eq!(ron::from_str::<TexturePaint>(&text).unwrap(), off);
    }
}
