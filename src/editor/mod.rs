//! The correspondence editor (the paper's Fig. 1 and §3–4.1): a person brings a drawing in,
//! sees the fit over the picture and in 3D, and drags the correspondences along the outline
//! while the character follows in the same frame.
//!
//! It is in two parts. [`CharacterEditingPlugin`] holds the editor's state
//! ([`CharacterEditor`]) and applies [`EditorAction`]s in ordinary systems — each edit kept
//! for undo and redo, the character refitted in place by the plugin's fit session — so a
//! game's own UI, or a test, can drive it without egui. [`PictureCharacterEditorPlugin`]
//! adds the window: egui panels that write those actions ([`panels`], [`overlay`]), the
//! keyboard's shortcuts, and a 3D view of the character, orbiting it or through the
//! picture's matching camera ([`view3d`]).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_picture_character::{editor::{EditorCamera, PictureCharacterEditorPlugin}, prelude::*};
//!
//! fn setup(mut commands: Commands, assets: Res<AssetServer>) {
//!     commands.spawn(PictureCharacterProject(
//!         assets.load("pictures/arms_out/arms_out.picchar.ron"),
//!     ));
//!     commands.spawn(EditorCamera::default());
//!     commands.spawn(DirectionalLight::default());
//! }
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, PictureCharacterPlugins, PictureCharacterEditorPlugin))
//!     .add_systems(Startup, setup)
//!     .run();
//! ```

mod drag;
pub mod edit;
pub mod files;
pub mod history;
pub mod overlay;
pub mod panels;
pub mod view3d;

pub use drag::SNAP_PIXELS;
pub use edit::{Brush, CharacterEditor, EditorAction, PictureJoint, Tool};
pub use files::EditorFiles;
pub use view3d::{EditorCamera, Eye, Shading, View3d};

use crate::plugin::PictureCharacterSystems;
use bevy::{
    asset::io::file::FileAssetReader, prelude::*, transform::TransformSystems,
    window::FileDragAndDrop,
};
use bevy_egui::{
    EguiGlobalSettings, EguiPlugin, EguiPrimaryContextPass, PrimaryEguiContext,
    input::EguiWantsInput,
};

/// The editor's state and the systems that apply its actions, without a window: each frame,
/// before the fitting systems, the fits of the edited character are followed and the
/// actions applied, so an edit is refitted in the frame it is applied; then its project is
/// kept ([`files`]). The files are in the `AssetPlugin`'s folder unless the app inserts
/// its own [`EditorFiles`].
pub struct CharacterEditingPlugin;

/// The editor's systems, in the order they run in `Update`, before the plugin's
/// [`PictureCharacterSystems`].
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct CharacterEditorSystems;

impl Plugin for CharacterEditingPlugin {
    fn build(&self, app: &mut App) {
        if !app.world().contains_resource::<EditorFiles>() {
            let folder = app
                .get_added_plugins::<AssetPlugin>()
                .first()
                .map_or_else(|| "assets".into(), |assets| assets.file_path.clone());
            let files = EditorFiles::in_folder(FileAssetReader::get_base_path().join(folder));
            app.insert_resource(files);
        }
        app.init_resource::<CharacterEditor>()
            .add_message::<EditorAction>()
            .add_systems(
                Update,
                (
                    files::follow_opening,
                    edit::follow_fits,
                    edit::apply_actions,
                    files::apply_file_actions,
                    files::keep_project,
                )
                    .chain()
                    .in_set(CharacterEditorSystems)
                    .before(PictureCharacterSystems),
            );
    }
}

/// The editor in a window: [`CharacterEditingPlugin`], egui's plugin (if the app has not
/// added it), the panels, the shortcuts (Ctrl+Z undoes, Ctrl+Shift+Z or Ctrl+Y redoes,
/// Delete deletes the selected correspondence, Ctrl+S saves; B takes the brush, I the
/// colour picker, Escape the correspondences back, as painting programs have them), files
/// dropped on the window
/// (a BVH is added to the motions, a project or a picture opened) and the 3D view for each
/// [`EditorCamera`].
pub struct PictureCharacterEditorPlugin;

