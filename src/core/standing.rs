//! Several characters drawn in one picture: where each stands in the scene, and who is in
//! front of whom.
//!
//! Each character is fitted in a view of its own (the template's height spans its outline's,
//! §4.1), so each comes out of its fit at its template's size. The scene's space is the
//! first character's ([`super::compose::SceneLayout`]); another comes into it by the
//! similarity that keeps its picture where it was drawn ([`into_scene`]), which stands it on
//! the plane z = 0 at the height it was drawn at. In a room, that is not on the floor: a
//! character drawn lower in the picture than the first stands nearer the viewer, one drawn
//! higher farther off. The matching camera is a pinhole ([`super::room::PictureCamera`]),
//! and a model scaled about its eye is seen exactly as before; so each of the other
//! characters is scaled about the eye by the ratio that brings its feet down (or up) to the
//! floor, or to the top of the prop it stands on ([`stood_at`]): the picture unchanged, the
//! character standing, nearer and smaller or farther and larger as the picture's perspective
//! says. (The first character sets the floor's height, or stands on its prop, as fitted.)
//!
//! Who hides whom follows from where each model meets the floor in the picture: the lower
//! that row, the nearer the model ([`Standing`]); a character stands just in front of the
//! prop it stands on. What a model's nearer neighbours cover of it is not its own, and its
//! texture is completed there ([`super::texture::TextureCrop::new`]).

use super::mask::CoverageMask;
use super::view::FittingView;
use bevy::math::{Mat4, Vec3};

/// What a character stands on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    /// The room's floor.
    Floor,
    /// The prop of that index.
    Prop(usize),
}

/// The transform from the space of a model fitted in `own` into the space of `scene`, which
/// keeps every point where `own` sees it in the picture: both views are orthographic over
/// the same picture, so it is a uniform scale (depth too, so that the model keeps its
/// proportions) and a move.
pub fn into_scene(own: &FittingView, scene: &FittingView) -> Mat4 {
    let moved = Vec3::new(
        (own.origin.x - scene.origin.x) / scene.scale,
        (scene.origin.y - own.origin.y) / scene.scale,
        0.0,
    );
    Mat4::from_translation(moved) * Mat4::from_scale(Vec3::splat(own.scale / scene.scale))
}

/// The scale about the camera's `eye` that brings a model's lowest point, `feet`, to the
/// height `level`: the pinhole camera sees the scaled model exactly as before. `None` where
/// the feet or the level are not below the eye (a model drawn above the horizon cannot
/// stand on the floor).
pub fn stood_at(eye: Vec3, feet: Vec3, level: f32) -> Option<Mat4> {
    let (above_feet, above_level) = (eye.y - feet.y, eye.y - level);
    if above_feet <= f32::EPSILON || above_level <= f32::EPSILON {
        return None;
    }
    let ratio = above_level / above_feet;
    Some(
        Mat4::from_translation(eye)
            * Mat4::from_scale(Vec3::splat(ratio))
            * Mat4::from_translation(-eye),
    )
}

/// A model of the picture as the depth order sees it: its coverage, and the picture row
/// where it meets the floor.
#[derive(Clone, Copy, Debug)]
pub struct Standing<'a> {
    pub mask: &'a CoverageMask,
    pub row: f32,
}

/// How far in front of the prop it stands on a character is, in picture rows: enough to
/// put it in front, less than any two models drawn apart.
const ON_TOP: f32 = 0.5;

impl<'a> Standing<'a> {
    /// A prop, or a character on the floor: where its coverage reaches lowest.
    pub fn on_floor(mask: &'a CoverageMask) -> Self {
        let row = mask
            .lowest_row()
            .map_or(f32::NEG_INFINITY, |row| row as f32);
        Standing { mask, row }
    }

    /// A character on `prop`: just in front of it.
    pub fn on(mask: &'a CoverageMask, prop: &Standing) -> Self {
        Standing {
            mask,
            row: prop.row + ON_TOP,
        }
    }

    /// What the models nearer the viewer than this one cover of the picture, if any is. Two
    /// that meet the floor at the same row (two characters on one prop) hide nothing of
    /// each other.
    pub fn hidden_by(&self, models: &[Standing]) -> Option<CoverageMask> {
        let nearer: Vec<&CoverageMask> = models
            .iter()
            .filter(|other| other.row > self.row)
            .map(|other| other.mask)
            .collect();
        CoverageMask::union(&nearer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Vec2;

    #[test]
    fn a_model_brought_into_the_scene_is_where_its_own_view_drew_it() {
        let own = FittingView {
            scale: 150.0,
            origin: Vec2::new(300.0, 500.0),
        };
        let scene = FittingView {
            scale: 200.0,
            origin: Vec2::new(480.0, 620.0),
        };
        let to_scene = into_scene(&own, &scene);
        for p in [
            Vec3::ZERO,
            Vec3::new(0.3, 1.7, -0.2),
            Vec3::new(-1.0, 0.4, 0.5),
        ] {
            let there = to_scene.transform_point3(p);
            assert!(
                scene.project(there).abs_diff_eq(own.project(p), 1e-3),
                "{p}"
            );
        }
    }

    #[test]
    fn a_model_scaled_about_the_eye_stands_at_the_level_and_looks_the_same() {
        let eye = Vec3::new(0.2, 1.5, 9.0);
        let feet = Vec3::new(-0.5, 0.4, 0.0);
        let head = feet + Vec3::Y * 1.2;
        let stood = stood_at(eye, feet, 0.0).unwrap();
        let (feet_now, head_now) = (stood.transform_point3(feet), stood.transform_point3(head));
        assert!((feet_now.y).abs() < 1e-5, "{feet_now}");
        // Down to the floor means farther off, and larger: the eye sees both along the same
        // rays.
        assert!(feet_now.z < feet.z && head_now.y - feet_now.y > 1.2);
        for (was, now) in [(feet, feet_now), (head, head_now)] {
            let (a, b) = ((was - eye).normalize(), (now - eye).normalize());
            assert!(a.abs_diff_eq(b, 1e-5), "{a} {b}");
        }
        assert!(stood_at(eye, eye + Vec3::Y, 0.0).is_none());
    }

    #[test]
    fn what_nearer_models_cover_is_hidden_and_a_character_is_in_front_of_its_prop() {
        let rows = |lowest: u32| {
            let values = (0..16)
                .map(|i| if i / 4 <= lowest { 1.0 } else { 0.0 })
                .collect();
            CoverageMask::from_values(4, 4, values)
        };
        let (near, far) = (rows(3), rows(1));
        let prop = Standing::on_floor(&far);
        let models = [Standing::on_floor(&near), prop, Standing::on(&far, &prop)];
        assert_eq!(models[0].row, 3.0);
        assert!(models[0].hidden_by(&models).is_none());
        // The prop is behind both; the character on it is behind the nearer one.
        assert_eq!(models[1].hidden_by(&models).unwrap().values()[15], 1.0);
        let behind_rider = models[2].hidden_by(&models).unwrap();
        assert_eq!(behind_rider, near);
    }
}
