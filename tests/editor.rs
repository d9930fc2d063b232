//! The editor as a person uses it. Its actions on a fitted, walking character: each step of
//! a drag refits it in the frame of the step, along the way the drag went; undo restores
//! the fit bit for bit; a drag that would cross another correspondence is refused, says why
//! and changes nothing; deleting and adding correspondences; the joints and the playing
//! motion survive it all; a joint turned by hand fits it afresh on the turned template, a
//! stroke of the brush repaints its texture in the stroke's frames, a correspondence's
//! template end slides along the silhouette, both ends snap to landmarks, and undo restores
//! each. Its egui overlay and panels, driven by pointer events (egui_kittest): a
//! press and a drag on a correspondence give the drag's actions, pressing "Undo" after a
//! deletion restores the correspondence, and "Straighten" takes a joint's turn away.

use crate::common::asset_dir;
use crate::plugin_fit::{Seen, app_with, cutout_character, load, update_until, walk_elapsed};
use bevy::{animation::RepeatAnimation, asset::AssetPath, mesh::VertexAttributeValues, prelude::*};
use bevy_egui::egui;
use bevy_picture_character::{
    core::{
        Correspondence, CorrespondenceSource, TemplatePoint,
        body::humanoid::{BodyJoint, Side},
        compose::{Placement, SceneModel},
        overlay::OverlayShapes,
        texture::paint::TexturePaint,
    },
    defaults::paths,
    editor::{
        Brush, CharacterEditingPlugin, CharacterEditor, EditorAction, PictureJoint, Tool,
        overlay::{Overlay, PictureFrame},
        panels::{TurnSlider, controls, placement_controls, pose_controls},
    },
    plugin::{
        AnnotatedJoints, CorrespondenceSet, FitStatus, FittedPictureCharacter, ListedInputs,
        PictureCharacter, PictureCharacterProject, project::project_text,
    },
};
use egui_kittest::{Harness, kittest::Queryable};

/// An app with the editor's state and actions, and the arms-out cut-out fitted by its
/// joints, walking, adopted by the editor (fitted again to its own correspondences).
fn editing_app() -> (App, Entity) {
    let mut app = app_with(&asset_dir(), |app| {
        app.add_plugins(CharacterEditingPlugin);
    });
    let spec = cutout_character(&app, paths::CHARACTERS[0]).with_motion(load(&app, paths::WALK));
    let entity = app.world_mut().spawn(spec).id();
    assert!(update_until(&mut app, |w| {
        w.resource::<Seen>().fitted.len() == 2
    }));
    assert!(matches!(
        app.world().get::<FitStatus>(entity),
        Some(FitStatus::Fitted)
    ));
    (app, entity)
}

pub(crate) fn fitted(app: &App, entity: Entity) -> FittedPictureCharacter {
    app.world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .clone()
}

pub(crate) fn mesh_positions(app: &App, entity: Entity) -> Vec<[f32; 3]> {
    let handle = fitted(app, entity).mesh;
    let mesh = app.world().resource::<Assets<Mesh>>().get(&handle).unwrap();
    match mesh.attribute(Mesh::ATTRIBUTE_POSITION) {
        Some(VertexAttributeValues::Float32x3(p)) => p.clone(),
        _ => panic!("the mesh's positions"),
    }
}

/// Two fits are the same, bit for bit: the same pairs pinned, the same posed template, the
/// same fitted mesh and skeleton.
pub(crate) fn assert_same_fit(a: &FittedPictureCharacter, b: &FittedPictureCharacter) {
    assert_eq!(a.fit.pinned, b.fit.pinned);
    assert_eq!(a.fit.posed.mesh.positions, b.fit.posed.mesh.positions);
    assert_eq!(a.fit.model.mesh.positions, b.fit.model.mesh.positions);
    let joints =
        |f: &FittedPictureCharacter| f.fit.model.skeleton.as_ref().map(|s| s.rest_positions());
    assert_eq!(joints(a), joints(b));
}

pub(crate) fn editor(app: &App) -> &CharacterEditor {
    app.world().resource::<CharacterEditor>()
}

/// Applies `action` in one frame.
pub(crate) fn act(app: &mut App, action: EditorAction) {
    app.world_mut().write_message(action);
    app.update();
}

/// Applies `action`, which fits `entity` afresh in the background (a turn, a part marked):
/// the frame it is applied in does not wait for the fit (the one before stays in place, and
/// the status says it is refitting), and the frames after take the new fit in, the editor
/// following it.
pub(crate) fn act_in_background(app: &mut App, entity: Entity, action: EditorAction) {
    let before = mesh_positions(app, entity);
    act(app, action);
    assert!(matches!(
        app.world().get::<FitStatus>(entity),
        Some(FitStatus::Refitting)
    ));
    assert_eq!(
        mesh_positions(app, entity),
        before,
        "the frame did not wait"
    );
    settle(app, entity);
}

/// Updates until `entity`'s fits in the background have landed (or failed), and once more
/// for the editor to follow the last.
pub(crate) fn settle(app: &mut App, entity: Entity) {
    assert!(update_until(app, |w| w
        .get::<FitStatus>(entity)
        .is_some_and(FitStatus::is_settled)));
    app.update();
}

/// The picture point `along` pixels along the contour from correspondence `index`.
fn along_contour(app: &App, entity: Entity, index: usize, along: f32) -> Vec2 {
    let fit = fitted(app, entity).fit;
    let at = editor(app).correspondences()[index].picture;
    fit.contour.point_at(fit.contour.arc_position(at) + along)
}

/// Where the fit put correspondence `c`'s vertex, in picture pixels.
fn pinned_at(app: &App, entity: Entity, c: &Correspondence) -> Vec2 {
    let fit = fitted(app, entity).fit;
    let bevy_picture_character::core::TemplatePoint::Vertex(vertex) = c.template else {
        panic!("the editor keeps vertex pairs");
    };
    fit.pinned
        .iter()
        .find(|(v, _)| *v == vertex)
        .map(|&(_, at)| at)
        .expect("the correspondence is used")
}

