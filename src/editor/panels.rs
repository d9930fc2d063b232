//! The editor's window: on the left the picture with the fit over it ([`Overlay`]), in the
//! middle the character in 3D (the camera's viewport, [`super::view3d`]), and on the right
//! the fit's state and figures, undo and redo, the correspondences, the pose, the parts
//! drawn in front, the brush and the motions. The
//! panels read the editor's state and write [`EditorAction`]s; they change nothing
//! themselves.

use super::edit::{Brush, CharacterEditor, EditorAction, Tool};
use super::files::{EditorFiles, Notice};
use super::overlay::{Overlay, PictureFrame};
use super::view3d::{Eye, Shading, View3d};
use crate::core::{
    body::humanoid::{BodyJoint, Limb, Side},
    compose,
    job::JobStage,
    texture::paint::TexturePaint,
};
use crate::motion::play::PlayMotion;
use crate::plugin::{FitProgress, FitStatus, FittedPictureCharacter, PictureCharacter};
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_egui::{
    EguiContexts, EguiTextureHandle,
    egui::{self, Color32, LayerId, RichText, Ui, UiBuilder},
};

/// The playing clip: its place in the character's clips, time, length and speed.
pub struct Playing {
    pub index: Option<usize>,
    pub seconds: f32,
    pub length: f32,
    pub speed: f32,
    pub looped: bool,
}

/// Where the panels put the picture on screen (egui points: the window's logical pixels),
/// for what points at it from outside egui (a tool, a test that moves the pointer).
#[derive(Resource, Default)]
pub struct PanelLayout {
    pub picture: Option<PictureFrame>,
}

/// Where the panels lay things out: the window, the 3D view's viewport, the picture.
#[derive(SystemParam)]
pub(crate) struct Placement<'w, 's> {
    window: Single<'w, 's, &'static Window, With<PrimaryWindow>>,
    view3d: ResMut<'w, View3d>,
    layout: ResMut<'w, PanelLayout>,
}

/// What the project panel's path field holds.
#[derive(Default)]
pub struct PathField(pub String);

/// The turn the pose slider is being dragged to: each step is fitted in the background as
/// the fits keep up, and the slider shows where it is, not where the last fit was.
#[derive(Default)]
pub struct TurnSlider(pub Option<(BodyJoint, f32)>);

/// What the panels show: the characters' inputs, fits and playing clips, and the files.
#[derive(SystemParam)]
pub(crate) struct Shown<'w, 's> {
    characters: Query<
        'w,
        's,
        (
            &'static PictureCharacter,
            &'static FitStatus,
            Option<&'static FitProgress>,
            Option<&'static FittedPictureCharacter>,
        ),
    >,
    players: Query<
        'w,
        's,
        (
            &'static PlayMotion,
            &'static AnimationPlayer,
            &'static AnimationTransitions,
        ),
    >,
    clips: Res<'w, Assets<AnimationClip>>,
    images: Res<'w, Assets<Image>>,
    files: Res<'w, EditorFiles>,
}

