//! The editor's 3D view: a camera that orbits the character being edited, in the part of the
//! window the panels leave, with its skeleton drawn over it in green. Drag over the view to
//! turn round the character, scroll to come nearer.

use super::edit::CharacterEditor;
use crate::plugin::FittedPictureCharacter;
use bevy::camera::Viewport;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;
use bevy_egui::input::EguiWantsInput;

/// Where the 3D view is and what it shows.
#[derive(Resource, Clone, Debug)]
pub struct View3d {
    /// The window's part left to it (physical pixels), set by the panels.
    pub viewport: Option<URect>,
    /// Whether the fitted skeleton is drawn over the character.
    pub skeleton: bool,
}

impl Default for View3d {
    fn default() -> Self {
        View3d {
            viewport: None,
            skeleton: true,
        }
    }
}

/// The camera of the 3D view, orbiting `focus`.
#[derive(Component, Clone, Copy, Debug)]
#[require(Camera3d)]
pub struct EditorCamera {
    pub focus: Vec3,
    /// Turned about the vertical, and up from level (radians).
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
    /// The character it was last aimed at: a character opened in its place is aimed at anew.
    aimed_at: Option<Entity>,
}

impl Default for EditorCamera {
    fn default() -> Self {
        EditorCamera {
            focus: Vec3::ZERO,
            yaw: 0.4,
            pitch: 0.15,
            distance: 4.0,
            aimed_at: None,
        }
    }
}

impl EditorCamera {
    pub fn transform(&self) -> Transform {
        let eye = self.focus
            + Quat::from_euler(EulerRot::YXZ, self.yaw, -self.pitch, 0.0)
                * Vec3::new(0.0, 0.0, self.distance);
        Transform::from_translation(eye).looking_at(self.focus, Vec3::Y)
    }
}

/// Aims each camera at the character being edited, once it is first fitted (and at each
/// character opened in its place): its middle, from far enough to see all of it.
pub(crate) fn aim_at_character(
    editor: Res<CharacterEditor>,
    characters: Query<(&FittedPictureCharacter, &GlobalTransform)>,
    mut cameras: Query<&mut EditorCamera>,
) {
    let Some(target) = editor.target else {
        return;
    };
    let Ok((character, placed)) = characters.get(target) else {
        return;
    };
    for mut camera in cameras.iter_mut().filter(|c| c.aimed_at != Some(target)) {
        let (lo, hi) = character.fit.model.mesh.bounds();
        camera.focus = placed.transform_point((lo + hi) / 2.0);
        camera.distance = 1.6 * (hi - lo).max_element().max(0.1);
        camera.aimed_at = Some(target);
    }
}

/// Turns the camera with a drag over the 3D view and zooms with the wheel, unless the
/// pointer is over a panel.
pub(crate) fn orbit(
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    egui: Res<EguiWantsInput>,
    mut cameras: Query<&mut EditorCamera>,
) {
    if egui.wants_pointer_input() || egui.is_pointer_over_area() {
        return;
    }
    let turning = buttons.any_pressed([MouseButton::Left, MouseButton::Right]);
    for mut camera in &mut cameras {
        if turning && motion.delta != Vec2::ZERO {
            camera.yaw -= motion.delta.x * 0.01;
            camera.pitch = (camera.pitch + motion.delta.y * 0.01).clamp(-1.4, 1.4);
        }
        if scroll.delta.y != 0.0 {
            camera.distance = (camera.distance * (1.0 - 0.1 * scroll.delta.y)).max(0.05);
        }
    }
}

/// Puts each camera where its orbit says, in the view the panels leave.
pub(crate) fn place_cameras(
    view: Res<View3d>,
    mut cameras: Query<(&EditorCamera, &mut Camera, &mut Transform)>,
) {
    for (orbit, mut camera, mut transform) in &mut cameras {
        *transform = orbit.transform();
        let viewport = view.viewport.map(|rect| Viewport {
            physical_position: rect.min,
            physical_size: rect.size().max(UVec2::ONE),
            ..default()
        });
        let placed =
            |v: &Option<Viewport>| v.as_ref().map(|v| (v.physical_position, v.physical_size));
        // Set only when it moves: a changed camera is laid out again.
        if placed(&camera.viewport) != placed(&viewport) {
            camera.viewport = viewport;
        }
    }
}

/// The fitted skeleton, drawn over the character in green.
pub(crate) fn draw_skeleton(
    view: Res<View3d>,
    editor: Res<CharacterEditor>,
    characters: Query<&FittedPictureCharacter>,
    joints: Query<(&GlobalTransform, Option<&ChildOf>)>,
    mut gizmos: Gizmos,
) {
    if !view.skeleton {
        return;
    }
    let Some(character) = editor.target.and_then(|t| characters.get(t).ok()) else {
        return;
    };
    let green = Color::srgb_u8(0, 170, 60);
    for &joint in &character.joints {
        let Ok((at, parent)) = joints.get(joint) else {
            continue;
        };
        let Some(parent) = parent.filter(|p| character.joints.contains(&p.parent())) else {
            continue;
        };
        if let Ok((from, _)) = joints.get(parent.parent()) {
            gizmos.line(from.translation(), at.translation(), green);
        }
    }
}