#[test]
fn a_drag_refits_the_character_in_each_frame_and_undo_restores_it_exactly() {
    let (mut app, entity) = editing_app();
    let before = fitted(&app, entity);
    let positions_before = mesh_positions(&app, entity);
    let pairs_before = editor(&app).correspondences().to_vec();
    assert_eq!(pairs_before.len(), before.fit.pinned.len());
    assert!(pairs_before.len() >= 10, "{} pairs", pairs_before.len());
    let played = walk_elapsed(app.world_mut(), before.body).unwrap();

    // The head's top dragged 12 px along the outline, in four steps.
    let head = editor(&app)
        .index_of("head_top")
        .expect("a correspondence at the head's top");
    act(&mut app, EditorAction::BeginDrag(head));
    let mut last = positions_before.clone();
    for step in 1..=4 {
        let to = along_contour(&app, entity, head, 3.0);
        act(&mut app, EditorAction::DragTo { index: head, to });
        assert_eq!(editor(&app).message, None);
        let c = editor(&app).correspondences()[head];
        assert!(c.picture.distance(to) < 0.5, "step {step}: {c:?} for {to}");
        // Refitted in the frame of the step: the head's top is where the drag took it.
        assert!(
            pinned_at(&app, entity, &c).distance(to) < 0.5,
            "step {step}"
        );
        let now = mesh_positions(&app, entity);
        assert_ne!(now, last, "step {step} moved the mesh");
        last = now;
    }
    // Each step re-solved.
    let timings = fitted(&app, entity).fit.timings;
    assert_eq!(
        (timings.contour, timings.factor),
        (0.0, 0.0),
        "re-solves only"
    );
    act(&mut app, EditorAction::EndDrag);
    // Where it ended, the skin is fitted afresh (its holds chosen anew), the outline kept.
    let dragged = fitted(&app, entity);
    let timings = dragged.fit.timings;
    assert_eq!(timings.contour, 0.0);
    assert!(timings.factor > 0.0, "settled");
    let last = mesh_positions(&app, entity);
    // The mesh moved the way the drag went: the vertex at the head's top went along the
    // outline from where it was, and the drag moved it about 12 px.
    let c = editor(&app).correspondences()[head];
    let moved = pinned_at(&app, entity, &c).distance(pairs_before[head].picture);
    assert!((8.0..=13.0).contains(&moved), "moved {moved} px");
    assert!(editor(&app).can_undo());

    // One undo restores the whole drag, bit for bit.
    act(&mut app, EditorAction::Undo);
    assert_eq!(editor(&app).correspondences(), pairs_before);
    assert_eq!(mesh_positions(&app, entity), positions_before);
    let undone = fitted(&app, entity);
    assert_same_fit(&undone, &before);
    // Redo makes it again.
    act(&mut app, EditorAction::Redo);
    assert_eq!(mesh_positions(&app, entity), last);

    // The same entities throughout, and the motion played on.
    assert_eq!((undone.body, &undone.joints), (before.body, &before.joints));
    assert!(
        before
            .joints
            .iter()
            .all(|&j| app.world().get_entity(j).is_ok())
    );
    let playing = walk_elapsed(app.world_mut(), before.body).unwrap();
    assert!(playing > played, "{playing} after {played}");
}

/// The fit's posed template's bone from `joint` to `to`, in the view's plane.
fn bone(fitted: &FittedPictureCharacter, joint: BodyJoint, to: BodyJoint) -> Vec2 {
    let fit = &fitted.fit;
    let humanoid = fit.body.as_ref().unwrap().humanoid();
    let joints = fit.posed.skeleton.as_ref().unwrap().rest_positions();
    (joints[humanoid.joint(to)] - joints[humanoid.joint(joint)]).truncate()
}

#[test]
fn turning_a_joint_refits_on_the_turned_template_and_undo_restores_the_fit_exactly() {
    let (mut app, entity) = editing_app();
    let before = fitted(&app, entity);
    let positions_before = mesh_positions(&app, entity);
    let pairs_before = editor(&app).correspondences().to_vec();
    let played = walk_elapsed(app.world_mut(), before.body).unwrap();
    let (elbow, wrist) = (BodyJoint::LowerArm(Side::Left), BodyJoint::Hand(Side::Left));

    let turn = EditorAction::Turn {
        joint: elbow,
        degrees: 25.0,
    };
    act_in_background(&mut app, entity, turn);
    assert_eq!(editor(&app).message, None);
    assert_eq!(editor(&app).pose().map(|p| p.get(elbow)), Some(25.0));
    assert_eq!(editor(&app).joint, Some(elbow));
    let turned = fitted(&app, entity);
    // The template's forearm turned 25° counter-clockwise as the picture shows it (y down).
    let angle = bone(&before, elbow, wrist)
        .angle_to(bone(&turned, elbow, wrist))
        .to_degrees();
    assert!((angle - 25.0).abs() < 0.01, "turned {angle}°");
    let upper = BodyJoint::UpperArm(Side::Left);
    assert_eq!(bone(&turned, upper, elbow), bone(&before, upper, elbow));
    // Fitted afresh to the same outline: every pair on the new outline, the fit still good.
    let positions_turned = mesh_positions(&app, entity);
    assert_ne!(positions_turned, positions_before);
    let pairs = editor(&app).correspondences().to_vec();
    assert_eq!(turned.fit.pinned.len(), pairs.len());
    assert!(
        pairs.len() + 2 >= pairs_before.len(),
        "{} pairs",
        pairs.len()
    );
    let iou = editor(&app).view().unwrap().figures.iou;
    assert!(iou > 0.9, "IoU {iou}");
    assert!(files_unsaved_text(&app, entity).contains("pose: {"));

    // One undo restores the pose, the pairs and the fit, bit for bit; redo turns it again.
    act_in_background(&mut app, entity, EditorAction::Undo);
    assert_eq!(editor(&app).pose().map(|p| p.is_empty()), Some(true));
    assert_eq!(editor(&app).correspondences(), pairs_before);
    assert_eq!(mesh_positions(&app, entity), positions_before);
    let undone = fitted(&app, entity);
    assert_same_fit(&undone, &before);
    act_in_background(&mut app, entity, EditorAction::Redo);
    assert_eq!(editor(&app).correspondences(), pairs);
    assert_eq!(mesh_positions(&app, entity), positions_turned);

    // The same entities throughout, and the motion played on.
    assert_eq!((undone.body, &undone.joints), (before.body, &before.joints));
    let playing = walk_elapsed(app.world_mut(), before.body).unwrap();
    assert!(playing > played, "{playing} after {played}");
}

