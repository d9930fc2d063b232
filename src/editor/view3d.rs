//! The editor's 3D view, in the part of the window the panels leave: the character being
//! edited, textured, in plain clay or with its triangles' edges drawn over the clay, its
//! skeleton drawn over it in green; seen by a camera that orbits it (drag over the view to
//! turn round the character, scroll to come nearer), or through the picture's matching
//! camera, where it stands as it was drawn, with its room, its props and the shadows. A
//! click on a joint picks it for the pose controls; Shift and a drag move the character
//! along its ground.

use super::edit::{CharacterEditor, EditorAction};
use super::overlay::picked;
use crate::core::{
    body::Body,
    compose::{Placement, SceneModel, ScenePlacements},
    job::FinishedJob,
};
use crate::draw::CharacterMaterial;
use crate::plugin::{self, CharacterFit, FittedPictureCharacter};
use bevy::asset::RenderAssetUsages;
use bevy::camera::{Viewport, visibility::NoFrustumCulling};
use bevy::ecs::{query::QueryItem, system::SystemParam};
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::mesh::{Indices, PrimitiveTopology, VertexAttributeValues, skinning::SkinnedMesh};
use bevy::prelude::*;
use bevy_egui::input::EguiWantsInput;
use std::collections::BTreeSet;

/// Where the 3D view is and what it shows.
#[derive(Resource, Clone, Debug)]
pub struct View3d {
    /// The window's part left to it (physical pixels), set by the panels.
    pub viewport: Option<URect>,
    /// Whether the fitted skeleton is drawn over the character.
    pub skeleton: bool,
    pub shading: Shading,
    pub eye: Eye,
}

impl Default for View3d {
    fn default() -> Self {
        View3d {
            viewport: None,
            skeleton: true,
            shading: Shading::default(),
            eye: Eye::default(),
        }
    }
}

/// How the 3D view draws the character.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Shading {
    /// With its texture, lit: as a game draws it.
    #[default]
    Textured,
    /// In plain clay, lit: its shape alone.
    Shaded,
    /// In plain clay with its triangles' edges drawn over it.
    Wireframe,
}

/// Where the 3D view looks from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Eye {
    /// A camera orbiting the character.
    #[default]
    Orbit,
    /// The picture's matching camera ([`FittedPictureCharacter::matching_camera`]): the scene
    /// as the picture was drawn, in a viewport of the picture's shape.
    Picture,
}

/// The materials the view draws the character with where it is not textured.
#[derive(Resource)]
pub(crate) struct ViewMaterials {
    clay: Handle<StandardMaterial>,
    wire: Handle<StandardMaterial>,
}

/// Made once: a light clay, and dark unlit edges.
pub(crate) fn view_materials(
    mut commands: Commands,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    commands.insert_resource(ViewMaterials {
        clay: materials.add(StandardMaterial {
            base_color: Color::srgb(0.78, 0.74, 0.68),
            perceptual_roughness: 0.8,
            ..default()
        }),
        wire: materials.add(StandardMaterial {
            base_color: Color::srgb(0.08, 0.1, 0.16),
            unlit: true,
            ..default()
        }),
    });
}

