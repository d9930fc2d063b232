//! The room a composed picture shows, laid out in 3D: the picture split at its ground line
//! into the floor, lying on the ground plane, and the wall standing behind the models, both
//! seen through a pinhole camera whose image is the picture.
//!
//! The fit is orthographic (its view maps the plane z = 0 onto the picture), but a floor
//! lying flat can only be seen as drawn by a camera that looks down on it from a height: an
//! orthographic camera looking along −Z sees the ground plane edge-on. So the composed scene
//! has a perspective camera, placed so that it sees the plane z = 0 at the fit's scale: at
//! `focal / scale` metres in front of it, where one metre spans `scale` pixels. The models,
//! thin against that distance, are seen within a few pixels of where the fit put them (on that
//! plane exactly, where the camera is level). The camera's eye is at the height of the horizon the floor is drawn
//! to ([`super::horizon`]; the picture's middle where its lines do not tell): level where that
//! is the middle (vertical lines stay vertical, as they are drawn), looking down where it is
//! higher and up where it is lower, and always above the floor's far edge and the models'
//! feet.
//!
//! The floor and the wall are textured by projecting the picture from that camera: each
//! vertex's texture coordinate is where it is seen in the picture. They are grids fine in the
//! picture's rows, so that the texture, interpolated across each small triangle, stays within
//! a fraction of a pixel of the projection.

use super::compose::SceneLayout;
use super::mask::CoverageMask;
use bevy::math::{Quat, Vec2, Vec3};
use image::{Rgba, RgbaImage};

/// The matching camera's vertical field of view (radians), which a picture does not tell (a
/// floor drawn to one vanishing point fixes the horizon, not the lens). Narrower sees the
/// models closer to their orthographic fit, as the parallax of their thickness shrinks with
/// the distance; wider makes the room the picture shows shallower. In the room scene at 30°
/// the books' front face, half a metre nearer than their outline, is seen within a few
/// pixels of the drawn books and the wall stands 7 m behind them; at 40° the wall is 5 m
/// behind, but the books overhang their drawing by 20 pixels.
pub const FIELD_OF_VIEW: f32 = 30.0 * std::f32::consts::PI / 180.0;

/// How far above the floor's far edge and the models' feet the horizon must be, as a share of
/// the picture's height, for the floor between them to be seen at a usable slant.
const HORIZON_CLEARANCE: f32 = 0.05;

/// The floor's grid: a row of vertices every this many picture rows (the projective texture
/// is exact at the vertices and nearly so between them), and this many columns.
const FLOOR_ROW_STEP: f32 = 4.0;
const SURFACE_COLUMNS: u32 = 8;

/// The wall's grid rows, as picture rows (a level camera sees the wall squarely, and any grid
/// is exact; a camera looking down sees it slanted).
const WALL_ROW_STEP: f32 = 16.0;

/// How far below the floor the plain ground lies, and behind the wall the plain wall, as a
/// share of the picture's height at the wall: enough for the depth buffer to tell them
/// apart, too little to see.
const PLAIN_DROP: f32 = 0.002;

/// How much wider than the picture's wall the plain wall and ground around it are, and how
/// far the ground reaches past the camera (both as shares of the picture's wall's width);
/// how much taller than the picture's wall the plain one is.
const PLAIN_WIDTH: f32 = 2.0;
const GROUND_BEHIND_CAMERA: f32 = 0.5;
const PLAIN_WALL_HEIGHT: f32 = 1.5;

/// The band of rows, above and below a candidate ground line, whose colours are compared, as
/// a share of the picture's height.
const GROUND_LINE_BAND: f32 = 0.025;

/// The least difference between the mean colours above and below a ground line (0–255, the
/// largest channel's) for it to count as one: a floor drawn unlike its wall.
const GROUND_LINE_STEP: f32 = 24.0;

/// A pinhole camera whose image is the picture: it looks down −Z, pitched down by `pitch`
/// radians, with a focal length of `focal` pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PictureCamera {
    pub eye: Vec3,
    pub pitch: f32,
    pub focal: f32,
    /// The picture's size in pixels: the camera's image.
    pub picture_size: (u32, u32),
}

impl PictureCamera {
    /// The camera that sees `layout`'s plane z = 0 at the fit's scale, through the picture's
    /// centre, with the horizon at `horizon_row` (pixels): level where that is the picture's
    /// middle, looking down where it is higher, up where it is lower.
    fn over(layout: &SceneLayout, horizon_row: f32) -> Self {
        let height = layout.picture_size.1 as f32;
        let focal = height / 2.0 / (FIELD_OF_VIEW / 2.0).tan();
        let pitch = ((height / 2.0 - horizon_row) / focal).atan();
        let distance = focal / layout.view.scale;
        let eye = layout.centre() + Vec3::new(0.0, pitch.sin(), pitch.cos()) * distance;
        PictureCamera {
            eye,
            pitch,
            focal,
            picture_size: layout.picture_size,
        }
    }

