//! A small anti-aliased vector painter for the generated pictures: shapes are 2D signed
//! distance fields, filled with a paint and composited "over" the canvas, with coverage from
//! the distance at each pixel centre.

use bevy::math::{Mat2, Vec2};
use image::{GrayImage, Luma, Rgba, RgbaImage};

/// Straight (not premultiplied) RGBA in 0..1, sRGB-encoded.
pub type Colour = [f32; 4];

pub const fn rgb(r: u8, g: u8, b: u8) -> Colour {
    [r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0, 1.0]
}

/// A 2D shape given by its signed distance (pixels, negative inside).
#[derive(Clone, Debug)]
pub enum Shape {
    /// A capsule from `a` to `b` whose radius goes from `ra` to `rb`.
    Capsule { a: Vec2, b: Vec2, ra: f32, rb: f32 },
    /// An ellipse with `radii`, rotated by `angle` (radians).
    Ellipse {
        center: Vec2,
        radii: Vec2,
        angle: f32,
    },
    /// A rectangle with rounded corners.
    RoundRect {
        center: Vec2,
        half: Vec2,
        radius: f32,
    },
    /// A convex or concave polygon (even-odd inside test).
    Polygon(Vec<Vec2>),
    /// The band `|d| ≤ width / 2` around another shape's outline.
    Outline(Box<Shape>, f32),
    /// Points inside every shape.
    Intersection(Vec<Shape>),
    /// Points inside any shape.
    Union(Vec<Shape>),
}

impl Shape {
    pub fn distance(&self, p: Vec2) -> f32 {
        match self {
            Shape::Capsule { a, b, ra, rb } => {
                let ab = *b - *a;
                let t = ((p - *a).dot(ab) / ab.length_squared().max(1e-9)).clamp(0.0, 1.0);
                (p - (*a + ab * t)).length() - (ra + (rb - ra) * t)
            }
            Shape::Ellipse {
                center,
                radii,
                angle,
            } => {
                let q = Mat2::from_angle(-angle) * (p - *center);
                let k0 = (q / *radii).length();
                let k1 = (q / (*radii * *radii)).length();
                if k1 == 0.0 {
                    -radii.min_element()
                } else {
                    k0 * (k0 - 1.0) / k1
                }
            }
            Shape::RoundRect {
                center,
                half,
                radius,
            } => {
                let q = (p - *center).abs() - *half + Vec2::splat(*radius);
                q.max(Vec2::ZERO).length() + q.x.max(q.y).min(0.0) - radius
            }
            Shape::Polygon(points) => polygon_distance(points, p),
            Shape::Outline(shape, width) => shape.distance(p).abs() - width * 0.5,
            Shape::Intersection(shapes) => shapes
                .iter()
                .map(|s| s.distance(p))
                .fold(f32::NEG_INFINITY, f32::max),
            Shape::Union(shapes) => shapes
                .iter()
                .map(|s| s.distance(p))
                .fold(f32::INFINITY, f32::min),
        }
    }

    /// The same shape scaled by `scale` about the origin, then moved by `offset`.
    pub fn placed(&self, scale: f32, offset: Vec2) -> Shape {
        let at = |p: &Vec2| *p * scale + offset;
        match self {
            Shape::Capsule { a, b, ra, rb } => Shape::Capsule {
                a: at(a),
                b: at(b),
                ra: ra * scale,
                rb: rb * scale,
            },
            Shape::Ellipse {
                center,
                radii,
                angle,
            } => Shape::Ellipse {
                center: at(center),
                radii: *radii * scale,
                angle: *angle,
            },
            Shape::RoundRect {
                center,
                half,
                radius,
            } => Shape::RoundRect {
                center: at(center),
                half: *half * scale,
                radius: radius * scale,
            },
            Shape::Polygon(points) => Shape::Polygon(points.iter().map(at).collect()),
            Shape::Outline(shape, width) => {
                Shape::Outline(Box::new(shape.placed(scale, offset)), width * scale)
            }
            Shape::Intersection(shapes) => {
                Shape::Intersection(shapes.iter().map(|s| s.placed(scale, offset)).collect())
            }
            Shape::Union(shapes) => {
                Shape::Union(shapes.iter().map(|s| s.placed(scale, offset)).collect())
            }
        }
    }
}