/// The panels, each frame.
pub(crate) fn editor_panels(
    mut contexts: EguiContexts,
    editor: Res<CharacterEditor>,
    mut field: Local<PathField>,
    mut turning: Local<TurnSlider>,
    shown: Shown,
    placement: Placement,
    mut actions: MessageWriter<EditorAction>,
) -> Result {
    let Placement {
        window,
        mut view3d,
        mut layout,
    } = placement;
    let Shown {
        characters,
        players,
        clips,
        images,
        files,
    } = shown;
    let target = editor.target.and_then(|t| characters.get(t).ok());
    // The template's body joints, and which of the fitted skeleton's joints each is.
    let body: Vec<(BodyJoint, usize)> = target
        .and_then(|(.., fitted)| fitted?.fit.body.as_ref())
        .map(|body| body.humanoid().parts())
        .unwrap_or_default();
    let picture = target.map(|(spec, ..)| {
        let size = images
            .get(&spec.picture)
            .map_or(Vec2::ONE, |image| image.size().as_vec2());
        (
            contexts.add_image(EguiTextureHandle::Weak(spec.picture.id())),
            size,
        )
    });
    let playing = target.and_then(|(.., fitted)| fitted).and_then(|fitted| {
        let (play, player, transitions) = players.get(fitted.body).ok()?;
        let active = player.animation(transitions.get_main_animation()?)?;
        Some(Playing {
            index: fitted.clips.iter().position(|(_, c)| *c == play.clip),
            seconds: active.seek_time(),
            length: clips.get(&play.clip).map_or(0.0, |c| c.duration()),
            speed: play.speed,
            looped: play.looped,
        })
    });
    let ctx = contexts.ctx_mut()?;
    let mut root = Ui::new(
        ctx.clone(),
        "picture character editor".into(),
        UiBuilder::new()
            .layer_id(LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );
    let mut done = Vec::new();
    let no_paint = TexturePaint::default();
    let right = egui::Panel::right("editor controls")
        .resizable(true)
        .default_size(280.0)
        .show(&mut root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                project_controls(ui, &files, &mut field, &mut done);
                ui.separator();
                view_controls(ui, &mut view3d);
                ui.separator();
                controls(
                    ui,
                    &editor,
                    target.map(|(_, status, progress, fitted)| (status, progress, fitted)),
                    &playing,
                    &mut done,
                );
                ui.separator();
                let joints: Vec<BodyJoint> = body.iter().map(|&(joint, _)| joint).collect();
                pose_controls(ui, &editor, &joints, &mut turning, &mut done);
                ui.separator();
                part_controls(ui, &editor, !body.is_empty(), &mut done);
                ui.separator();
                paint_controls(ui, &editor, &mut done);
                ui.separator();
                placement_controls(ui, &editor, &mut done);
            });
        })
        .response
        .rect;
    let left = egui::Panel::left("editor picture")
        .resizable(true)
        // Fixed sizes: on the first frames the window's size is not known yet.
        .default_size(560.0)
        .min_size(240.0)
        .show(&mut root, |ui| {
            let (Some(view), Some((texture, size))) = (editor.view(), picture) else {
                ui.centered_and_justified(|ui| ui.label("Waiting for the fit…"));
                return;
            };
            let pins: Vec<(Vec2, String)> = editor
                .correspondences()
                .iter()
                .map(|c| (c.picture, editor.label(c)))
                .collect();
            let overlay = Overlay {
                picture: Some(texture),
                size,
                shapes: &view.shapes,
                pins: &pins,
                selected: editor.selected,
                refused: editor.refused,
                body: &body,
                joint: editor.joint,
                picture_joints: &view.joints,
                tool: editor.tool,
                paint: editor.paint().unwrap_or(&no_paint),
                parts: editor.parts(),
            };
            let (frame, actions) = overlay.show(ui);
            layout.picture = Some(frame);
            done.extend(actions);
        })
        .response
        .rect;
    // The 3D view takes what the panels leave, in physical pixels.
    let scale = window.scale_factor();
    let (lo, hi) = (left.right() * scale, right.left() * scale);
    view3d.viewport = (hi > lo + 1.0)
        .then(|| URect::new(lo as u32, 0, hi as u32, window.physical_height().max(1)));
    actions.write_batch(done);
    Ok(())
}