    /// The camera's turn: from looking down −Z, pitched down.
    pub fn rotation(&self) -> Quat {
        Quat::from_rotation_x(-self.pitch)
    }

    /// The vertical field of view (radians).
    pub fn vertical_fov(&self) -> f32 {
        2.0 * (self.picture_size.1 as f32 / 2.0 / self.focal).atan()
    }

    /// The picture's centre (pixels).
    fn principal_point(&self) -> Vec2 {
        Vec2::new(self.picture_size.0 as f32, self.picture_size.1 as f32) / 2.0
    }

    /// Where `point` is seen in the picture (pixels), if it is in front of the camera.
    pub fn project(&self, point: Vec3) -> Option<Vec2> {
        let seen = self.rotation().inverse() * (point - self.eye);
        (seen.z < 0.0)
            .then(|| self.principal_point() + Vec2::new(seen.x, -seen.y) * (self.focal / -seen.z))
    }

    /// The direction of the ray through picture point `pixel` (not of unit length).
    pub fn ray(&self, pixel: Vec2) -> Vec3 {
        let off = pixel - self.principal_point();
        self.rotation() * Vec3::new(off.x, -off.y, -self.focal)
    }

    /// Where the ray through `pixel` meets the level plane at `height`, if it goes down to it.
    fn on_level(&self, pixel: Vec2, height: f32) -> Option<Vec3> {
        let ray = self.ray(pixel);
        let t = (height - self.eye.y) / ray.y;
        (ray.y < 0.0 && t > 0.0).then(|| self.eye + ray * t)
    }

    /// Where the ray through `pixel` meets the upright plane at `depth` (z).
    fn on_upright(&self, pixel: Vec2, depth: f32) -> Vec3 {
        let ray = self.ray(pixel);
        self.eye + ray * ((depth - self.eye.z) / ray.z)
    }
}

/// A surface textured by projecting the picture from the matching camera.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProjectedSurface {
    pub positions: Vec<Vec3>,
    /// Each vertex's place in the picture, as a share of its size.
    pub uvs: Vec<Vec2>,
    /// Counter-clockwise seen from the camera.
    pub triangles: Vec<[u32; 3]>,
    pub normal: Vec3,
}

/// The room of a composed picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Room {
    pub camera: PictureCamera,
    /// The floor's height (y, metres): the models' lowest point's.
    pub floor_height: f32,
    /// The wall's depth (z, metres): behind every model.
    pub wall_depth: f32,
    /// The picture row where the floor meets the wall: the ground line drawn, unless the
    /// wall had to stand further back to be behind the models.
    pub seam_row: f32,
}

impl Room {
    /// The room of `layout`'s picture, whose floor meets its wall at `ground_line` (a
    /// picture row; at the models' feet where the picture shows no line) and is drawn to a
    /// horizon at row `horizon` (the picture's middle where it is not known).
    pub fn new(layout: &SceneLayout, ground_line: Option<f32>, horizon: Option<f32>) -> Self {
        let height = layout.picture_size.1 as f32;
        // Models drawn down to (or past) the picture's foot stand on its last row.
        let feet_row = layout.ground_row().clamp(0.0, height);
        let ground_line = ground_line.unwrap_or(feet_row).min(feet_row);
        let horizon = horizon
            .unwrap_or(height / 2.0)
            .min(ground_line - HORIZON_CLEARANCE * height);
        let camera = PictureCamera::over(layout, horizon);
        let floor_height = layout.ground_height;
        let middle = layout.picture_size.0 as f32 / 2.0;
        let drawn_depth = camera
            .on_level(Vec2::new(middle, ground_line), floor_height)
            .map_or(layout.backdrop_depth, |p| p.z);
        let wall_depth = drawn_depth.min(layout.backdrop_depth);
        let seam = Vec3::new(camera.eye.x, floor_height, wall_depth);
        let seam_row = camera
            .project(seam)
            .map_or(ground_line, |p| p.y)
            .clamp(0.0, height);
        Room {
            camera,
            floor_height,
            wall_depth,
            seam_row,
        }
    }

