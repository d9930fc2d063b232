//! A picture of a fit for a person to judge: the picture faded, folded triangles shaded
//! orange, the contour loop in yellow, the fitted silhouette in blue, the correspondences as
//! red dots, the fitted skeleton in green and any annotated joints as magenta rings.

use super::annotation::BodyPoints;
use super::fitted::FittedCharacter;
use super::geometry::Folds;
use super::raster::triangle_coverage;
use bevy::math::{Vec2, Vec3};
use image::{Rgba, RgbaImage};

const YELLOW: [u8; 3] = [250, 200, 0];
const BLUE: [u8; 3] = [30, 90, 255];
const RED: [u8; 3] = [230, 20, 20];
const GREEN: [u8; 3] = [0, 170, 60];
const MAGENTA: [u8; 3] = [220, 0, 220];
const ORANGE: [u8; 3] = [255, 120, 0];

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
    let model = &fitted.model;
    let project = |positions: &[Vec3]| -> Vec<Vec2> {
        positions
            .iter()
            .map(|&p| fitted.view.project_xy(p))
            .collect()
    };
    let after = project(&model.mesh.positions);
    let triangles = &model.mesh.triangles;
    let folded = Folds::between(&project(&fitted.posed.mesh.positions), &after, triangles).folded;
    let folded: Vec<[Vec2; 3]> = folded
        .iter()
        .map(|&t| triangles[t].map(|v| after[v as usize]))
        .collect();
    let shade = triangle_coverage(picture.width(), picture.height(), &folded);
    let mut pen = Pen {
        canvas: &mut canvas,
    };
    for y in 0..picture.height() as i64 {
        for x in 0..picture.width() as i64 {
            pen.blend(x, y, ORANGE, 0.7 * shade.get(x, y));
        }
    }
    pen.polyline(&fitted.contour.points, 1.5, YELLOW);
    let outline: Vec<Vec2> = fitted
        .silhouette
        .vertices
        .iter()
        .map(|&v| after[v as usize])
        .collect();
    pen.polyline(&outline, 1.0, BLUE);
    if let Some(skeleton) = &model.skeleton {
        let joints: Vec<Vec2> = skeleton
            .rest_positions()
            .iter()
            .map(|&p| fitted.view.project_xy(p))
            .collect();
        for (j, joint) in skeleton.joints.iter().enumerate() {
            if let Some(parent) = joint.parent {
                pen.line(joints[parent], joints[j], 1.2, GREEN);
            }
        }
        for &p in &joints {
            pen.disc(p, 2.0, GREEN);
        }
    }
    for &(_, p) in &fitted.pinned {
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