/// The right panel's top: the project (its path, whether it is saved, unsaved work found
/// beside it), a path field to open, save as or export to, the recent projects, and what
/// the last of those did.
pub fn project_controls(
    ui: &mut Ui,
    files: &EditorFiles,
    field: &mut PathField,
    done: &mut Vec<EditorAction>,
) {
    ui.heading("Project");
    ui.label(match &files.project {
        Some(project) if files.is_unsaved() => format!("{project} (unsaved changes)"),
        Some(project) => project.clone(),
        None => "No project yet.".into(),
    });
    if let Some(recovery) = &files.recovery {
        let age = recovery.written.elapsed().unwrap_or_default().as_secs();
        let age = match age {
            0..60 => format!("{age} s"),
            60..3600 => format!("{} min", age / 60),
            _ => format!("{} h", age / 3600),
        };
        ui.group(|ui| {
            ui.label(
                RichText::new(format!(
                    "Unsaved work from {age} ago was found beside this project."
                ))
                .strong(),
            );
            ui.horizontal(|ui| {
                if ui.button("Recover").clicked() {
                    done.push(EditorAction::Recover);
                }
                if ui.button("Discard").clicked() {
                    done.push(EditorAction::DiscardRecovery);
                }
            });
        });
    }
    if ui
        .add_enabled(files.project.is_some(), egui::Button::new("Save"))
        .on_hover_text("Ctrl+S")
        .clicked()
    {
        done.push(EditorAction::Save);
    }
    ui.add(
        egui::TextEdit::singleline(&mut field.0)
            .hint_text("a path in the asset folder")
            .desired_width(f32::INFINITY),
    );
    ui.horizontal(|ui| {
        let typed = field.0.trim().to_owned();
        let button =
            |ui: &mut Ui, label| ui.add_enabled(!typed.is_empty(), egui::Button::new(label));
        if button(ui, "Open").clicked() {
            done.push(EditorAction::Open(typed.clone()));
        }
        if button(ui, "Save as").clicked() {
            done.push(EditorAction::SaveAs(typed.clone()));
        }
        if button(ui, "Export .glb").clicked() {
            done.push(EditorAction::Export(typed.clone()));
        }
    });
    if !files.recent.is_empty() {
        egui::ComboBox::from_id_salt("recent projects")
            .selected_text("Open a recent project")
            .show_ui(ui, |ui| {
                for project in &files.recent {
                    if ui.selectable_label(false, project).clicked() {
                        done.push(EditorAction::Open(project.clone()));
                    }
                }
            });
    }
    if files.is_opening() {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label("Opening…");
        });
    }
    match &files.notice {
        Some(Notice::Done(done)) => {
            ui.label(done);
        }
        Some(Notice::Failed(why)) => {
            ui.label(RichText::new(why).color(Color32::RED));
        }
        None => {}
    }
}

/// The right panel: the fit's state and figures, undo and redo, the correspondences, the
/// motions. `target` is the edited character's status, its running fit's progress and its
/// fit, `playing` its clip.
pub fn controls(
    ui: &mut Ui,
    editor: &CharacterEditor,
    target: Option<(
        &FitStatus,
        Option<&FitProgress>,
        Option<&FittedPictureCharacter>,
    )>,
    playing: &Option<Playing>,
    done: &mut Vec<EditorAction>,
) {
    ui.heading("Fit");
    match target.map(|(status, ..)| status) {
        None => {
            ui.label("No character yet.");
        }
        Some(FitStatus::Queued) => {
            ui.label("Loading the inputs…");
        }
        Some(FitStatus::Fitting) => {
            let progress = target.and_then(|(_, progress, _)| progress);
            let stage = progress
                .and_then(FitProgress::stage)
                .map_or("starting", JobStage::describe);
            ui.add(
                egui::ProgressBar::new(progress.map_or(0.0, FitProgress::fraction))
                    .text(format!("Fitting: {stage}…"))
                    .animate(true),
            );
        }
        Some(FitStatus::Fitted) => {
            ui.label("Fitted.");
        }
        Some(FitStatus::Settling) => {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("Re-solved; fitting the skin afresh.");
            });
        }
        Some(FitStatus::Refitting) => {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("Fitting the new pose or parts; the fit before stays until then.");
            });
        }
        Some(FitStatus::Failed(_)) => {
            ui.label(
                RichText::new("The last fit failed; the one before stays.").color(Color32::RED),
            );
        }
    }
    if let Some(view) = editor.view() {
        let figures = &view.figures;
        egui::Grid::new("figures").show(ui, |ui| {
            ui.label("IoU");
            ui.label(format!("{:.4}", figures.iou));
            ui.end_row();
            ui.label("IoU the outline allows");
            ui.label(format!("{:.4}", figures.bound_iou));
            ui.end_row();
            ui.label("Folded triangles");
            ui.label(format!(
                "{} ({:.2}%)",
                figures.folded_triangles,
                100.0 * figures.folded_fraction
            ));
            ui.end_row();
            ui.label("Last fit");
            ui.label(format!("{:.1} ms", view.fit_ms));
            ui.end_row();
        });
    }
    if let Some(message) = &editor.message {
        ui.label(RichText::new(message).color(Color32::RED));
    }

    ui.separator();
    ui.horizontal(|ui| {
        ui.heading("Correspondences");
    });
    ui.horizontal(|ui| {
        if ui
            .add_enabled(editor.can_undo(), egui::Button::new("Undo"))
            .on_hover_text("Ctrl+Z")
            .clicked()
        {
            done.push(EditorAction::Undo);
        }
        if ui
            .add_enabled(editor.can_redo(), egui::Button::new("Redo"))
            .on_hover_text("Ctrl+Shift+Z")
            .clicked()
        {
            done.push(EditorAction::Redo);
        }
        if ui
            .button("Auto")
            .on_hover_text(
                "Find the correspondences afresh from the joints found in the outline, in \
                 place of these",
            )
            .clicked()
        {
            done.push(EditorAction::Auto);
        }
    });
    ui.label(
        "Drag a red point along the outline (with Shift, slide the template under it \
         instead; both snap to landmarks); double-click the outline to add one. Drag a ring \
         (a joint of the picture, green as sure of it as the estimate was) to pose the \
         template to it.",
    );
    for (i, c) in editor.correspondences().iter().enumerate() {
        ui.horizontal(|ui| {
            let selected = editor.selected == Some(i);
            if ui.selectable_label(selected, editor.label(c)).clicked() {
                done.push(EditorAction::Select((!selected).then_some(i)));
            }
            if ui.small_button("✖").on_hover_text("Delete").clicked() {
                done.push(EditorAction::Delete(i));
            }
        });
    }

    ui.separator();
    ui.heading("Motion");
    let Some(fitted) = target.and_then(|(.., fitted)| fitted) else {
        return;
    };
    ui.label("Drop a .bvh file on the window to add a motion.");
    for (i, (name, _)) in fitted.clips.iter().enumerate() {
        ui.horizontal(|ui| {
            let current = playing.as_ref().and_then(|p| p.index) == Some(i);
            if ui.selectable_label(current, name).clicked() {
                done.push(EditorAction::Play(i));
            }
            if ui.small_button("✖").on_hover_text("Remove").clicked() {
                done.push(EditorAction::RemoveMotion(i));
            }
        });
    }
    if let Some(playing) = playing {
        ui.horizontal(|ui| {
            let paused = playing.speed == 0.0;
            if ui.button(if paused { "Play" } else { "Pause" }).clicked() {
                done.push(EditorAction::SetSpeed(if paused { 1.0 } else { 0.0 }));
            }
            let mut looped = playing.looped;
            if ui.checkbox(&mut looped, "Loop").changed() {
                done.push(EditorAction::SetLoop(looped));
            }
            let mut speed = playing.speed;
            if ui
                .add(egui::Slider::new(&mut speed, 0.0..=2.0).text("speed"))
                .changed()
            {
                done.push(EditorAction::SetSpeed(speed));
            }
        });
        let length = playing.length.max(f32::EPSILON);
        let mut seconds = playing.seconds % length;
        if ui
            .add(egui::Slider::new(&mut seconds, 0.0..=length).text("s"))
            .changed()
        {
            done.push(EditorAction::Seek(seconds));
        }
    }
}

