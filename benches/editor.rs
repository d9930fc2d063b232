//! From a pointer move to the refitted mesh: how long the editor's frame is when a drag's
//! step arrives. An app with the plugin and the editor's state (Bevy's default plugins, no
//! renderer) fits the mannequin (18k vertices, and subdivided to 72k) to the arms-out
//! drawing by its joints, walking; then the head's top is dragged along the outline and
//! back, a step a frame, as the overlay writes it from a pointer move. Each frame is timed
//! from the step's action to the end of the update, by which the mesh asset holds the
//! refitted vertices (a changed mesh is extracted for rendering at the end of the update it
//! changed in). Also timed: the frame a drag ends in, where the skin is fitted afresh; a
//! joint turned (the fit afresh on the turned template runs in the background): the frame it
//! is asked in, how long after it the turned fit is in place, the frame it lands in and the
//! next, where the editor measures it; and a brush stroke's steps (the texture repainted).
//! Targets: within the frame at 18k (16 ms, the re-solve included), two frames at 72k.
//!
//! ```text
//! cargo bench --bench editor
//! ```

mod common;

use bevy::{mesh::VertexAttributeValues, prelude::*};
use bevy_picture_character::{
    core::{
        CorrespondenceSource,
        body::humanoid::{BodyJoint, Side},
        subdivide::subdivide,
        template::{TemplateOptions, load_template},
    },
    defaults::paths,
    editor::{CharacterEditingPlugin, CharacterEditor, EditorAction},
    plugin::{
        AnnotatedJoints, CharacterTemplate, FitStatus, FittedPictureCharacter, PictureCharacter,
    },
};
use common::{ASSETS, headless_app};
use std::path::Path;
use std::time::{Duration, Instant};

/// How many drag steps are timed at each size, and how many drags' ends.
const STEPS: usize = 40;
const ENDS: usize = 4;

