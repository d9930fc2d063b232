//! Where the parts of a composed scene go, as the fit sees them: the picture's rectangle in
//! the character's space (Y-up metres, facing +Z), which the fitting view maps onto the
//! picture, the height the models stand at and the depth behind them, where the room's wall
//! may stand ([`super::room`] lays out the room from these).
//!
//! The fit is orthographic, so an orthographic camera looking down −Z over the picture's
//! rectangle sees each fitted vertex exactly where the fit put it in the picture: the
//! matching camera of a character without a room.

use super::template::TriMesh;
use super::view::FittingView;
use bevy::math::{Vec2, Vec3};

/// How far behind the deepest model the wall stands at the nearest, as a fraction of the
/// picture's height: enough that no vertex reaches through it.
const BACKDROP_GAP: f32 = 0.02;

/// The layout of a picture's scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneLayout {
    pub view: FittingView,
    /// The picture's size in pixels.
    pub picture_size: (u32, u32),
    /// The nearest depth the wall may stand at (z, metres): behind every model.
    pub backdrop_depth: f32,
    /// The ground's height (y, metres): under every model's lowest point.
    pub ground_height: f32,
}

impl SceneLayout {
    /// The layout of a picture of `picture_size` pixels seen through `view`, with `models` in
    /// it (the character first; props after).
    pub fn new(view: FittingView, picture_size: (u32, u32), models: &[&TriMesh]) -> Self {
        let (mut lowest, mut deepest) = (f32::INFINITY, f32::INFINITY);
        for mesh in models {
            let (lo, _) = mesh.bounds();
            lowest = lowest.min(lo.y);
            deepest = deepest.min(lo.z);
        }
        let mut layout = SceneLayout {
            view,
            picture_size,
            backdrop_depth: 0.0,
            ground_height: 0.0,
        };
        let height = layout.size().y;
        if models.is_empty() {
            // Nothing stands in the picture: the ground at its foot.
            lowest = layout.centre().y - height / 2.0;
            deepest = 0.0;
        }
        layout.backdrop_depth = deepest - BACKDROP_GAP * height;
        layout.ground_height = lowest;
        layout
    }

    /// The picture's width and height in metres.
    pub fn size(&self) -> Vec2 {
        Vec2::new(self.picture_size.0 as f32, self.picture_size.1 as f32) / self.view.scale
    }

    /// The picture's centre (x, y in metres, at z = 0).
    pub fn centre(&self) -> Vec3 {
        let (w, h) = self.picture_size;
        let c = self
            .view
            .unproject(Vec3::new(w as f32 / 2.0, h as f32 / 2.0, 0.0));
        Vec3::new(c.x, c.y, 0.0)
    }

    /// Where the picture point `pixel` (x, y) lies on the plane z = `depth` (metres).
    pub fn point_at(&self, pixel: Vec2, depth: f32) -> Vec3 {
        self.view.unproject(pixel.extend(0.0)).with_z(depth)
    }

    /// The matching camera's position: on the picture's axis, `distance` metres in front of
    /// the picture plane, looking down −Z at [`SceneLayout::centre`]; an orthographic
    /// projection of [`SceneLayout::size`] shows the picture exactly.
    pub fn camera_position(&self, distance: f32) -> Vec3 {
        self.centre() + Vec3::Z * distance
    }

    /// The picture row (pixels) where the models' feet are: of their lowest point, in the
    /// fitting view.
    pub fn ground_row(&self) -> f32 {
        self.view.project_xy(Vec3::Y * self.ground_height).y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(lo: Vec3, hi: Vec3) -> TriMesh {
        TriMesh {
            positions: vec![lo, Vec3::new(hi.x, lo.y, lo.z), hi],
            triangles: vec![[0, 1, 2]],
            ..TriMesh::default()
        }
    }

    #[test]
    fn the_backdrop_is_behind_and_the_ground_under_every_model() {
        let view = FittingView {
            scale: 100.0,
            origin: Vec2::new(200.0, 350.0),
        };
        let character = square(Vec3::new(-0.3, 0.1, -0.2), Vec3::new(0.3, 1.8, 0.2));
        let prop = square(Vec3::new(-0.5, -0.4, -0.6), Vec3::new(0.5, 0.1, 0.6));
        let layout = SceneLayout::new(view, (400, 400), &[&character, &prop]);
        assert!(layout.backdrop_depth < -0.6);
        assert_eq!(layout.ground_height, -0.4);
        assert_eq!(layout.size(), Vec2::new(4.0, 4.0));
        // The picture's corners at the backdrop are its pixel corners.
        let corner = layout.point_at(Vec2::ZERO, layout.backdrop_depth);
        assert!(view.project_xy(corner).abs_diff_eq(Vec2::ZERO, 1e-4));
        assert!(
            layout
                .centre()
                .truncate()
                .abs_diff_eq(Vec2::new(0.0, 1.5), 1e-5)
        );
    }
}