fn polygon_distance(points: &[Vec2], p: Vec2) -> f32 {
    let mut nearest = f32::INFINITY;
    let mut inside = false;
    for (i, &a) in points.iter().enumerate() {
        let b = points[(i + 1) % points.len()];
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(1e-9)).clamp(0.0, 1.0);
        nearest = nearest.min((p - (a + ab * t)).length());
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * ab.x {
            inside = !inside;
        }
    }
    if inside { -nearest } else { nearest }
}

/// How a shape is coloured at each point.
#[derive(Clone, Debug)]
pub enum Paint {
    Solid(Colour),
    /// Bands of `a` and `b`, each `width` wide, across the direction `across`.
    Stripes {
        a: Colour,
        b: Colour,
        width: f32,
        across: Vec2,
    },
    /// A linear blend from `from` at `start` to `to` at `end`.
    Gradient {
        from: Colour,
        to: Colour,
        start: Vec2,
        end: Vec2,
    },
}

impl Paint {
    fn colour(&self, p: Vec2) -> Colour {
        match self {
            Paint::Solid(c) => *c,
            Paint::Stripes {
                a,
                b,
                width,
                across,
            } => {
                // `g` is 0 at the middle of an `a` band and ±1 at the middle of a `b` band;
                // the signed distance (pixels) to the nearest band edge gives coverage.
                let s = p.dot(across.normalize()) / width;
                let g = (s + 0.5).rem_euclid(2.0) - 1.0;
                let inside_a = ((0.5 - g.abs()) * width + 0.5).clamp(0.0, 1.0);
                mix(*b, *a, inside_a)
            }
            Paint::Gradient {
                from,
                to,
                start,
                end,
            } => {
                let d = *end - *start;
                let t = ((p - *start).dot(d) / d.length_squared()).clamp(0.0, 1.0);
                mix(*from, *to, t)
            }
        }
    }

    /// The same paint for a shape placed by [`Shape::placed`].
    pub fn placed(&self, scale: f32, offset: Vec2) -> Paint {
        match self {
            Paint::Solid(c) => Paint::Solid(*c),
            Paint::Stripes {
                a,
                b,
                width,
                across,
            } => Paint::Stripes {
                a: *a,
                b: *b,
                width: width * scale,
                across: *across,
            },
            Paint::Gradient {
                from,
                to,
                start,
                end,
            } => Paint::Gradient {
                from: *from,
                to: *to,
                start: *start * scale + offset,
                end: *end * scale + offset,
            },
        }
    }
}

fn mix(a: Colour, b: Colour, t: f32) -> Colour {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

/// One shape and its paint: the unit a picture is drawn from.
#[derive(Clone, Debug)]
pub struct Layer {
    pub shape: Shape,
    pub paint: Paint,
}

impl Layer {
    pub fn new(shape: Shape, paint: Paint) -> Self {
        Layer { shape, paint }
    }

    pub fn placed(&self, scale: f32, offset: Vec2) -> Layer {
        Layer {
            shape: self.shape.placed(scale, offset),
            paint: self.paint.placed(scale, offset),
        }
    }
}

/// An RGBA picture being painted.
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pixels: Vec<Colour>,
}

impl Canvas {
    /// A fully transparent canvas.
    pub fn transparent(width: u32, height: u32) -> Self {
        Canvas {
            width,
            height,
            pixels: vec![[0.0; 4]; (width * height) as usize],
        }
    }

    /// Composites each layer over the canvas, in order.
    pub fn draw(&mut self, layers: &[Layer]) {
        for layer in layers {
            self.draw_layer(layer);
        }
    }