/// The edges of the character's mesh, skinned as it is, drawn over it in wireframe.
#[derive(Component)]
pub(crate) struct CharacterWire;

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
    keys: Res<ButtonInput<KeyCode>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    egui: Res<EguiWantsInput>,
    mut cameras: Query<&mut EditorCamera>,
) {
    if egui.wants_pointer_input() || egui.is_pointer_over_area() {
        return;
    }
    let turning = buttons.any_pressed([MouseButton::Left, MouseButton::Right]) && !moving(&keys);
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

/// How far (logical pixels) the pointer may move between a press and a release for them to
/// be a click, not a turn of the camera.
const CLICK_SLOP: f32 = 4.0;

/// The primary button's clicks outside the panels: a press and a release without a drag
/// between (which turns the camera).
#[derive(SystemParam)]
pub(crate) struct Clicks<'w, 's> {
    buttons: Res<'w, ButtonInput<MouseButton>>,
    egui: Res<'w, EguiWantsInput>,
    pointer: Pointer<'w, 's>,
    pressed_at: Local<'s, Option<Vec2>>,
}

impl Clicks<'_, '_> {
    /// Where (logical window pixels) the button was clicked in this frame, if it was.
    fn clicked(&mut self) -> Option<Vec2> {
        let cursor = self.pointer.position()?;
        if self.egui.wants_pointer_input() || self.egui.is_pointer_over_area() {
            *self.pressed_at = None;
            return None;
        }
        if self.buttons.just_pressed(MouseButton::Left) {
            *self.pressed_at = Some(cursor);
        }
        if !self.buttons.just_released(MouseButton::Left) {
            return None;
        }
        self.pressed_at
            .take()
            .filter(|from| from.distance(cursor) <= CLICK_SLOP)
            .map(|_| cursor)
    }
}

/// A click on the 3D view picks the body joint drawn nearest it, within [`PICK_RADIUS`](super::overlay::PICK_RADIUS),
/// for the pose controls.
pub(crate) fn pick_joint(
    mut clicks: Clicks,
    editor: Res<CharacterEditor>,
    characters: Query<&FittedPictureCharacter>,
    placed: Query<&GlobalTransform>,
    cameras: Query<(&Camera, &GlobalTransform), With<EditorCamera>>,
    mut actions: MessageWriter<EditorAction>,
) {
    let Some(cursor) = clicks.clicked() else {
        return;
    };
    let Some(character) = editor.target.and_then(|t| characters.get(t).ok()) else {
        return;
    };
    let Some(humanoid) = character.fit.body.as_ref().map(Body::humanoid) else {
        return;
    };
    let Some((camera, eye)) = cameras.iter().find(|(camera, _)| {
        camera
            .logical_viewport_rect()
            .is_some_and(|rect| rect.contains(cursor))
    }) else {
        return;
    };
    let nearest = picked(humanoid.parts().into_iter().filter_map(|(joint, j)| {
        let at = placed.get(*character.joints.get(j)?).ok()?.translation();
        let on_screen = camera.world_to_viewport(eye, at).ok()?;
        Some((joint, on_screen.distance(cursor)))
    }));
    if let Some(joint) = nearest {
        actions.write(EditorAction::PickJoint(Some(joint)));
    }
}

/// A move of a model along its ground, as the pointer drags it: the model, where the
/// pointer's ray met the floor when it was grabbed (in the scene's own space), the placement
/// then, and the placement the move has reached.
#[derive(Clone, Copy)]
pub(crate) struct Grab {
    model: SceneModel,
    from: Vec3,
    start: Placement,
    now: Placement,
}

/// The model of the scene whose box (its mesh's bounds, where it now stands, in the scene's
/// own space) the ray from `origin` along `direction` meets first, if any.
fn model_under(
    job: &FinishedJob,
    placements: &ScenePlacements,
    origin: Vec3,
    direction: Vec3,
) -> Option<SceneModel> {
    job.placed_models(placements)
        .filter_map(|(model, mesh, at)| {
            let (lo, hi) = mesh.bounds();
            let corners = (0..8).map(|i| {
                let pick = |bit: usize, a: f32, b: f32| if i & bit == 0 { a } else { b };
                let corner = Vec3::new(
                    pick(1, lo.x, hi.x),
                    pick(2, lo.y, hi.y),
                    pick(4, lo.z, hi.z),
                );
                at.transform_point3(corner)
            });
            let (lo, hi) = corners.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(c), hi.max(c))
            });
            entered_at(origin, direction, lo, hi).map(|t| (model, t))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(model, _)| model)
}

/// How far along the ray from `origin` along `direction` it enters the box from `lo` to
/// `hi` (the slab test), if it meets the box ahead.
fn entered_at(origin: Vec3, direction: Vec3, lo: Vec3, hi: Vec3) -> Option<f32> {
    let inverse = direction.recip();
    let (a, b) = ((lo - origin) * inverse, (hi - origin) * inverse);
    let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
    (near <= far && far > 0.0).then_some(near.max(0.0))
}

/// The pointer's window position (logical pixels), as winit reports its moves.
#[derive(SystemParam)]
pub(crate) struct Pointer<'w, 's> {
    moves: MessageReader<'w, 's, CursorMoved>,
    at: Local<'s, Option<Vec2>>,
}