/// The character's project as the editor would save it now.
fn files_unsaved_text(app: &App, entity: Entity) -> String {
    let spec = app.world().get::<PictureCharacter>(entity).unwrap();
    let at = AssetPath::from("pictures/arms_out/turned.picchar.ron");
    let listed = ListedInputs {
        pairs: app.world().resource::<Assets<CorrespondenceSet>>(),
        joints: app.world().resource::<Assets<AnnotatedJoints>>(),
    };
    project_text(spec, Some(editor(app).correspondences()), &listed, &at).unwrap()
}

/// A turn dragged on the slider is fitted as it goes: each step waits for the fit before it
/// to land (none piles up beside it), the last step's fit lands last, and the whole drag is
/// one step to undo.
#[test]
fn a_dragged_turn_is_fitted_as_it_goes_and_undone_in_one_step() {
    let (mut app, entity) = editing_app();
    let before = fitted(&app, entity);
    let (elbow, wrist) = (BodyJoint::LowerArm(Side::Left), BodyJoint::Hand(Side::Left));
    let fits = |app: &App| app.world().resource::<Seen>().fitted.len();
    let fits_before = fits(&app);
    for degrees in [5.0, 10.0, 15.0, 20.0] {
        act(
            &mut app,
            EditorAction::Turning {
                joint: elbow,
                degrees,
            },
        );
        assert!(matches!(
            app.world().get::<FitStatus>(entity),
            Some(FitStatus::Refitting)
        ));
    }
    // Let go where the last step was.
    let end = EditorAction::Turn {
        joint: elbow,
        degrees: 20.0,
    };
    act(&mut app, end);
    settle(&mut app, entity);
    assert_eq!(editor(&app).message, None);
    // The first step's fit, and the last's (those between gave way to it).
    let landed = fits(&app) - fits_before;
    assert!((2..=4).contains(&landed), "{landed} fits landed");
    let angle = bone(&before, elbow, wrist)
        .angle_to(bone(&fitted(&app, entity), elbow, wrist))
        .to_degrees();
    assert!((angle - 20.0).abs() < 0.01, "turned {angle}°");
    act_in_background(&mut app, entity, EditorAction::Undo);
    assert_eq!(editor(&app).pose().map(|p| p.is_empty()), Some(true));
    assert!(!editor(&app).can_undo());
    assert_same_fit(&fitted(&app, entity), &before);
}

#[test]
fn straightening_the_picked_joint_in_the_pose_panel_takes_its_turn_away() {
    let (mut app, entity) = editing_app();
    let knee = BodyJoint::LowerLeg(Side::Right);
    let turn = EditorAction::Turn {
        joint: knee,
        degrees: -10.0,
    };
    act_in_background(&mut app, entity, turn);
    let turned = mesh_positions(&app, entity);
    let mut actions = Vec::new();
    {
        let world = app.world();
        let editor = world.resource::<CharacterEditor>();
        let fitted = world.get::<FittedPictureCharacter>(entity).unwrap();
        let humanoid = fitted.fit.body.as_ref().unwrap().humanoid();
        let joints: Vec<BodyJoint> = humanoid.parts().into_iter().map(|(j, _)| j).collect();
        let mut slider = TurnSlider::default();
        let mut harness = Harness::new_ui_state(
            |ui, done: &mut Vec<EditorAction>| {
                pose_controls(ui, editor, &joints, &mut slider, done)
            },
            Vec::new(),
        );
        // The joint's turn is listed.
        harness.get_by_label(&format!("{}: -10°", knee.describe()));
        harness.get_by_label("Straighten").click();
        harness.run();
        actions.extend(harness.state().iter().cloned());
    }
    assert_eq!(
        actions,
        [EditorAction::Turn {
            joint: knee,
            degrees: 0.0
        }]
    );
    for action in actions {
        act_in_background(&mut app, entity, action);
    }
    assert_eq!(editor(&app).pose().map(|p| p.is_empty()), Some(true));
    assert_ne!(mesh_positions(&app, entity), turned);
}

#[test]
fn a_dragged_placement_moves_the_character_unfitted_is_saved_and_undone_in_one_step() {
    let (mut app, entity) = editing_app();
    let before = fitted(&app, entity);
    let fits = |app: &App| app.world().resource::<Seen>().fitted.len();
    let fits_before = fits(&app);
    let body = |app: &App| *app.world().get::<Transform>(before.body).unwrap();
    for step in 1..=3 {
        let placing = Placement {
            offset: (0.1 * step as f32, 0.0),
            ..Placement::default()
        };
        act(
            &mut app,
            EditorAction::Placing(SceneModel::Character, placing),
        );
        let moved = body(&app).translation.x;
        assert!(
            (moved - 0.1 * step as f32).abs() < 1e-5,
            "step {step}: {moved}"
        );
    }
    let placed = Placement {
        offset: (0.3, -0.5),
        turn: 45.0,
        scale: 1.0,
    };
    act(&mut app, EditorAction::Place(SceneModel::Character, placed));
    assert_eq!(editor(&app).placement(), Some(placed));
    let world = app.world();
    assert_eq!(
        world.get::<PictureCharacter>(entity).unwrap().placement,
        placed
    );
    assert!(matches!(
        world.get::<FitStatus>(entity),
        Some(FitStatus::Fitted)
    ));
    assert_eq!(fits(&app), fits_before, "moved, not fitted");
    assert_same_fit(&fitted(&app, entity), &before);
    // The project says where it stands.
    assert!(files_unsaved_text(&app, entity).contains("turn: 45.0"));
    // The drag and its end, one step back.
    act(&mut app, EditorAction::Undo);
    assert_eq!(editor(&app).placement(), Some(Placement::default()));
    assert!(body(&app).to_matrix().abs_diff_eq(Mat4::IDENTITY, 1e-5));
    assert!(!editor(&app).can_undo());

    // The panel's "As drawn" puts it back where the picture put it.
    act(&mut app, EditorAction::Redo);
    let mut harness = Harness::new_ui_state(
        |ui, done: &mut Vec<EditorAction>| {
            placement_controls(ui, app.world().resource::<CharacterEditor>(), done)
        },
        Vec::new(),
    );
    harness.get_by_label("As drawn").click();
    harness.run();
    assert_eq!(
        harness.state().as_slice(),
        [EditorAction::Place(
            SceneModel::Character,
            Placement::default()
        )]
    );
}