    /// The floor: the picture below the seam, lying on the ground plane (nothing, where the
    /// seam is the picture's foot).
    pub fn floor(&self) -> ProjectedSurface {
        let height = self.camera.picture_size.1 as f32;
        if self.seam_row >= height {
            return ProjectedSurface {
                normal: Vec3::Y,
                ..ProjectedSurface::default()
            };
        }
        let rows = ((height - self.seam_row) / FLOOR_ROW_STEP).ceil().max(1.0) as u32;
        self.grid(self.seam_row, height, rows, Vec3::Y, |pixel| {
            self.camera
                .on_level(pixel, self.floor_height)
                .expect("the horizon is above the seam")
        })
    }

    /// The wall: the picture above the seam, standing upright at the wall's depth.
    pub fn wall(&self) -> ProjectedSurface {
        let rows = (self.seam_row / WALL_ROW_STEP).ceil().max(1.0) as u32;
        self.grid(0.0, self.seam_row, rows, Vec3::Z, |pixel| {
            self.camera.on_upright(pixel, self.wall_depth)
        })
    }

    /// A grid over the picture's rows `top` to `bottom` (all its columns), each vertex where
    /// `place` puts its pixel, textured by its pixel; seen from the camera, facing `normal`.
    fn grid(
        &self,
        top: f32,
        bottom: f32,
        rows: u32,
        normal: Vec3,
        place: impl Fn(Vec2) -> Vec3,
    ) -> ProjectedSurface {
        let (width, height) = self.camera.picture_size;
        let size = Vec2::new(width as f32, height as f32);
        let mut surface = ProjectedSurface {
            normal,
            ..ProjectedSurface::default()
        };
        for row in 0..=rows {
            let y = top + (bottom - top) * row as f32 / rows as f32;
            for column in 0..=SURFACE_COLUMNS {
                let pixel = Vec2::new(size.x * column as f32 / SURFACE_COLUMNS as f32, y);
                surface.positions.push(place(pixel));
                surface.uvs.push(pixel / size);
            }
        }
        let across = SURFACE_COLUMNS + 1;
        for row in 0..rows {
            for column in 0..SURFACE_COLUMNS {
                let (a, b) = (row * across + column, row * across + column + 1);
                let (c, d) = (a + across, b + across);
                // Picture rows go down: (a, c, b) turns counter-clockwise on screen.
                surface.triangles.extend([[a, c, b], [b, c, d]]);
            }
        }
        surface
    }

    /// The matching camera's near and far planes' distances: far enough to see the wall and
    /// the ground behind it, near enough for the floor at the picture's foot.
    pub fn depth_range(&self) -> (f32, f32) {
        let far = 4.0 * (self.camera.eye.z - self.wall_depth);
        (far * 1e-4, far)
    }

    /// The width of the wall (metres).
    fn wall_width(&self) -> f32 {
        let width = self.camera.picture_size.0 as f32;
        let left = self.camera.on_upright(Vec2::ZERO, self.wall_depth);
        let right = self
            .camera
            .on_upright(Vec2::new(width, 0.0), self.wall_depth);
        right.x - left.x
    }

    /// How far behind the surfaces the plain ones around them lie (metres).
    fn plain_drop(&self) -> f32 {
        let (width, height) = self.camera.picture_size;
        PLAIN_DROP * height as f32 * self.wall_width() / width as f32
    }

    /// The plain ground around the floor (centre and size along x and z): a little below
    /// it, wider than the wall, reaching from the wall to behind the camera, so that a
    /// character can walk off the picture's floor and the scene has no edge near it.
    pub fn ground(&self) -> (Vec3, Vec2) {
        let wall_width = self.wall_width();
        let near = self.camera.eye.z + GROUND_BEHIND_CAMERA * wall_width;
        // From under the plain wall, which stands that much behind the picture's.
        let far = self.wall_depth - self.plain_drop();
        let centre = Vec3::new(
            self.camera.eye.x,
            self.floor_height - self.plain_drop(),
            (far + near) / 2.0,
        );
        (centre, Vec2::new(PLAIN_WIDTH * wall_width, near - far))
    }

    /// The plain wall around the picture's (centre and size along x and y): a little behind
    /// it, as wide as the ground and taller than the wall, so that seen from beside the
    /// picture the room goes on.
    pub fn plain_wall(&self) -> (Vec3, Vec2) {
        let top = self.camera.on_upright(Vec2::ZERO, self.wall_depth).y;
        // Down to the plain ground, which lies that much below the floor.
        let bottom = self.floor_height - self.plain_drop();
        let height = PLAIN_WALL_HEIGHT * (top - bottom);
        let centre = Vec3::new(
            self.camera.eye.x,
            bottom + height / 2.0,
            self.wall_depth - self.plain_drop(),
        );
        (centre, Vec2::new(PLAIN_WIDTH * self.wall_width(), height))
    }

