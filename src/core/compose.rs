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
use bevy::math::{Mat4, Vec2, Vec3};
use bevy::reflect::{Reflect, std_traits::ReflectDefault};
use serde::{Deserialize, Serialize};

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

/// Where a fitted model stands in its scene, against where the picture put it: moved along
/// the ground, turned about the vertical through its feet and scaled about them, so that it
/// stays standing on the floor however it is placed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Reflect)]
#[reflect(Default)]
#[serde(default)]
pub struct Placement {
    /// Metres along the ground: to the right (x) and toward the picture's viewer (z).
    pub offset: (f32, f32),
    /// Degrees about the vertical, counter-clockwise seen from above.
    pub turn: f32,
    /// How much larger than drawn.
    pub scale: f32,
}

impl Default for Placement {
    fn default() -> Self {
        Placement {
            offset: (0.0, 0.0),
            turn: 0.0,
            scale: 1.0,
        }
    }
}

impl Placement {
    /// Where the picture put it.
    pub fn is_as_drawn(&self) -> bool {
        *self == Placement::default()
    }

    /// Whether it places a model anywhere: its numbers finite, its scale positive.
    pub fn is_sound(&self) -> bool {
        let (x, z) = self.offset;
        [x, z, self.turn, self.scale].iter().all(|v| v.is_finite()) && self.scale > 0.0
    }

    /// The placement as a transform of a model whose feet are at `feet`: they go to `feet`
    /// moved by the offset, and the model turns and grows about them.
    pub fn transform(&self, feet: Vec3) -> Mat4 {
        let moved = feet + Vec3::new(self.offset.0, 0.0, self.offset.1);
        Mat4::from_translation(moved)
            * Mat4::from_rotation_y(self.turn.to_radians())
            * Mat4::from_scale(Vec3::splat(self.scale))
            * Mat4::from_translation(-feet)
    }
}

/// Where a scene's character, each of its companions (the picture's other characters) and
/// each of its props stand, against where the picture put them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScenePlacements {
    pub character: Placement,
    pub companions: Vec<Placement>,
    pub props: Vec<Placement>,
}

/// One of a scene's models: its character, one of the picture's other characters, or a prop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SceneModel {
    #[default]
    Character,
    Companion(usize),
    Prop(usize),
}

impl ScenePlacements {
    /// Where `model` stands (as drawn, for a model the scene does not have).
    pub fn of(&self, model: SceneModel) -> Placement {
        let placed = match model {
            SceneModel::Character => Some(&self.character),
            SceneModel::Companion(i) => self.companions.get(i),
            SceneModel::Prop(i) => self.props.get(i),
        };
        placed.copied().unwrap_or_default()
    }

    /// Every model the scene has: its character, then its companions, then its props.
    pub fn models(&self) -> impl Iterator<Item = SceneModel> + use<> {
        let companions = (0..self.companions.len()).map(SceneModel::Companion);
        let props = (0..self.props.len()).map(SceneModel::Prop);
        std::iter::once(SceneModel::Character)
            .chain(companions)
            .chain(props)
    }

    /// Stands `model` at `placement` (nothing, for a model the scene does not have).
    pub fn set(&mut self, model: SceneModel, placement: Placement) {
        let placed = match model {
            SceneModel::Character => Some(&mut self.character),
            SceneModel::Companion(i) => self.companions.get_mut(i),
            SceneModel::Prop(i) => self.props.get_mut(i),
        };
        if let Some(placed) = placed {
            *placed = placement;
        }
    }
}

/// How far above a model's lowest point (pixels of the fitting view) its points still count
/// as its feet.
const FEET_BAND: f32 = 2.0;

/// Where a model fitted in `view` stands: the middle of its lowest points, at the lowest's
/// height (the origin, for a model of no points).
pub fn feet_of(positions: &[Vec3], view: &FittingView) -> Vec3 {
    if positions.is_empty() {
        return Vec3::ZERO;
    }
    let band = FEET_BAND / view.scale;
    let lowest = positions.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let (lo, hi) = positions
        .iter()
        .filter(|p| p.y < lowest + band)
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    ((lo + hi) / 2.0).with_y(lowest)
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
    fn a_placed_model_keeps_its_feet_on_the_ground() {
        let feet = Vec3::new(0.4, -0.2, 0.1);
        let placement = Placement {
            offset: (1.0, -2.0),
            turn: 90.0,
            scale: 2.0,
        };
        let placed = placement.transform(feet);
        let moved = placed.transform_point3(feet);
        assert!(
            moved.abs_diff_eq(Vec3::new(1.4, -0.2, -1.9), 1e-5),
            "{moved}"
        );
        // A head above the feet stays above them, twice as high; a toe in front of them
        // turns to the viewer's right (counter-clockwise seen from above: +z to +x).
        let head = placed.transform_point3(feet + Vec3::Y);
        assert!(head.abs_diff_eq(moved + 2.0 * Vec3::Y, 1e-5), "{head}");
        let toe = placed.transform_point3(feet + Vec3::Z * 0.1);
        assert!(toe.abs_diff_eq(moved + Vec3::X * 0.2, 1e-5), "{toe}");
        assert!(
            Placement::default()
                .transform(feet)
                .abs_diff_eq(Mat4::IDENTITY, 1e-6)
        );
        let view = FittingView {
            scale: 100.0,
            origin: Vec2::ZERO,
        };
        let points = [Vec3::ZERO, Vec3::new(1.0, 0.01, 2.0), Vec3::Y];
        assert_eq!(feet_of(&points, &view), Vec3::new(0.5, 0.0, 1.0));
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