/// In the room with two characters, the placement controls pick the friend or the books as
/// well as the character: each is moved alone, unfitted, kept in the project, and undone.
#[test]
fn the_placement_controls_move_each_model_of_a_picture_alone() {
    let mut app = app_with(&asset_dir(), |app| {
        app.add_plugins(CharacterEditingPlugin);
    });
    let project = load(&app, paths::ROOM_PAIR_PROJECT);
    let entity = app.world_mut().spawn(PictureCharacterProject(project)).id();
    assert!(update_until(&mut app, |w| {
        let fitted = matches!(w.get::<FitStatus>(entity), Some(FitStatus::Fitted));
        fitted && w.resource::<CharacterEditor>().placements().is_some()
    }));
    let scene = fitted(&app, entity);
    let fits_before = app.world().resource::<Seen>().fitted.len();
    let at = |app: &App, e: Entity| *app.world().get::<Transform>(e).unwrap();
    let (books, friend, body) = (scene.props[0], scene.companions[0].body, scene.body);
    let (books_before, friend_before, body_before) =
        (at(&app, books), at(&app, friend), at(&app, body));

    // The panel lists the three and picks one.
    let mut harness = Harness::new_ui_state(
        |ui, done: &mut Vec<EditorAction>| {
            placement_controls(ui, app.world().resource::<CharacterEditor>(), done)
        },
        Vec::new(),
    );
    harness.get_by_label("Prop 1").click();
    harness.run();
    assert_eq!(
        harness.state().as_slice(),
        [EditorAction::PickModel(SceneModel::Prop(0))]
    );
    drop(harness);

    let moved = Placement {
        offset: (0.4, 0.0),
        ..Placement::default()
    };
    act(&mut app, EditorAction::Place(SceneModel::Prop(0), moved));
    assert_eq!(editor(&app).model, SceneModel::Prop(0));
    assert_eq!(editor(&app).placement(), Some(moved));
    let turned = Placement {
        turn: 30.0,
        ..Placement::default()
    };
    act(
        &mut app,
        EditorAction::Place(SceneModel::Companion(0), turned),
    );
    let books_now = at(&app, books).translation;
    assert!(
        books_now.abs_diff_eq(books_before.translation + Vec3::X * 0.4, 1e-4),
        "{} → {books_now}",
        books_before.translation
    );
    let friend_now = at(&app, friend);
    let turn = friend_now.rotation * friend_before.rotation.inverse();
    assert!(
        (turn.to_axis_angle().1.to_degrees() - 30.0).abs() < 0.1,
        "{turn}"
    );
    assert_eq!(at(&app, body), body_before, "the character stays");
    let world = app.world();
    let spec = world.get::<PictureCharacter>(entity).unwrap();
    assert_eq!(spec.props[0].placement, moved);
    assert_eq!(spec.companions[0].placement, turned);
    assert_eq!(
        world.resource::<Seen>().fitted.len(),
        fits_before,
        "moved, not fitted"
    );
    // Each move one step back.
    act(&mut app, EditorAction::Undo);
    assert_eq!(at(&app, friend), friend_before);
    act(&mut app, EditorAction::Undo);
    assert!(
        at(&app, books)
            .translation
            .abs_diff_eq(books_before.translation, 1e-5)
    );
}

/// The character's texture as the frame draws it.
pub(crate) fn texture(app: &App, entity: Entity) -> image::RgbaImage {
    let handle = fitted(app, entity).texture;
    let image = app
        .world()
        .resource::<Assets<Image>>()
        .get(&handle)
        .unwrap();
    image.clone().try_into_dynamic().unwrap().to_rgba8()
}

#[test]
fn a_stroke_of_the_brush_repaints_the_texture_in_its_frame_and_undo_takes_it_back() {
    let (mut app, entity) = editing_app();
    let before = texture(&app, entity);
    let positions = mesh_positions(&app, entity);
    // Down the middle of the character, from its chest.
    let contour = fitted(&app, entity).fit.contour.clone();
    let (lo, hi) = contour.points.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let start = Vec2::new((lo.x + hi.x) / 2.0, lo.y + 0.4 * (hi.y - lo.y));
    // The brush takes the picture's colour where it is picked.
    act(&mut app, EditorAction::SetTool(Tool::PickColour));
    act(&mut app, EditorAction::PickColour { at: start });
    let spec = app.world().get::<PictureCharacter>(entity).unwrap();
    let picture = app
        .world()
        .resource::<Assets<Image>>()
        .get(&spec.picture)
        .unwrap();
    let picked = picture
        .clone()
        .try_into_dynamic()
        .unwrap()
        .to_rgba8()
        .get_pixel(start.x as u32, start.y as u32)
        .0;
    assert_eq!(editor(&app).brush.colour[..3], picked[..3]);
    assert_eq!(editor(&app).tool, Tool::Paint);

    let red = [250, 10, 10, 255];
    act(
        &mut app,
        EditorAction::SetBrush(Brush {
            radius: 5.0,
            colour: red,
        }),
    );
    act(&mut app, EditorAction::BeginStroke { at: start });
    let dab = texture(&app, entity);
    let painted = |image: &image::RgbaImage| image.pixels().filter(|p| p.0 == red).count();
    // A disc of radius 5: about 80 pixels, in the frame of the press.
    assert!((60..=100).contains(&painted(&dab)), "{}", painted(&dab));
    act(
        &mut app,
        EditorAction::StrokeTo {
            at: start + Vec2::new(0.0, 30.0),
        },
    );
    let stroke = texture(&app, entity);
    // And the capsule down 30 px with the next step: about 80 + 300.
    assert!(
        (330..=430).contains(&painted(&stroke)),
        "{}",
        painted(&stroke)
    );
    // Nothing but the stroke changed, and the fit did not move.
    let changed: Vec<(u32, u32)> = before
        .enumerate_pixels()
        .filter(|&(x, y, p)| stroke.get_pixel(x, y) != p)
        .map(|(x, y, _)| (x, y))
        .collect();
    let (xs, ys): (Vec<u32>, Vec<u32>) = changed.iter().copied().unzip();
    let width = xs.iter().max().unwrap() - xs.iter().min().unwrap() + 1;
    let height = ys.iter().max().unwrap() - ys.iter().min().unwrap() + 1;
    assert!(
        (10..=12).contains(&width) && (40..=42).contains(&height),
        "{width}×{height}"
    );
    assert_eq!(mesh_positions(&app, entity), positions);
    act(&mut app, EditorAction::EndStroke);
    let strokes = editor(&app).paint().unwrap().0.clone();
    assert_eq!(strokes.len(), 1);
    assert_eq!(strokes[0].points.len(), 2);
    assert!(files_unsaved_text(&app, entity).contains("paint: ["));

    // The whole stroke is one step: undone, the texture is the picture's again, bit for bit.
    act(&mut app, EditorAction::Undo);
    assert_eq!(texture(&app, entity), before);
    assert_eq!(editor(&app).paint().map(|p| p.is_empty()), Some(true));
    act(&mut app, EditorAction::Redo);
    assert_eq!(texture(&app, entity), stroke);
}