    /// The colours of the plain wall and the plain ground: the means of the picture above
    /// and below the seam.
    pub fn plain_colours(&self, picture: &RgbaImage) -> [Rgba<u8>; 2] {
        let seam = (self.seam_row.round().max(0.0) as u32).min(picture.height());
        [0..seam, seam..picture.height()].map(|rows| {
            let [r, g, b] = mean_colour(picture, None, rows)
                .unwrap_or([128.0; 3])
                .map(|c| c.round() as u8);
            Rgba([r, g, b, 255])
        })
    }
}

/// The mean colour of `picture`'s `rows`, leaving out the pixels `holes` cover.
fn mean_colour(
    picture: &RgbaImage,
    holes: Option<&[&CoverageMask]>,
    rows: std::ops::Range<u32>,
) -> Option<[f32; 3]> {
    let (mut sum, mut count) = ([0.0f64; 3], 0u64);
    for y in rows {
        for x in 0..picture.width() {
            let covered = holes.is_some_and(|holes| {
                holes
                    .iter()
                    .any(|h| h.get(i64::from(x), i64::from(y)) > 0.0)
            });
            if covered {
                continue;
            }
            let p = picture.get_pixel(x, y).0;
            for (s, c) in sum.iter_mut().zip(p) {
                *s += f64::from(c);
            }
            count += 1;
        }
    }
    (count > 0).then(|| sum.map(|s| (s / count as f64) as f32))
}

