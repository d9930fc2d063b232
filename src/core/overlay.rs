//! A picture of a fit for a person to judge: the picture faded, folded triangles shaded
//! orange, the contour loop in yellow, the fitted silhouette in blue, the correspondences as
//! red dots, the fitted skeleton in green and any annotated joints as magenta rings.

use super::annotation::BodyPoints;
use super::fitted::FittedCharacter;
use super::geometry::Folds;
use super::raster::triangle_coverage;
use bevy::math::Vec2;
use image::{Rgba, RgbaImage};

/// The overlay's colours, also the editor's.
pub const YELLOW: [u8; 3] = [250, 200, 0];
pub const BLUE: [u8; 3] = [30, 90, 255];
pub const RED: [u8; 3] = [230, 20, 20];
pub const GREEN: [u8; 3] = [0, 170, 60];
pub const MAGENTA: [u8; 3] = [220, 0, 220];
pub const ORANGE: [u8; 3] = [255, 120, 0];

/// What the overlay draws of a fit, in picture pixels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OverlayShapes {
    /// The contour loop C.
    pub contour: Vec<Vec2>,
    /// The fitted silhouette loop: the silhouette vertices where the fit put them.
    pub silhouette: Vec<Vec2>,
    /// The fitted skeleton's joints, and its bones as pairs of indices into them.
    pub joints: Vec<Vec2>,
    pub bones: Vec<(usize, usize)>,
    /// The correspondences' picture ends, as [`FittedCharacter::pinned`].
    pub pins: Vec<Vec2>,
    /// The front-facing triangles the fit left folded.
    pub folded: Vec<[Vec2; 3]>,
    /// Each part drawn in front (§3): its contour loop, and its silhouette loop where the
    /// fit put it, drawn as the character's are.
    pub parts: Vec<(Vec<Vec2>, Vec<Vec2>)>,
}

impl OverlayShapes {
    pub fn of(fitted: &FittedCharacter) -> OverlayShapes {
        let model = &fitted.model;
        let view = fitted.view;
        let after = view.project_all_xy(&model.mesh.positions);
        let triangles = &model.mesh.triangles;
        let before = view.project_all_xy(&fitted.posed.mesh.positions);
        let folded = Folds::between(&before, &after, triangles)
            .folded
            .iter()
            .map(|&t| triangles[t].map(|v| after[v as usize]))
            .collect();
        let (joints, bones) = match &model.skeleton {
            Some(skeleton) => (
                view.project_all_xy(&skeleton.rest_positions()),
                skeleton
                    .joints
                    .iter()
                    .enumerate()
                    .filter_map(|(j, joint)| Some((joint.parent?, j)))
                    .collect(),
            ),
            None => (Vec::new(), Vec::new()),
        };
        let fitted_loop = |vertices: &[u32]| vertices.iter().map(|&v| after[v as usize]).collect();
        OverlayShapes {
            contour: fitted.contour.points.clone(),
            silhouette: fitted_loop(&fitted.silhouette.vertices),
            parts: fitted
                .parts
                .iter()
                .map(|part| {
                    let silhouette = fitted_loop(&part.silhouette.vertices);
                    (part.contour.points.clone(), silhouette)
                })
                .collect(),
            joints,
            bones,
            pins: fitted.pinned.iter().map(|&(_, p)| p).collect(),
            folded,
        }
    }

    /// Each contour loop and its fitted silhouette: the character's, then each part's.
    pub fn loops(&self) -> impl Iterator<Item = (&[Vec2], &[Vec2])> {
        let part_loops = self.parts.iter().map(|(c, s)| (c.as_slice(), s.as_slice()));
        std::iter::once((self.contour.as_slice(), self.silhouette.as_slice())).chain(part_loops)
    }
}