#[test]
fn a_template_end_slides_along_the_silhouette_and_both_ends_snap_to_landmarks() {
    let (mut app, entity) = editing_app();
    let before = fitted(&app, entity);
    let pairs = editor(&app).correspondences().to_vec();
    let head = editor(&app).index_of("head_top").unwrap();
    let TemplatePoint::Vertex(landmark) = pairs[head].template else {
        panic!("the editor keeps vertex pairs");
    };
    let silhouette = &before.fit.silhouette.vertices;
    let placed = |k: usize| before.fit.silhouette_targets[k % silhouette.len()];
    let at = silhouette.iter().position(|&v| v == landmark).unwrap();
    let picture = pairs[head].picture;

    // Slid six silhouette vertices along: that vertex of the template goes to the head's top.
    act(&mut app, EditorAction::BeginDrag(head));
    let slide = |index, to| EditorAction::SlideTemplate { index, to };
    act(&mut app, slide(head, placed(at + 6) + Vec2::splat(0.3)));
    let slid = editor(&app).correspondences()[head];
    let six_along = silhouette[(at + 6) % silhouette.len()];
    assert_eq!(slid, Correspondence::vertex(six_along, picture));
    assert!(pinned_at(&app, entity, &slid).distance(picture) < 0.5);
    assert_ne!(
        fitted(&app, entity).fit.model.mesh.positions,
        before.fit.model.mesh.positions
    );
    // A few pixels from the landmark it began on, it is not held there.
    let near = placed(at) + (placed(at + 6) - placed(at)).normalize() * 4.0;
    let nearest = |to: Vec2| {
        (0..silhouette.len())
            .min_by(|&a, &b| placed(a).distance(to).total_cmp(&placed(b).distance(to)))
            .map(|k| silhouette[k])
            .unwrap()
    };
    assert_ne!(
        nearest(near),
        landmark,
        "a vertex nearer than the landmark's"
    );
    act(&mut app, slide(head, near));
    assert_eq!(
        editor(&app).correspondences()[head].template,
        TemplatePoint::Vertex(nearest(near))
    );
    act(&mut app, EditorAction::EndDrag);
    act(&mut app, EditorAction::Undo);
    assert_eq!(editor(&app).correspondences(), pairs);
    assert_same_fit(&fitted(&app, entity), &before);

    // Another correspondence, added beside the head's top once its own is deleted, snaps to
    // its landmarks: on the template and in the picture (where its joints mark it).
    let contour = before.fit.contour.clone();
    let along = |d: f32| contour.point_at(contour.arc_position(picture) + d);
    act(&mut app, EditorAction::Delete(head));
    act(&mut app, EditorAction::Add { at: along(15.0) });
    let added = editor(&app).correspondences().len() - 1;
    assert!(
        editor(&app).correspondences()[added]
            .picture
            .distance(picture)
            > 10.0
    );
    // Four pixels from where this fit put the landmark's vertex.
    let now = fitted(&app, entity).fit.silhouette_targets.clone();
    let placed_now = |k: usize| now[k % now.len()];
    let near = placed_now(at) + (placed_now(at + 6) - placed_now(at)).normalize() * 4.0;
    act(&mut app, EditorAction::BeginDrag(added));
    act(&mut app, slide(added, near));
    assert_eq!(
        editor(&app).correspondences()[added].template,
        TemplatePoint::Vertex(landmark),
        "snapped to the template's head top"
    );
    act(
        &mut app,
        EditorAction::DragTo {
            index: added,
            to: along(4.0),
        },
    );
    let snapped = editor(&app).correspondences()[added].picture;
    assert!(snapped.distance(picture) < 0.05, "{snapped} for {picture}");
    act(&mut app, EditorAction::EndDrag);
    assert_eq!(editor(&app).message, None);
}

#[test]
fn a_drag_that_would_cross_another_correspondence_is_refused_and_changes_nothing() {
    let (mut app, entity) = editing_app();
    let pairs = editor(&app).correspondences().to_vec();
    let positions = mesh_positions(&app, entity);
    // Correspondence 0 taken past the next one along the outline, and the one after.
    let fit = fitted(&app, entity).fit;
    let (a, b, c) = (
        fit.contour.arc_position(pairs[0].picture),
        fit.contour.arc_position(pairs[1].picture),
        fit.contour.arc_position(pairs[2].picture),
    );
    let past = fit
        .contour
        .point_at(b + 0.5 * (c - b).rem_euclid(fit.contour.perimeter()));
    assert!(a != b);
    act(&mut app, EditorAction::BeginDrag(0));
    act(&mut app, EditorAction::DragTo { index: 0, to: past });
    act(&mut app, EditorAction::EndDrag);
    let message = editor(&app).message.clone().expect("the refusal is said");
    assert!(message.contains("cross"), "{message}");
    assert_eq!(editor(&app).refused, Some(0));
    assert_eq!(editor(&app).correspondences(), pairs);
    assert_eq!(mesh_positions(&app, entity), positions);
    assert!(!editor(&app).can_undo(), "nothing was changed");
}