fn update_until(app: &mut App, mut done: impl FnMut(&mut World) -> bool) {
    let start = Instant::now();
    while !done(app.world_mut()) {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the fit took too long"
        );
        app.update();
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// The vertices of the character's mesh asset.
fn mesh_positions(world: &World, entity: Entity) -> Vec<[f32; 3]> {
    let fitted = world.get::<FittedPictureCharacter>(entity).unwrap();
    let mesh = world.resource::<Assets<Mesh>>().get(&fitted.mesh).unwrap();
    match mesh.attribute(Mesh::ATTRIBUTE_POSITION) {
        Some(VertexAttributeValues::Float32x3(positions)) => positions.clone(),
        _ => panic!("the mesh's positions"),
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// How long the frame that applies `action` takes.
fn timed(app: &mut App, action: EditorAction) -> f64 {
    app.world_mut().write_message(action);
    let frame = Instant::now();
    app.update();
    ms(frame.elapsed())
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn drag_at(parts: u32) {
    let mut app = headless_app(|app| {
        app.add_plugins(CharacterEditingPlugin);
    });
    let template = load_template(
        &Path::new(ASSETS).join(paths::MANNEQUIN),
        &TemplateOptions::default(),
    )
    .expect("the mannequin");
    let template = subdivide(&template, parts);
    let vertices = template.mesh.positions.len();
    let world = app.world_mut();
    let template = world
        .resource_mut::<Assets<CharacterTemplate>>()
        .add(CharacterTemplate(template));
    let server = world.resource::<AssetServer>().clone();
    let folder = paths::CHARACTERS[0];
    let spec = PictureCharacter::new(
        server.load(format!("{folder}/cutout.png")),
        template,
        CorrespondenceSource::Joints(
            server.load::<AnnotatedJoints>(format!("{folder}/char_cfg.yaml")),
        ),
    )
    .with_motion(server.load(paths::WALK));
    let entity = world.spawn(spec).id();
    // Fitted and adopted by the editor (fitted again to its own correspondences).
    update_until(&mut app, |w| {
        w.resource::<CharacterEditor>().edited() == Some(entity)
            && matches!(w.get::<FitStatus>(entity), Some(FitStatus::Fitted))
    });
    for _ in 0..10 {
        app.update();
    }
    let editor = app.world().resource::<CharacterEditor>();
    let head = editor
        .index_of("head_top")
        .expect("a correspondence at the head's top");
    let from = editor.correspondences()[head].picture;
    let fitted = app.world().get::<FittedPictureCharacter>(entity).unwrap();
    let contour = fitted.fit.contour.clone();
    let along = contour.arc_position(from);

    let (mut steps, mut solves, mut ends) = (Vec::new(), Vec::new(), Vec::new());
    for end in 0..ENDS {
        app.world_mut().write_message(EditorAction::BeginDrag(head));
        app.update();
        for step in 0..STEPS / ENDS {
            // Up to 6 px along the outline and back.
            let offset = 2.0 * ((step % 6) as f32 - 3.0).abs();
            let to = contour.point_at(along + offset + 0.5 * end as f32);
            let before = mesh_positions(app.world(), entity);
            app.world_mut()
                .write_message(EditorAction::DragTo { index: head, to });
            let frame = Instant::now();
            app.update();
            steps.push(ms(frame.elapsed()));
            let fitted = app.world().get::<FittedPictureCharacter>(entity).unwrap();
            solves.push(fitted.fit.timings.total);
            let message = &app.world().resource::<CharacterEditor>().message;
            assert!(message.is_none(), "{message:?}");
            assert!(
                mesh_positions(app.world(), entity) != before,
                "refitted in the frame"
            );
        }
        app.world_mut().write_message(EditorAction::EndDrag);
        let frame = Instant::now();
        app.update();
        ends.push(ms(frame.elapsed()));
    }
    let longest = steps.iter().copied().fold(0.0, f64::max);
    println!(
        "{vertices} vertices: a drag's step, pointer move to refitted mesh: median {:.1} ms, longest {longest:.1} ms (the refit in it: median {:.1} ms); a drag's end (the skin fitted afresh): median {:.1} ms",
        median(steps),
        median(solves),
        median(ends),
    );

    // A joint turned by hand (fitted afresh on the turned template, in the background), and
    // the steps of a brush's stroke (the texture repainted). A turn's frames: the one it is
    // asked in, the one its fit lands in (textured and retargeted there), and the next, where
    // the editor measures the new fit's figures.
    let mut turns = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for degrees in [10.0, 0.0, 10.0, 0.0] {
        let joint = BodyJoint::LowerArm(Side::Left);
        let asked = Instant::now();
        let frame = timed(&mut app, EditorAction::Turn { joint, degrees });
        let landing = loop {
            assert!(asked.elapsed() < Duration::from_secs(120), "the turn's fit");
            let update = Instant::now();
            app.update();
            let took = ms(update.elapsed());
            let status = app.world().get::<FitStatus>(entity);
            if status.is_some_and(FitStatus::is_settled) {
                break took;
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        let landed = ms(asked.elapsed());
        let followed = Instant::now();
        app.update();
        for (times, took) in turns
            .iter_mut()
            .zip([frame, landed, landing, ms(followed.elapsed())])
        {
            times.push(took);
        }
    }
    let [asked, landed, landing, followed] = turns.map(median);
    let chest = from + Vec2::new(0.0, 120.0);
    timed(&mut app, EditorAction::BeginStroke { at: chest });
    let strokes: Vec<f64> = (1..=STEPS)
        .map(|i| {
            let at = chest + Vec2::new(i as f32, 0.5 * i as f32);
            timed(&mut app, EditorAction::StrokeTo { at })
        })
        .collect();
    timed(&mut app, EditorAction::EndStroke);
    println!(
        "{vertices} vertices: a joint turned (medians): the frame it is asked in {asked:.1} ms; its fit in place after {landed:.1} ms, the frame it lands in {landing:.1} ms, the next {followed:.1} ms"
    );
    println!(
        "{vertices} vertices: a brush's step: median {:.1} ms",
        median(strokes)
    );
}

fn main() {
    for parts in [1, 2] {
        drag_at(parts);
    }
}