/// Draws the overlay on a faded copy of `picture`.
pub fn draw_overlay(
    picture: &RgbaImage,
    fitted: &FittedCharacter,
    annotated: Option<&BodyPoints>,
) -> RgbaImage {
    let mut canvas = RgbaImage::from_fn(picture.width(), picture.height(), |x, y| {
        let p = picture.get_pixel(x, y).0;
        // Faded toward white, so the lines read over any picture.
        let fade = |c: u8| (255.0 - (255.0 - c as f32) * 0.45 * p[3] as f32 / 255.0) as u8;
        Rgba([fade(p[0]), fade(p[1]), fade(p[2]), 255])
    });
    let shapes = OverlayShapes::of(fitted);
    let shade = triangle_coverage(picture.width(), picture.height(), &shapes.folded);
    let mut pen = Pen {
        canvas: &mut canvas,
    };
    for y in 0..picture.height() as i64 {
        for x in 0..picture.width() as i64 {
            pen.blend(x, y, ORANGE, 0.7 * shade.get(x, y));
        }
    }
    for (contour, silhouette) in shapes.loops() {
        pen.polyline(contour, 1.5, YELLOW);
        pen.polyline(silhouette, 1.0, BLUE);
    }
    for &(parent, child) in &shapes.bones {
        pen.line(shapes.joints[parent], shapes.joints[child], 1.2, GREEN);
    }
    for &p in &shapes.joints {
        pen.disc(p, 2.0, GREEN);
    }
    for &p in &shapes.pins {
        pen.disc(p, 3.0, RED);
    }
    for &p in annotated.into_iter().flat_map(|a| a.values()) {
        pen.ring(p, 4.5, MAGENTA);
    }
    canvas
}

/// Anti-aliased round strokes on an image, by coverage of a disc per pixel.
struct Pen<'a> {
    canvas: &'a mut RgbaImage,
}

impl Pen<'_> {
    fn blend(&mut self, x: i64, y: i64, colour: [u8; 3], amount: f32) {
        if x < 0 || y < 0 || x >= self.canvas.width() as i64 || y >= self.canvas.height() as i64 {
            return;
        }
        let pixel = self.canvas.get_pixel_mut(x as u32, y as u32);
        let a = amount.clamp(0.0, 1.0);
        for (c, &target) in pixel.0.iter_mut().zip(&colour) {
            *c = (*c as f32 * (1.0 - a) + target as f32 * a).round() as u8;
        }
    }

    /// Paints every pixel within `radius` of the segment a–b, fading over the last pixel.
    fn line(&mut self, a: Vec2, b: Vec2, radius: f32, colour: [u8; 3]) {
        let lo = a.min(b) - Vec2::splat(radius + 1.0);
        let hi = a.max(b) + Vec2::splat(radius + 1.0);
        let ab = b - a;
        let length2 = ab.length_squared().max(1e-12);
        for y in lo.y.floor() as i64..=hi.y.ceil() as i64 {
            for x in lo.x.floor() as i64..=hi.x.ceil() as i64 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let t = ((p - a).dot(ab) / length2).clamp(0.0, 1.0);
                let d = p.distance(a + ab * t);
                self.blend(x, y, colour, radius + 0.5 - d);
            }
        }
    }

    fn polyline(&mut self, points: &[Vec2], radius: f32, colour: [u8; 3]) {
        for (i, &p) in points.iter().enumerate() {
            self.line(p, points[(i + 1) % points.len()], radius, colour);
        }
    }

    fn disc(&mut self, centre: Vec2, radius: f32, colour: [u8; 3]) {
        self.line(centre, centre, radius, colour);
    }

    fn ring(&mut self, centre: Vec2, radius: f32, colour: [u8; 3]) {
        let steps = 24;
        let points: Vec<Vec2> = (0..steps)
            .map(|k| {
                centre + Vec2::from_angle(k as f32 / steps as f32 * std::f32::consts::TAU) * radius
            })
            .collect();
        self.polyline(&points, 0.8, colour);
    }
}