/// How the 3D view shows the character: textured, in clay or in wireframe, with its
/// skeleton or not, orbited or through the picture's camera. The view's own settings, not
/// edits: nothing to undo.
pub fn view_controls(ui: &mut Ui, view: &mut View3d) {
    ui.heading("View");
    ui.horizontal(|ui| {
        for (shading, label) in [
            (Shading::Textured, "Textured"),
            (Shading::Shaded, "Clay"),
            (Shading::Wireframe, "Wireframe"),
        ] {
            ui.selectable_value(&mut view.shading, shading, label);
        }
        ui.checkbox(&mut view.skeleton, "Skeleton");
    });
    ui.horizontal(|ui| {
        ui.selectable_value(&mut view.eye, Eye::Orbit, "Orbit")
            .on_hover_text("Drag over the view to turn, scroll to come nearer");
        ui.selectable_value(&mut view.eye, Eye::Picture, "Through the picture")
            .on_hover_text("The scene as the picture was drawn: backdrop, props and shadows");
    });
}

/// The pose controls (§3's pose adjustment by hand): the joint picked (from the list, or by
/// a click on it in the picture) and its turn, fitted as the slider is dragged; the joints
/// turned so far. `joints` are the template's body joints.
pub fn pose_controls(
    ui: &mut Ui,
    editor: &CharacterEditor,
    joints: &[BodyJoint],
    slider: &mut TurnSlider,
    done: &mut Vec<EditorAction>,
) {
    ui.heading("Pose");
    let Some(pose) = editor.pose().filter(|_| !joints.is_empty()) else {
        ui.label("A template with a skeleton can be posed here.");
        return;
    };
    ui.label(
        "Pick a joint, here or with a click on the skeleton (in the picture or in 3D), and \
         turn it to the picture's pose: the fit follows the slider.",
    );
    let picked = editor.joint;
    egui::ComboBox::from_id_salt("pose joint")
        .selected_text(picked.map_or("Pick a joint", BodyJoint::describe))
        .show_ui(ui, |ui| {
            for &joint in joints {
                if ui
                    .selectable_label(picked == Some(joint), joint.describe())
                    .clicked()
                {
                    done.push(EditorAction::PickJoint(Some(joint)));
                }
            }
        });
    if let Some(joint) = picked {
        let mut degrees = match slider.0 {
            Some((dragged, degrees)) if dragged == joint => degrees,
            _ => pose.get(joint),
        };
        let response = ui.add(
            egui::Slider::new(&mut degrees, -180.0..=180.0)
                .suffix("°")
                .text("turn"),
        );
        if response.dragged() {
            slider.0 = Some((joint, degrees));
            if response.changed() {
                done.push(EditorAction::Turning { joint, degrees });
            }
        }
        if response.drag_stopped() || (response.changed() && !response.dragged()) {
            slider.0 = None;
            if response.drag_stopped() || degrees != pose.get(joint) {
                done.push(EditorAction::Turn { joint, degrees });
            }
        }
        if ui
            .add_enabled(pose.get(joint) != 0.0, egui::Button::new("Straighten"))
            .on_hover_text("Take this joint's turn away")
            .clicked()
        {
            done.push(EditorAction::Turn {
                joint,
                degrees: 0.0,
            });
        }
    }
    for (&joint, &degrees) in &pose.0 {
        ui.label(format!("{}: {degrees:+.0}°", joint.describe()));
    }
}