#[test]
fn deleting_and_adding_correspondences_refit_and_undo_restores_each() {
    let (mut app, entity) = editing_app();
    let pairs = editor(&app).correspondences().to_vec();
    let positions = mesh_positions(&app, entity);
    act(&mut app, EditorAction::Delete(1));
    assert_eq!(editor(&app).correspondences().len(), pairs.len() - 1);
    assert_eq!(fitted(&app, entity).fit.pinned.len(), pairs.len() - 1);
    assert_ne!(mesh_positions(&app, entity), positions);
    act(&mut app, EditorAction::Undo);
    assert_eq!(editor(&app).correspondences(), pairs);
    assert_eq!(mesh_positions(&app, entity), positions);

    // Added where the fitted silhouette meets the outline, half-way between two pairs.
    let fit = fitted(&app, entity).fit;
    let (a, b) = (
        fit.contour.arc_position(pairs[3].picture),
        fit.contour.arc_position(pairs[4].picture),
    );
    let at = fit.contour.point_at((a + b) / 2.0);
    act(&mut app, EditorAction::Add { at });
    assert_eq!(editor(&app).message, None);
    let added = *editor(&app).correspondences().last().unwrap();
    assert_eq!(editor(&app).correspondences().len(), pairs.len() + 1);
    assert_eq!(editor(&app).selected, Some(pairs.len()));
    assert!(added.picture.distance(at) < 0.5);
    assert_eq!(fitted(&app, entity).fit.pinned.len(), pairs.len() + 1);
    act(&mut app, EditorAction::Undo);
    assert_eq!(editor(&app).correspondences(), pairs);
}

/// The overlay of a square picture with `pins` and `joints` on it: what the pointer did,
/// over a few frames.
fn overlay_harness(
    pins: Vec<(Vec2, String)>,
    joints: Vec<PictureJoint>,
) -> Harness<'static, (PictureFrame, Vec<EditorAction>)> {
    let shapes = OverlayShapes {
        contour: vec![
            Vec2::new(10.0, 10.0),
            Vec2::new(90.0, 10.0),
            Vec2::new(90.0, 90.0),
            Vec2::new(10.0, 90.0),
        ],
        ..Default::default()
    };
    Harness::builder()
        .with_size(egui::vec2(200.0, 200.0))
        .build_ui_state(
            move |ui, seen: &mut (PictureFrame, Vec<EditorAction>)| {
                let overlay = Overlay {
                    picture: None,
                    size: Vec2::new(100.0, 100.0),
                    shapes: &shapes,
                    pins: &pins,
                    selected: None,
                    refused: None,
                    body: &[],
                    joint: None,
                    picture_joints: &joints,
                    tool: Tool::Correspondences,
                    paint: &TexturePaint::default(),
                    parts: &[],
                };
                let (frame, actions) = overlay.show(ui);
                seen.0 = frame;
                seen.1.extend(actions);
            },
            (
                PictureFrame::within(egui::Rect::ZERO, Vec2::ONE),
                Vec::new(),
            ),
        )
}

/// The pointer pressed at the first of `path` (picture pixels), moved through the rest a
/// frame each, and released at the last.
fn drag_along(harness: &mut Harness<'static, (PictureFrame, Vec<EditorAction>)>, path: &[Vec2]) {
    harness.run();
    let frame = harness.state().0;
    let (first, last) = (path[0], path[path.len() - 1]);
    harness.hover_at(frame.to_screen(first));
    harness.drag_at(frame.to_screen(first));
    harness.run();
    for &at in &path[1..] {
        harness.hover_at(frame.to_screen(at));
        harness.run();
    }
    harness.drop_at(frame.to_screen(last));
    harness.run();
}

/// `actions` begin a drag of correspondence `index` and end it.
fn assert_one_drag(actions: &[EditorAction], index: usize) {
    assert_eq!(
        actions.first(),
        Some(&EditorAction::BeginDrag(index)),
        "{actions:?}"
    );
    assert_eq!(actions.last(), Some(&EditorAction::EndDrag), "{actions:?}");
}

#[test]
fn a_press_and_a_drag_on_a_correspondence_in_the_overlay_are_the_drag_s_actions() {
    let pins = vec![
        (Vec2::new(10.0, 10.0), "head_top".to_owned()),
        (Vec2::new(90.0, 50.0), "left_hand".to_owned()),
        (Vec2::new(10.0, 90.0), "left_foot".to_owned()),
    ];
    let mut harness = overlay_harness(pins, Vec::new());
    drag_along(
        &mut harness,
        &[50.0, 55.0, 60.0, 65.0].map(|y| Vec2::new(90.0, y)),
    );
    let actions = &harness.state().1;
    assert_one_drag(actions, 1);
    let steps: Vec<Vec2> = actions
        .iter()
        .filter_map(|a| match a {
            EditorAction::DragTo { index: 1, to } => Some(*to),
            _ => None,
        })
        .collect();
    assert!(steps.len() >= 2, "{actions:?}");
    // In picture pixels, down the right side.
    let end = *steps.last().unwrap();
    assert!(end.distance(Vec2::new(90.0, 65.0)) < 1.0, "{end}");
    assert!(steps.windows(2).all(|w| w[1].y >= w[0].y));

    // A press away from every correspondence drags nothing.
    let mut harness = overlay_harness(vec![(Vec2::new(10.0, 10.0), "head_top".into())], Vec::new());
    drag_along(&mut harness, &[Vec2::splat(50.0), Vec2::splat(60.0)]);
    assert!(
        harness
            .state()
            .1
            .iter()
            .all(|a| !matches!(a, EditorAction::BeginDrag(_) | EditorAction::DragTo { .. })),
        "{:?}",
        harness.state().1
    );
}

