//! The editor as a person uses it. Its actions on a fitted, walking character: each step of
//! a drag refits it in the frame of the step, along the way the drag went; undo restores
//! the fit bit for bit; a drag that would cross another correspondence is refused, says why
//! and changes nothing; deleting and adding correspondences; the joints and the playing
//! motion survive it all. Its egui overlay and panels, driven by pointer events
//! (egui_kittest): a press and a drag on a correspondence give the drag's actions, and
//! pressing "Undo" after a deletion restores the correspondence.

use crate::common::asset_dir;
use crate::plugin_fit::{Seen, app_with, cutout_character, load, update_until, walk_elapsed};
use bevy::{animation::RepeatAnimation, mesh::VertexAttributeValues, prelude::*};
use bevy_egui::egui;
use bevy_picture_character::{
    core::{Correspondence, overlay::OverlayShapes},
    defaults::paths,
    editor::{
        CharacterEditingPlugin, CharacterEditor, EditorAction,
        overlay::{Overlay, PictureFrame},
        panels::controls,
    },
    plugin::{FitStatus, FittedPictureCharacter},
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

fn fitted(app: &App, entity: Entity) -> FittedPictureCharacter {
    app.world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .clone()
}

fn mesh_positions(app: &App, entity: Entity) -> Vec<[f32; 3]> {
    let handle = fitted(app, entity).mesh;
    let mesh = app.world().resource::<Assets<Mesh>>().get(&handle).unwrap();
    match mesh.attribute(Mesh::ATTRIBUTE_POSITION) {
        Some(VertexAttributeValues::Float32x3(p)) => p.clone(),
        _ => panic!("the mesh's positions"),
    }
}

fn editor(app: &App) -> &CharacterEditor {
    app.world().resource::<CharacterEditor>()
}

/// Applies `action` in one frame.
fn act(app: &mut App, action: EditorAction) {
    app.world_mut().write_message(action);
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
    assert_eq!(undone.fit.pinned, before.fit.pinned);
    assert_eq!(
        undone.fit.model.mesh.positions,
        before.fit.model.mesh.positions
    );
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

/// The overlay of a square picture with three correspondences, drawn at `scale` points a
/// pixel: what the pointer did, over a few frames.
fn overlay_harness(
    pins: Vec<(Vec2, String)>,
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

#[test]
fn a_press_and_a_drag_on_a_correspondence_in_the_overlay_are_the_drag_s_actions() {
    let pins = vec![
        (Vec2::new(10.0, 10.0), "head_top".to_owned()),
        (Vec2::new(90.0, 50.0), "left_hand".to_owned()),
        (Vec2::new(10.0, 90.0), "left_foot".to_owned()),
    ];
    let mut harness = overlay_harness(pins);
    harness.run();
    let frame = harness.state().0;
    let start = frame.to_screen(Vec2::new(90.0, 50.0));
    harness.hover_at(start);
    harness.drag_at(start);
    harness.run();
    for y in [55.0, 60.0, 65.0] {
        harness.hover_at(frame.to_screen(Vec2::new(90.0, y)));
        harness.run();
    }
    harness.drop_at(frame.to_screen(Vec2::new(90.0, 65.0)));
    harness.run();
    let actions = &harness.state().1;
    assert_eq!(
        actions.first(),
        Some(&EditorAction::BeginDrag(1)),
        "{actions:?}"
    );
    assert_eq!(actions.last(), Some(&EditorAction::EndDrag), "{actions:?}");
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
    let mut harness = overlay_harness(vec![(Vec2::new(10.0, 10.0), "head_top".into())]);
    harness.run();
    let frame = harness.state().0;
    harness.drag_at(frame.to_screen(Vec2::new(50.0, 50.0)));
    harness.hover_at(frame.to_screen(Vec2::new(60.0, 60.0)));
    harness.run();
    harness.drop_at(frame.to_screen(Vec2::new(60.0, 60.0)));
    harness.run();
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
                controls(ui, editor, Some((status, fitted)), &None, done)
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