/// The limbs a part drawn in front can be marked as.
const PART_LIMBS: [Limb; 5] = [
    Limb::Arm(Side::Left),
    Limb::Arm(Side::Right),
    Limb::Leg(Side::Left),
    Limb::Leg(Side::Right),
    Limb::Head,
];

/// The parts drawn in front of the body (§3: an arm across the chest): each limb marked so
/// far (by a mask or the brush), with a button to take it away, and a brush to mark one.
/// `humanoid` is whether the template has the body plan parts are limbs of.
pub fn part_controls(
    ui: &mut Ui,
    editor: &CharacterEditor,
    humanoid: bool,
    done: &mut Vec<EditorAction>,
) {
    ui.heading("Parts in front");
    if !humanoid || editor.edited().is_none() {
        ui.label("A template with a humanoid skeleton can have parts marked here.");
        return;
    }
    ui.label(
        "Where a limb is drawn in front of the body, mark it with the brush: it is fitted to \
         the outline of what is marked, the body to its own.",
    );
    ui.horizontal_wrapped(|ui| {
        for limb in PART_LIMBS {
            let marking = editor.tool == Tool::MarkPart(limb);
            if ui.selectable_label(marking, limb.describe()).clicked() {
                done.push(EditorAction::SetTool(match marking {
                    true => Tool::Correspondences,
                    false => Tool::MarkPart(limb),
                }));
            }
        }
    });
    for part in editor.parts() {
        ui.horizontal(|ui| {
            let strokes = match part.strokes.0.len() {
                1 => "1 stroke".to_owned(),
                n => format!("{n} strokes"),
            };
            let marked = match (&part.mask, part.strokes.is_empty()) {
                (Some(_), true) => "a mask".to_owned(),
                (Some(_), false) => format!("a mask and {strokes}"),
                (None, _) => strokes,
            };
            ui.label(format!("{}: {marked}", part.limb.describe()));
            if ui.small_button("✖").on_hover_text("Take it away").clicked() {
                done.push(EditorAction::RemovePart(part.limb));
            }
        });
    }
}

/// What the placement controls call a model of the scene.
fn model_name(model: compose::SceneModel) -> String {
    match model {
        compose::SceneModel::Character => "Character".into(),
        compose::SceneModel::Companion(i) => format!("Companion {}", i + 1),
        compose::SceneModel::Prop(i) => format!("Prop {}", i + 1),
    }
}