impl Plugin for PictureCharacterEditorPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<EguiPlugin>() {
            app.add_plugins(EguiPlugin::default());
        }
        // The panels have a camera of their own over the whole window: on the first camera
        // (egui's default) they would lay themselves out in the 3D view's viewport.
        app.world_mut()
            .resource_mut::<EguiGlobalSettings>()
            .auto_create_primary_context = false;
        app.add_plugins(CharacterEditingPlugin)
            .init_resource::<View3d>()
            .init_resource::<panels::PanelLayout>()
            .add_systems(
                Startup,
                (skeleton_in_front, panels_camera, view3d::view_materials),
            )
            .add_systems(EguiPrimaryContextPass, panels::editor_panels)
            .add_systems(
                Update,
                (
                    (
                        shortcuts,
                        dropped_files,
                        view3d::pick_joint,
                        view3d::move_on_ground,
                    )
                        .before(CharacterEditorSystems),
                    (
                        view3d::aim_at_character,
                        view3d::orbit,
                        view3d::place_cameras,
                        view3d::shade_character,
                        view3d::wire_character,
                    )
                        .chain()
                        .after(PictureCharacterSystems),
                ),
            )
            // Where the frame's pose is: after the animation and the transforms.
            .add_systems(
                PostUpdate,
                view3d::draw_skeleton.after(TransformSystems::Propagate),
            );
    }
}

/// The camera the panels are drawn by: over the whole window, after the 3D view, clearing
/// nothing.
fn panels_camera(mut commands: Commands) {
    commands.spawn((
        Camera2d,
        Camera {
            order: 1,
            clear_color: ClearColorConfig::None,
            ..default()
        },
        PrimaryEguiContext,
    ));
}

/// The skeleton's lines drawn over the mesh, not hidden inside it.
fn skeleton_in_front(mut gizmos: ResMut<GizmoConfigStore>) {
    gizmos.config_mut::<DefaultGizmoConfigGroup>().0.depth_bias = -1.0;
}

/// The keyboard's shortcuts, unless egui has the keyboard (a text field).
fn shortcuts(
    keys: Res<ButtonInput<KeyCode>>,
    egui: Res<EguiWantsInput>,
    editor: Res<CharacterEditor>,
    mut actions: MessageWriter<EditorAction>,
) {
    if egui.wants_keyboard_input() {
        return;
    }
    let ctrl = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    if ctrl && keys.just_pressed(KeyCode::KeyZ) {
        actions.write(if shift {
            EditorAction::Redo
        } else {
            EditorAction::Undo
        });
    }
    if ctrl && keys.just_pressed(KeyCode::KeyY) {
        actions.write(EditorAction::Redo);
    }
    if ctrl && keys.just_pressed(KeyCode::KeyS) {
        actions.write(EditorAction::Save);
    }
    if let (true, Some(index)) = (keys.just_pressed(KeyCode::Delete), editor.selected) {
        actions.write(EditorAction::Delete(index));
    }
    for (key, tool) in [
        (KeyCode::KeyB, Tool::Paint),
        (KeyCode::KeyI, Tool::PickColour),
        (KeyCode::Escape, Tool::Correspondences),
    ] {
        if !ctrl && keys.just_pressed(key) {
            actions.write(EditorAction::SetTool(tool));
        }
    }
}

/// A file dropped on the window: a BVH is added to the character's motions; a project or a
/// picture in the asset folder is opened.
fn dropped_files(
    mut dropped: MessageReader<FileDragAndDrop>,
    files: Res<EditorFiles>,
    mut actions: MessageWriter<EditorAction>,
) {
    for drop in dropped.read() {
        let FileDragAndDrop::DroppedFile { path_buf, .. } = drop else {
            continue;
        };
        let is_motion = path_buf
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
        actions.write(if is_motion {
            EditorAction::AddMotion(path_buf.clone())
        } else {
            // Refused, and said why, where it is not in the asset folder.
            EditorAction::Open(
                files
                    .asset_path(&path_buf.to_string_lossy())
                    .unwrap_or_else(|_| path_buf.to_string_lossy().into_owned()),
            )
        });
    }
}