/// The row where the picture's floor meets its wall: of the rows above the models' feet
/// (`feet_row`), the one across which the background's colour (what `holes` do not cover)
/// changes most, if it changes enough to be a line drawn. `None` where the wall runs down to
/// the feet, or the picture shows no floor.
pub fn find_ground_line(
    picture: &RgbaImage,
    holes: &[&CoverageMask],
    feet_row: f32,
) -> Option<f32> {
    let height = picture.height();
    let band = ((GROUND_LINE_BAND * height as f32).round() as u32).max(1);
    let last = (feet_row.floor().max(0.0) as u32).min(height);
    // Each row's mean colour, once.
    let rows: Vec<Option<[f32; 3]>> = (0..height)
        .map(|y| mean_colour(picture, Some(holes), y..y + 1))
        .collect();
    let band_mean = |from: u32, to: u32| {
        let (mut sum, mut count) = ([0.0f32; 3], 0.0f32);
        for colour in rows[from as usize..to as usize].iter().flatten() {
            for (s, c) in sum.iter_mut().zip(colour) {
                *s += c;
            }
            count += 1.0;
        }
        (count > 0.0).then(|| sum.map(|s| s / count))
    };
    (band..last.saturating_sub(band).max(band))
        .filter_map(|row| {
            let above = band_mean(row - band, row)?;
            let below = band_mean(row, row + band)?;
            let step = (0..3)
                .map(|c| (above[c] - below[c]).abs())
                .fold(0.0, f32::max);
            Some((row, step))
        })
        .filter(|&(_, step)| step >= GROUND_LINE_STEP)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(row, _)| row as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::template::TriMesh;
    use crate::core::view::FittingView;

    /// A 400 × 300 picture at 100 pixels a metre, with a model standing on row `feet`.
    fn layout(feet: f32) -> SceneLayout {
        let view = FittingView {
            scale: 100.0,
            origin: Vec2::new(200.0, feet),
        };
        let model = TriMesh {
            positions: vec![
                Vec3::new(-0.3, 0.0, -0.2),
                Vec3::new(0.3, 0.0, 0.2),
                Vec3::new(0.0, 1.2, 0.0),
            ],
            triangles: vec![[0, 1, 2]],
            ..TriMesh::default()
        };
        SceneLayout::new(view, (400, 300), &[&model])
    }

    fn seen_at_its_uv(room: &Room, surface: &ProjectedSurface) {
        let size = Vec2::new(400.0, 300.0);
        for (&p, &uv) in surface.positions.iter().zip(&surface.uvs) {
            let seen = room.camera.project(p).expect("in front of the camera");
            assert!(
                seen.distance(uv * size) < 1e-2,
                "{p} seen at {seen}, not {}",
                uv * size
            );
        }
    }

    #[test]
    fn a_level_camera_sees_the_fitting_plane_as_the_fit_does() {
        let layout = layout(250.0);
        let room = Room::new(&layout, Some(200.0), None);
        assert_eq!(room.camera.pitch, 0.0);
        assert!((room.camera.vertical_fov() - FIELD_OF_VIEW).abs() < 1e-5);
        for pixel in [
            Vec2::new(0.0, 0.0),
            Vec2::new(390.0, 20.0),
            Vec2::new(123.0, 299.0),
        ] {
            let point = layout.point_at(pixel, 0.0);
            let seen = room.camera.project(point).unwrap();
            assert!(seen.distance(pixel) < 1e-2, "{pixel} seen at {seen}");
        }
    }

    #[test]
    fn the_floor_lies_flat_below_the_ground_line_and_the_wall_stands_behind_the_models() {
        let layout = layout(250.0);
        let room = Room::new(&layout, Some(200.0), None);
        assert!((room.seam_row - 200.0).abs() < 1e-2, "{}", room.seam_row);
        assert!(room.wall_depth < layout.backdrop_depth + 1e-4);
        let floor = room.floor();
        assert!(floor.positions.iter().all(|p| (p.y - 0.0).abs() < 1e-4));
        let far = floor
            .positions
            .iter()
            .map(|p| p.z)
            .fold(f32::INFINITY, f32::min);
        assert!((far - room.wall_depth).abs() < 1e-3);
        seen_at_its_uv(&room, &floor);
        let wall = room.wall();
        assert!(
            wall.positions
                .iter()
                .all(|p| (p.z - room.wall_depth).abs() < 1e-4)
        );
        let foot = wall
            .positions
            .iter()
            .map(|p| p.y)
            .fold(f32::INFINITY, f32::min);
        assert!(foot.abs() < 1e-3, "the wall stands on the floor: {foot}");
        seen_at_its_uv(&room, &wall);
        // The plain wall and ground around them take the picture's wall's and floor's colours.
        let (wall_colour, floor_colour) = (Rgba([230, 215, 180, 255]), Rgba([130, 80, 45, 255]));
        let picture = RgbaImage::from_fn(400, 300, |_, y| match y {
            0..200 => wall_colour,
            _ => floor_colour,
        });
        assert_eq!(room.plain_colours(&picture), [wall_colour, floor_colour]);
        let (ground, ground_size) = room.ground();
        assert!(ground.y < 0.0 && ground.y > -0.05);
        assert!(ground_size.y > room.camera.eye.z - room.wall_depth);
        let (plain_wall, _) = room.plain_wall();
        assert!(plain_wall.z < room.wall_depth);
        // The floor's near edge, the picture's foot, is nearer the camera than the models.
        let near = floor
            .positions
            .iter()
            .map(|p| p.z)
            .fold(f32::NEG_INFINITY, f32::max);
        assert!(near > 0.2 && near < room.camera.eye.z);
    }

    #[test]
    fn a_ground_line_under_the_feet_puts_the_wall_behind_the_models_all_the_same() {
        let layout = layout(250.0);
        let room = Room::new(&layout, Some(280.0), None);
        assert_eq!(room.wall_depth, layout.backdrop_depth);
        assert!(room.seam_row < 250.0);
        seen_at_its_uv(&room, &room.floor());
    }

    #[test]
    fn a_high_floor_is_seen_from_a_camera_looking_down() {
        // Feet and ground line above the picture's middle.
        let layout = layout(120.0);
        let room = Room::new(&layout, Some(100.0), None);
        assert!(room.camera.pitch > 0.0);
        let horizon = room
            .camera
            .project(room.camera.eye + Vec3::NEG_Z * 1e4)
            .unwrap();
        assert!(horizon.y < 100.0 - 0.04 * 300.0, "horizon at {}", horizon.y);
        assert!((room.seam_row - 100.0).abs() < 1e-2);
        seen_at_its_uv(&room, &room.floor());
        seen_at_its_uv(&room, &room.wall());
    }

    #[test]
    fn the_ground_line_is_where_the_wall_colour_gives_way_to_the_floor() {
        let picture = RgbaImage::from_fn(200, 150, |_, y| match y {
            0..90 => Rgba([230, 215, 180, 255]),
            _ => Rgba([130, 80, 45, 255]),
        });
        // A character over the line, of the floor's colour, is left out.
        let character = CoverageMask::from_values(
            200,
            150,
            (0..150 * 200)
                .map(|i| {
                    if (i % 200) < 40 && i / 200 > 60 {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect(),
        );
        let line = find_ground_line(&picture, &[&character], 140.0);
        assert_eq!(line, Some(90.0));
        // Above the feet only; a plain picture has none.
        assert_eq!(find_ground_line(&picture, &[], 85.0), None);
        let plain = RgbaImage::from_pixel(200, 150, Rgba([200, 200, 200, 255]));
        assert_eq!(find_ground_line(&plain, &[], 140.0), None);
    }
}