impl Pointer<'_, '_> {
    fn position(&mut self) -> Option<Vec2> {
        if let Some(moved) = self.moves.read().last() {
            *self.at = Some(moved.position);
        }
        *self.at
    }
}

/// How far from the camera (in the character's heights) the floor may be met for a move
/// along it: nearer than the horizon, where the floor under the pointer is well defined.
const MOVE_REACH: f32 = 30.0;

/// What a move along the ground reads: the buttons, the keys, whether the panels have the
/// pointer, and where it is.
#[derive(SystemParam)]
pub(crate) struct MoveInput<'w, 's> {
    buttons: Res<'w, ButtonInput<MouseButton>>,
    keys: Res<'w, ButtonInput<KeyCode>>,
    egui: Res<'w, EguiWantsInput>,
    pointer: Pointer<'w, 's>,
}

/// Shift and a drag of the primary button over the 3D view move a model of the scene along
/// its ground: the one under the pointer (the character, a companion or a prop), or, off
/// every model, the one the placement controls move. The point of the floor under the
/// pointer when it was grabbed follows the pointer. Each step moves it
/// ([`EditorAction::Placing`], nothing fitted); letting go ends the move, one step to undo.
pub(crate) fn move_on_ground(
    mut input: MoveInput,
    mut grab: Local<Option<Grab>>,
    editor: Res<CharacterEditor>,
    characters: Query<(&FittedPictureCharacter, &GlobalTransform, &CharacterFit)>,
    cameras: Query<(&Camera, &GlobalTransform), With<EditorCamera>>,
    mut actions: MessageWriter<EditorAction>,
) {
    let cursor = input.pointer.position();
    let (buttons, keys, egui) = (&input.buttons, &input.keys, &input.egui);
    if !buttons.pressed(MouseButton::Left) {
        if let Some(ended) = grab.take() {
            actions.write(EditorAction::Place(ended.model, ended.now));
        }
        return;
    }
    let (Some(cursor), Some((character, placed, fit))) =
        (cursor, editor.target.and_then(|t| characters.get(t).ok()))
    else {
        return;
    };
    // The pointer's ray, in the scene's own space.
    let ray = || {
        let (camera, eye) = cameras.iter().find(|(camera, _)| {
            camera
                .logical_viewport_rect()
                .is_some_and(|rect| rect.contains(cursor))
        })?;
        let ray = camera.viewport_to_world(eye, cursor).ok()?;
        let to_scene = placed.affine().inverse();
        Some((
            to_scene.transform_point3(ray.origin),
            to_scene.transform_vector3(*ray.direction),
        ))
    };
    // Where it meets the floor.
    let on_floor = || {
        let (origin, direction) = ray()?;
        // A ray nearly level meets the floor far off, where a small move of the pointer
        // would send the character a long way: within a reach of the character's size.
        if direction.y.abs() < 1e-6 {
            return None;
        }
        let (lo, hi) = character.fit.model.mesh.bounds();
        let reach = MOVE_REACH * (hi - lo).max_element();
        let t = (character.layout.ground_height - origin.y) / direction.y;
        let hit = origin + direction * t;
        (t > 0.0 && hit.distance(origin) <= reach).then_some(hit)
    };
    match *grab {
        None => {
            let over_panels = egui.wants_pointer_input() || egui.is_pointer_over_area();
            if buttons.just_pressed(MouseButton::Left)
                && moving(keys)
                && !over_panels
                && let (Some(from), Some(placements)) = (on_floor(), editor.placements())
            {
                let under = ray().and_then(|(origin, direction)| {
                    model_under(fit.job(), placements, origin, direction)
                });
                let model = under.unwrap_or(editor.model);
                let start = placements.of(model);
                *grab = Some(Grab {
                    model,
                    from,
                    start,
                    now: start,
                });
            }
        }
        Some(Grab {
            model,
            from,
            start,
            now,
        }) => {
            let Some(at) = on_floor() else {
                return;
            };
            let moved = at - from;
            let next = Placement {
                offset: (start.offset.0 + moved.x, start.offset.1 + moved.z),
                ..start
            };
            if next != now {
                actions.write(EditorAction::Placing(model, next));
                *grab = Some(Grab {
                    model,
                    from,
                    start,
                    now: next,
                });
            }
        }
    }
}

