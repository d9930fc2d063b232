//! The fitting view: the one orthographic transform between template space (Y-up metres,
//! the character facing +Z, toward the viewer) and picture pixels (x right, y down), with
//! depth kept in pixels toward the viewer. Every stage that needs the projection uses this.

use bevy::math::{Vec2, Vec3};

/// An orthographic view of the template onto the picture: uniform scale and a translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FittingView {
    /// Pixels per metre.
    pub scale: f32,
    /// Where the template's origin falls in the picture (pixels).
    pub origin: Vec2,
}

impl FittingView {
    /// Template point to picture pixels; `z` is the depth toward the viewer, in pixels.
    pub fn project(&self, p: Vec3) -> Vec3 {
        Vec3::new(
            self.origin.x + p.x * self.scale,
            self.origin.y - p.y * self.scale,
            p.z * self.scale,
        )
    }

    /// Every point of `points` projected to the picture (pixels).
    pub fn project_all_xy(&self, points: &[Vec3]) -> Vec<Vec2> {
        points.iter().map(|&p| self.project_xy(p)).collect()
    }

    /// The picture position alone.
    pub fn project_xy(&self, p: Vec3) -> Vec2 {
        self.project(p).truncate()
    }

    /// Picture pixels (with depth in pixels) back to template space.
    pub fn unproject(&self, q: Vec3) -> Vec3 {
        Vec3::new(
            (q.x - self.origin.x) / self.scale,
            (self.origin.y - q.y) / self.scale,
            q.z / self.scale,
        )
    }

    /// The initial view: the template's projected height spans the contour's, and its
    /// bounding box is centred on the contour's (§3: the template placed over the character).
    /// `contour` is the contour's bounding box in pixels (least, greatest corner);
    /// `template` the template's in metres.
    pub fn over_contour(contour: (Vec2, Vec2), template: (Vec3, Vec3)) -> Self {
        let (c_lo, c_hi) = contour;
        let (t_lo, t_hi) = template;
        let height = (t_hi.y - t_lo.y).max(f32::MIN_POSITIVE);
        let scale = (c_hi.y - c_lo.y) / height;
        let c_centre = (c_lo + c_hi) * 0.5;
        let t_centre = (t_lo + t_hi) * 0.5;
        FittingView {
            scale,
            origin: Vec2::new(
                c_centre.x - t_centre.x * scale,
                c_centre.y + t_centre.y * scale,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_and_unproject_are_inverse_and_flip_y() {
        let view = FittingView {
            scale: 200.0,
            origin: Vec2::new(256.0, 600.0),
        };
        let p = Vec3::new(0.3, 1.5, -0.2);
        let q = view.project(p);
        assert_eq!(q, Vec3::new(316.0, 300.0, -40.0));
        assert!(view.unproject(q).abs_diff_eq(p, 1e-6));
    }

    #[test]
    fn the_initial_view_covers_the_contour_box() {
        let contour = (Vec2::new(100.0, 50.0), Vec2::new(300.0, 450.0));
        let template = (Vec3::new(-0.9, 0.0, -0.2), Vec3::new(0.9, 1.8, 0.2));
        let view = FittingView::over_contour(contour, template);
        let top = view.project_xy(Vec3::new(0.0, 1.8, 0.0));
        let bottom = view.project_xy(Vec3::new(0.0, 0.0, 0.0));
        assert!((top - Vec2::new(200.0, 50.0)).length() < 1e-3, "{top}");
        assert!(
            (bottom - Vec2::new(200.0, 450.0)).length() < 1e-3,
            "{bottom}"
        );
    }
}