/// A picture's joint dragged in the overlay moves where it is let go, in one action (the
/// character is fitted afresh once, not at each step); a press on a correspondence beside
/// it still drags the correspondence.
#[test]
fn a_picture_s_joint_dragged_in_the_overlay_moves_where_it_is_let_go() {
    let hand = PictureJoint {
        joint: BodyJoint::Hand(Side::Left),
        at: Vec2::new(50.0, 50.0),
        confidence: Some(0.4),
    };
    let pins = vec![(Vec2::new(90.0, 50.0), "left_hand".to_owned())];
    let mut harness = overlay_harness(pins.clone(), vec![hand]);
    drag_along(
        &mut harness,
        &[50.0, 55.0, 60.0].map(|x| Vec2::new(x, 50.0)),
    );
    let actions = &harness.state().1;
    let moved: Vec<_> = actions
        .iter()
        .filter_map(|a| match a {
            EditorAction::MoveJoint { joint, to } => Some((*joint, *to)),
            _ => None,
        })
        .collect();
    assert_eq!(moved.len(), 1, "{actions:?}");
    assert_eq!(moved[0].0, hand.joint);
    assert!(
        moved[0].1.distance(Vec2::new(60.0, 50.0)) < 1.0,
        "{moved:?}"
    );
    assert!(
        !actions
            .iter()
            .any(|a| matches!(a, EditorAction::BeginDrag(_))),
        "{actions:?}"
    );

    let mut harness = overlay_harness(
        pins,
        vec![PictureJoint {
            at: Vec2::new(88.0, 50.0),
            ..hand
        }],
    );
    let actions = drag_down_the_right_side(&mut harness);
    assert!(
        !actions
            .iter()
            .any(|a| matches!(a, EditorAction::MoveJoint { .. })),
        "{actions:?}"
    );
}

/// A drag down the picture's right side from its middle, which takes the correspondence
/// there: its actions.
fn drag_down_the_right_side(
    harness: &mut Harness<'static, (PictureFrame, Vec<EditorAction>)>,
) -> Vec<EditorAction> {
    drag_along(harness, &[50.0, 55.0, 60.0].map(|y| Vec2::new(90.0, y)));
    let actions = harness.state().1.clone();
    assert_one_drag(&actions, 0);
    actions
}

#[test]
fn a_shift_drag_on_a_correspondence_in_the_overlay_slides_its_template_end() {
    let mut harness = overlay_harness(
        vec![(Vec2::new(90.0, 50.0), "left_hand".to_owned())],
        Vec::new(),
    );
    // Shift held down from here on.
    harness.event(egui::Event::ModifiersChanged(egui::Modifiers::SHIFT));
    let actions = drag_down_the_right_side(&mut harness);
    assert!(
        actions
            .iter()
            .any(|a| matches!(a, EditorAction::SlideTemplate { index: 0, .. })),
        "{actions:?}"
    );
    assert!(
        !actions
            .iter()
            .any(|a| matches!(a, EditorAction::DragTo { .. })),
        "{actions:?}"
    );
}

/// The panel's buttons pressed as a person presses them: the panel drawn from the app's
/// editor, the button clicked, the action it gives applied in the app.
fn press(app: &mut App, entity: Entity, label: &str) {
    let mut actions = Vec::new();
    {
        let world = app.world();
        let editor = world.resource::<CharacterEditor>();
        let status = world.get::<FitStatus>(entity).unwrap();
        let fitted = world.get::<FittedPictureCharacter>(entity);
        let mut harness = Harness::new_ui_state(
            |ui, done: &mut Vec<EditorAction>| {
                controls(ui, editor, Some((status, None, fitted)), &None, done)
            },
            Vec::new(),
        );
        harness.get_by_label(label).click();
        harness.run();
        actions.extend(harness.state().iter().cloned());
    }
    assert!(!actions.is_empty(), "`{label}` did something");
    for action in actions {
        act(app, action);
    }
}

/// "Auto" fits the character afresh on the joints found in its outline, in the background
/// and in place (its motion plays on), its correspondences replaced by those found from them; one undo takes it back to its
/// annotated joints and the pairs it had, bit for bit, and redo to the ones found. Pressed
/// as a person presses it, in the panel.
#[test]
fn auto_finds_the_correspondences_afresh_from_the_outline_and_undo_takes_them_back() {
    let (mut app, entity) = editing_app();
    let before = fitted(&app, entity);
    let pairs_before = editor(&app).correspondences().to_vec();
    let played = walk_elapsed(app.world_mut(), before.body).unwrap();
    let source = |app: &App| {
        let spec = app.world().get::<PictureCharacter>(entity).unwrap();
        spec.correspondences.clone()
    };
    assert!(matches!(source(&app), CorrespondenceSource::Posed { .. }));

    press(&mut app, entity, "Auto");
    assert!(matches!(source(&app), CorrespondenceSource::Automatic));
    settle(&mut app, entity);
    assert_eq!(editor(&app).message, None);
    assert!(matches!(
        source(&app),
        CorrespondenceSource::AutomaticPosed { .. }
    ));
    let pairs = editor(&app).correspondences().to_vec();
    assert_ne!(pairs, pairs_before);
    let found = fitted(&app, entity);
    assert_eq!(found.fit.pinned.len(), pairs.len());
    for c in &pairs {
        assert!(pinned_at(&app, entity, c).distance(c.picture) < 1e-3);
    }
    let iou = editor(&app).view().unwrap().figures.iou;
    assert!(iou > 0.95, "IoU {iou}");
    assert!(files_unsaved_text(&app, entity).contains("AutomaticPosed("));

    act(&mut app, EditorAction::Undo);
    settle(&mut app, entity);
    assert!(matches!(source(&app), CorrespondenceSource::Posed { .. }));
    assert_eq!(editor(&app).correspondences(), pairs_before);
    assert_same_fit(&fitted(&app, entity), &before);
    act(&mut app, EditorAction::Redo);
    settle(&mut app, entity);
    assert_eq!(editor(&app).correspondences(), pairs);
    assert_same_fit(&fitted(&app, entity), &found);
    // Refitted in place on other joints: the same entities throughout, the motion played on.
    let after = fitted(&app, entity);
    assert_eq!((after.body, &after.joints), (before.body, &before.joints));
    let playing = walk_elapsed(app.world_mut(), before.body).unwrap();
    assert!(playing > played, "{playing} after {played}");
}