/// Whether a drag over the 3D view moves the character along its ground
/// ([`move_on_ground`]) rather than turning the camera: with Shift held.
fn moving(keys: &ButtonInput<KeyCode>) -> bool {
    keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight])
}

/// Puts each camera where its orbit (or the picture's matching camera) says, in the view
/// the panels leave: all of it, or the largest part of it of the picture's shape.
pub(crate) fn place_cameras(
    view: Res<View3d>,
    editor: Res<CharacterEditor>,
    characters: Query<(&FittedPictureCharacter, &GlobalTransform)>,
    mut cameras: Query<(&EditorCamera, &mut Camera, &mut Transform, &mut Projection)>,
) {
    let through_picture = match view.eye {
        Eye::Picture => editor.target.and_then(|t| characters.get(t).ok()),
        Eye::Orbit => None,
    };
    for (orbit, mut camera, mut transform, mut projection) in &mut cameras {
        let mut area = view.viewport;
        let wanted = match through_picture {
            Some((character, placed)) => {
                let (matching, local) = character.matching_camera();
                *transform = placed.compute_transform() * local;
                area = area.map(|rect| of_shape(rect, character.layout.size()));
                matching
            }
            None => {
                *transform = orbit.transform();
                Projection::Perspective(default())
            }
        };
        if std::mem::discriminant(&*projection) != std::mem::discriminant(&wanted)
            || through_picture.is_some()
        {
            *projection = wanted;
        }
        let viewport = area.map(|rect| Viewport {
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

/// The largest part of `rect` of the shape of `size`, in its middle.
fn of_shape(rect: URect, size: Vec2) -> URect {
    let (width, height) = (rect.width() as f32, rect.height() as f32);
    let scale = (width / size.x.max(1e-6)).min(height / size.y.max(1e-6));
    let fitted = (size * scale).as_uvec2().max(UVec2::ONE).min(rect.size());
    let min = rect.min + (rect.size() - fitted) / 2;
    URect::from_corners(min, min + fitted)
}

/// A character's drawn mesh: its entity, mesh and skin, and whether it is drawn in clay.
type DrawnMesh = (
    Entity,
    &'static Mesh3d,
    Option<&'static SkinnedMesh>,
    Has<MeshMaterial3d<StandardMaterial>>,
);

/// The character being edited, and the entity that draws its mesh.
#[derive(SystemParam)]
pub(crate) struct EditedMesh<'w, 's> {
    editor: Res<'w, CharacterEditor>,
    characters: Query<'w, 's, &'static FittedPictureCharacter>,
    children: Query<'w, 's, &'static Children>,
    drawn: Query<'w, 's, DrawnMesh, Without<CharacterWire>>,
}

impl EditedMesh<'_, '_> {
    fn get(&self) -> Option<(&FittedPictureCharacter, QueryItem<'_, '_, DrawnMesh>)> {
        let character = self.characters.get(self.editor.target?).ok()?;
        let drawn = self
            .children
            .get(character.body)
            .into_iter()
            .flatten()
            .find_map(|&child| self.drawn.get(child).ok())
            .filter(|(_, mesh, ..)| mesh.0 == character.mesh)?;
        Some((character, drawn))
    }
}

/// Draws the character being edited with its own textured material, or in clay, as the
/// view's shading says.
pub(crate) fn shade_character(
    mut commands: Commands,
    view: Res<View3d>,
    materials: Res<ViewMaterials>,
    edited: EditedMesh,
) {
    let Some((character, (entity, _, _, in_clay))) = edited.get() else {
        return;
    };
    let clay = view.shading != Shading::Textured;
    if clay && !in_clay {
        commands
            .entity(entity)
            .remove::<MeshMaterial3d<CharacterMaterial>>()
            .insert(MeshMaterial3d(materials.clay.clone()));
    } else if !clay && in_clay {
        commands
            .entity(entity)
            .remove::<MeshMaterial3d<StandardMaterial>>()
            .insert(MeshMaterial3d(character.material.clone()));
    }
}

/// In wireframe, draws the edges of the edited character's mesh over it, skinned with it,
/// made again whenever its mesh changes (each refit).
pub(crate) fn wire_character(
    mut commands: Commands,
    view: Res<View3d>,
    materials: Res<ViewMaterials>,
    edited: EditedMesh,
    wires: Query<(Entity, &Mesh3d, &ChildOf), With<CharacterWire>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut changed: MessageReader<AssetEvent<Mesh>>,
) {
    let modified: Vec<AssetId<Mesh>> = plugin::modified(&mut changed).collect();
    let Some((character, (_, mesh, skin, _))) = edited.get() else {
        return;
    };
    let wire = wires.iter().find(|(.., of)| of.parent() == character.body);
    match (view.shading == Shading::Wireframe, wire) {
        (true, None) => {
            let Some(edges) = meshes.get(&mesh.0).map(edges_of) else {
                return;
            };
            let mut spawned = commands.spawn((
                CharacterWire,
                Mesh3d(meshes.add(edges)),
                MeshMaterial3d(materials.wire.clone()),
                NoFrustumCulling,
                ChildOf(character.body),
            ));
            if let Some(skin) = skin {
                spawned.insert(skin.clone());
            }
        }
        (true, Some((_, wire_mesh, _))) if modified.contains(&mesh.0.id()) => {
            if let Some(edges) = meshes.get(&mesh.0).map(edges_of) {
                let _ = meshes.insert(&wire_mesh.0, edges);
            }
        }
        (false, Some((wire, ..))) => commands.entity(wire).despawn(),
        _ => {}
    }
}

/// How far (metres) the wireframe's edges stand out from the surface along its normals, so
/// that the surface does not hide them (a depth bias, which would do it, is for triangles
/// alone).
const WIRE_LIFT: f32 = 0.003;

/// The edges of `mesh`'s triangles as lines, with its positions (lifted off the surface)
/// and skinning.
fn edges_of(mesh: &Mesh) -> Mesh {
    let mut edges = BTreeSet::new();
    if let Some(indices) = mesh.indices() {
        let corners: Vec<u32> = indices.iter().map(|i| i as u32).collect();
        for triangle in corners.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (triangle[k], triangle[(k + 1) % 3]);
                edges.insert((a.min(b), a.max(b)));
            }
        }
    }
    let mut lines = Mesh::new(PrimitiveTopology::LineList, RenderAssetUsages::RENDER_WORLD);
    if let (
        Some(VertexAttributeValues::Float32x3(positions)),
        Some(VertexAttributeValues::Float32x3(normals)),
    ) = (
        mesh.attribute(Mesh::ATTRIBUTE_POSITION),
        mesh.attribute(Mesh::ATTRIBUTE_NORMAL),
    ) {
        let lifted: Vec<[f32; 3]> = positions
            .iter()
            .zip(normals)
            .map(|(&p, &n)| (Vec3::from(p) + WIRE_LIFT * Vec3::from(n)).to_array())
            .collect();
        lines.insert_attribute(Mesh::ATTRIBUTE_POSITION, lifted);
    }
    for attribute in [Mesh::ATTRIBUTE_JOINT_INDEX, Mesh::ATTRIBUTE_JOINT_WEIGHT] {
        if let Some(values) = mesh.attribute(attribute) {
            lines.insert_attribute(attribute, values.clone());
        }
    }
    lines.insert_indices(Indices::U32(
        edges.into_iter().flat_map(|(a, b)| [a, b]).collect(),
    ));
    lines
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_enters_a_box_it_points_at_and_misses_one_beside_or_behind_it() {
        let (lo, hi) = (Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0));
        let eye = Vec3::new(0.0, 1.0, 10.0);
        assert_eq!(entered_at(eye, Vec3::NEG_Z, lo, hi), Some(9.0));
        assert_eq!(entered_at(eye, Vec3::new(0.5, 0.0, -1.0), lo, hi), None);
        assert_eq!(entered_at(eye, Vec3::Z, lo, hi), None);
        // From inside, at once.
        assert_eq!(entered_at(Vec3::Y, Vec3::X, lo, hi), Some(0.0));
    }
}