    fn draw_layer(&mut self, layer: &Layer) {
        for y in 0..self.height {
            for x in 0..self.width {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let coverage = (0.5 - layer.shape.distance(p)).clamp(0.0, 1.0);
                if coverage > 0.0 {
                    let mut src = layer.paint.colour(p);
                    src[3] *= coverage;
                    let dst = &mut self.pixels[(y * self.width + x) as usize];
                    *dst = over(src, *dst);
                }
            }
        }
    }

    pub fn to_rgba(&self) -> RgbaImage {
        RgbaImage::from_fn(self.width, self.height, |x, y| {
            Rgba(self.pixels[(y * self.width + x) as usize].map(to_byte))
        })
    }

    /// The canvas's alpha as an 8-bit mask (255 inside).
    pub fn alpha_mask(&self) -> GrayImage {
        GrayImage::from_fn(self.width, self.height, |x, y| {
            Luma([to_byte(self.pixels[(y * self.width + x) as usize][3])])
        })
    }

    /// This canvas composited over an opaque `background`.
    pub fn over_background(&self, background: &Canvas) -> Canvas {
        Canvas {
            width: self.width,
            height: self.height,
            pixels: self
                .pixels
                .iter()
                .zip(&background.pixels)
                .map(|(&src, &dst)| over(src, dst))
                .collect(),
        }
    }
}

/// Porter-Duff "over" on straight alpha.
fn over(src: Colour, dst: Colour) -> Colour {
    let alpha = src[3] + dst[3] * (1.0 - src[3]);
    if alpha <= 0.0 {
        return [0.0; 4];
    }
    let channel = |i: usize| (src[i] * src[3] + dst[i] * dst[3] * (1.0 - src[3])) / alpha;
    [channel(0), channel(1), channel(2), alpha]
}

fn to_byte(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

impl Canvas {
    /// An opaque canvas whose pixel at `(x, y)` is `colour(x, y)`.
    pub fn from_fn(width: u32, height: u32, colour: impl Fn(u32, u32) -> Colour) -> Self {
        let mut pixels = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                pixels.push(colour(x, y));
            }
        }
        Canvas {
            width,
            height,
            pixels,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filled_disc_is_opaque_inside_transparent_outside_and_smooth_at_the_edge() {
        let mut canvas = Canvas::transparent(40, 40);
        canvas.draw(&[Layer::new(
            Shape::Ellipse {
                center: Vec2::new(20.0, 20.0),
                radii: Vec2::splat(10.0),
                angle: 0.0,
            },
            Paint::Solid(rgb(255, 0, 0)),
        )]);
        let mask = canvas.alpha_mask();
        assert_eq!(mask.get_pixel(20, 20).0[0], 255);
        assert_eq!(mask.get_pixel(2, 2).0[0], 0);
        let partial = mask.pixels().filter(|p| p.0[0] > 0 && p.0[0] < 255).count();
        assert!(
            partial > 20,
            "the edge is anti-aliased ({partial} partial pixels)"
        );
        // Coverage adds up to the disc's area.
        let area: f32 = mask.pixels().map(|p| p.0[0] as f32 / 255.0).sum();
        let expected = std::f32::consts::PI * 100.0;
        assert!(
            (area - expected).abs() / expected < 0.01,
            "{area} vs {expected}"
        );
    }

    #[test]
    fn stripes_alternate_at_their_width() {
        let paint = Paint::Stripes {
            a: rgb(255, 255, 255),
            b: rgb(0, 0, 0),
            width: 10.0,
            across: Vec2::Y,
        };
        assert_eq!(paint.colour(Vec2::new(3.0, 5.0))[0], 1.0);
        assert_eq!(paint.colour(Vec2::new(3.0, 15.0))[0], 0.0);
        assert_eq!(paint.colour(Vec2::new(3.0, 25.0))[0], 1.0);
        let edge = paint.colour(Vec2::new(3.0, 10.0))[0];
        assert!(edge > 0.2 && edge < 0.8, "band edges blend: {edge}");
    }
}