/// A picture's joint moved: the template posed to the joints so moved and fitted afresh in
/// the background, in place, its correspondences found again from them, the moved joints in
/// the project; one undo takes it back bit for bit. A joint the character has not is
/// refused.
#[test]
fn a_moved_joint_poses_and_fits_the_character_afresh_and_undo_takes_it_back() {
    let (mut app, entity) = editing_app();
    let before = fitted(&app, entity);
    let pairs_before = editor(&app).correspondences().to_vec();
    let hand = BodyJoint::Hand(Side::Left);
    let elbow = BodyJoint::LowerArm(Side::Left);
    let joint_at = |app: &App, joint| {
        let view = editor(app).view().unwrap();
        view.joints.iter().find(|j| j.joint == joint).unwrap().at
    };
    let (hand_at, elbow_at) = (joint_at(&app, hand), joint_at(&app, elbow));
    // The hand lowered by a fifth of the forearm's length, about the elbow.
    let to = hand_at + (hand_at - elbow_at).length() * Vec2::new(0.0, 0.2);
    act(&mut app, EditorAction::MoveJoint { joint: hand, to });
    settle(&mut app, entity);
    assert_eq!(editor(&app).message, None);
    assert_eq!(joint_at(&app, hand), to);
    let moved = fitted(&app, entity);
    // The template's forearm turned toward the hand where it now is (the template's y is
    // up, the picture's down).
    let drawn = ((to - elbow_at) * Vec2::new(1.0, -1.0)).normalize();
    let fitted_forearm = bone(&moved, elbow, hand).normalize();
    let old_forearm = bone(&before, elbow, hand).normalize();
    assert!(
        fitted_forearm.angle_to(drawn).abs() < old_forearm.angle_to(drawn).abs(),
        "the forearm {fitted_forearm} (was {old_forearm}), the joints {drawn}"
    );
    let pairs = editor(&app).correspondences().to_vec();
    assert_ne!(pairs, pairs_before);
    assert_eq!(moved.fit.pinned.len(), pairs.len());
    let iou = editor(&app).view().unwrap().figures.iou;
    assert!(iou > 0.95, "IoU {iou}");
    let text = files_unsaved_text(&app, entity);
    assert!(
        text.contains(&format!("Hand(Left): ({:?}, {:?})", to.x, to.y)),
        "{text}"
    );

    act(&mut app, EditorAction::Undo);
    settle(&mut app, entity);
    assert_eq!(joint_at(&app, hand), hand_at);
    assert_eq!(editor(&app).correspondences(), pairs_before);
    let undone = fitted(&app, entity);
    assert_same_fit(&undone, &before);
    // Refitted in place each time: the same entities throughout.
    assert_eq!((undone.body, &undone.joints), (before.body, &before.joints));

    let no_such_joint = EditorAction::MoveJoint {
        joint: BodyJoint::Spine,
        to,
    };
    act(&mut app, no_such_joint);
    let message = editor(&app).message.clone().unwrap_or_default();
    assert!(message.contains("have no Spine"), "{message}");
}

#[test]
fn pressing_undo_after_deleting_a_correspondence_restores_it() {
    let (mut app, entity) = editing_app();
    let pairs = editor(&app).correspondences().to_vec();
    // The first correspondence's delete button, then Undo.
    app.world_mut().write_message(EditorAction::Select(Some(0)));
    app.update();
    act(&mut app, EditorAction::Delete(0));
    assert_eq!(editor(&app).correspondences(), &pairs[1..]);
    press(&mut app, entity, "Undo");
    assert_eq!(editor(&app).correspondences(), pairs);
    assert_eq!(fitted(&app, entity).fit.pinned.len(), pairs.len());
    press(&mut app, entity, "Redo");
    assert_eq!(editor(&app).correspondences(), &pairs[1..]);
}

/// The playing clip's repeat mode, time and whether it has ended.
fn playing_clip(app: &App, entity: Entity) -> (RepeatAnimation, f32, bool) {
    let body = fitted(app, entity).body;
    let world = app.world();
    let player = world.get::<AnimationPlayer>(body).unwrap();
    let transitions = world.get::<AnimationTransitions>(body).unwrap();
    let active = player
        .animation(transitions.get_main_animation().unwrap())
        .unwrap();
    (
        active.repeat_mode(),
        active.seek_time(),
        active.is_finished(),
    )
}

#[test]
fn a_clip_not_looped_stops_at_its_end_and_looped_again_goes_on() {
    let (mut app, entity) = editing_app();
    assert_eq!(playing_clip(&app, entity).0, RepeatAnimation::Forever);
    act(&mut app, EditorAction::SetLoop(false));
    app.update();
    assert_eq!(playing_clip(&app, entity).0, RepeatAnimation::Never);
    // Put just before the walk's end: it ends there and stays.
    let clip = fitted(&app, entity).clips[0].1.clone();
    let length = app
        .world()
        .resource::<Assets<AnimationClip>>()
        .get(&clip)
        .unwrap()
        .duration();
    act(&mut app, EditorAction::Seek(length - 0.05));
    assert!(update_until(&mut app, |w| {
        let body = w.get::<FittedPictureCharacter>(entity).unwrap().body;
        let player = w.get::<AnimationPlayer>(body).unwrap();
        player.all_finished()
    }));
    let (_, ended_at, finished) = playing_clip(&app, entity);
    assert!(finished);
    for _ in 0..5 {
        app.update();
    }
    assert_eq!(
        playing_clip(&app, entity).1,
        ended_at,
        "it stays at the end"
    );
    act(&mut app, EditorAction::SetLoop(true));
    for _ in 0..5 {
        app.update();
    }
    let (repeat, now, finished) = playing_clip(&app, entity);
    assert_eq!(repeat, RepeatAnimation::Forever);
    assert!(!finished && now != ended_at, "{now} after {ended_at}");
}