/// Where a model of the scene stands (the character, or, in a picture of several, the one
/// picked): moved along the ground, turned and scaled about its feet, each dragged (the
/// model moves as the value does, one step to undo) or typed; and back where the picture put
/// it.
pub fn placement_controls(ui: &mut Ui, editor: &CharacterEditor, done: &mut Vec<EditorAction>) {
    ui.heading("Placement");
    let (Some(placement), Some(placements)) = (editor.placement(), editor.placements()) else {
        return;
    };
    let model = editor.model;
    if placements.models().nth(1).is_some() {
        // A picture of several models: which one the controls (and a Shift-drag off every
        // model) move; a Shift-drag on one picks it.
        ui.horizontal_wrapped(|ui| {
            for each in placements.models() {
                if ui
                    .selectable_label(each == model, model_name(each))
                    .clicked()
                {
                    done.push(EditorAction::PickModel(each));
                }
            }
        });
    }
    ui.label("Move, turn and scale it in its scene (Shift and a drag in the 3D view moves what is under the pointer); the fit stays as it is.");
    let mut placed = placement;
    let (across, toward) = &mut placed.offset;
    let fields: [(&mut f32, &str, &str, f64); 4] = [
        (across, "right", " m", 0.01),
        (toward, "toward you", " m", 0.01),
        (&mut placed.turn, "turn", "°", 1.0),
        (&mut placed.scale, "scale", "×", 0.01),
    ];
    let mut asked = None;
    for (value, name, unit, speed) in fields {
        ui.horizontal(|ui| {
            let mut field = egui::DragValue::new(value).speed(speed).suffix(unit);
            if name == "scale" {
                field = field.range(0.05..=20.0);
            }
            let response = ui.add(field);
            ui.label(name);
            if response.dragged() && response.changed() {
                asked = Some(true);
            } else if response.drag_stopped() || response.changed() {
                asked = Some(false);
            }
        });
    }
    match asked {
        Some(true) => done.push(EditorAction::Placing(model, placed)),
        Some(false) => done.push(EditorAction::Place(model, placed)),
        None => {}
    }
    if ui
        .add_enabled(!placement.is_as_drawn(), egui::Button::new("As drawn"))
        .on_hover_text("Stand it where the picture put it")
        .clicked()
    {
        done.push(EditorAction::Place(model, compose::Placement::default()));
    }
}

/// The brush (§4.5's touch-up by hand): what a drag on the picture does (edit the
/// correspondences, paint, or take a colour from the picture), the brush's colour and
/// radius, and how many strokes are painted.
pub fn paint_controls(ui: &mut Ui, editor: &CharacterEditor, done: &mut Vec<EditorAction>) {
    ui.heading("Texture");
    let Some(paint) = editor.paint() else {
        return;
    };
    ui.horizontal(|ui| {
        for (tool, label, key) in [
            (Tool::Correspondences, "Correspondences", "Escape"),
            (Tool::Paint, "Brush", "B"),
            (Tool::PickColour, "Pick colour", "I"),
        ] {
            if ui
                .selectable_label(editor.tool == tool, label)
                .on_hover_text(key)
                .clicked()
            {
                done.push(EditorAction::SetTool(tool));
            }
        }
    });
    let Brush { radius, colour } = editor.brush;
    let [r, g, b, a] = colour;
    let mut ink = Color32::from_rgba_unmultiplied(r, g, b, a);
    let mut size = radius;
    ui.horizontal(|ui| {
        let picked = egui::color_picker::color_edit_button_srgba(
            ui,
            &mut ink,
            egui::color_picker::Alpha::OnlyBlend,
        );
        let sized = ui.add(
            egui::Slider::new(&mut size, 0.5..=40.0)
                .logarithmic(true)
                .suffix(" px")
                .text("radius"),
        );
        if picked.changed() || sized.changed() {
            done.push(EditorAction::SetBrush(Brush {
                radius: size,
                colour: ink.to_srgba_unmultiplied(),
            }));
        }
    });
    ui.label(match editor.tool {
        Tool::Paint => "Drag on the picture to paint; the 3D character shows it at once.",
        Tool::MarkPart(_) => {
            "Drag over the part in the picture to mark it; it is fitted when \
                              each stroke ends."
        }
        Tool::PickColour => "Click the picture to take its colour.",
        Tool::Correspondences => "Pick the brush to paint on the character's texture.",
    });
    if !paint.is_empty() {
        ui.label(format!(
            "{} strokes painted (Undo takes them back).",
            paint.0.len()
        ));
    }
}
