//! Does the app keep its frame rate while a character is fitted? An app with the plugin (and
//! Bevy's default plugins but no renderer) fits the mannequin (18k vertices) to the arms-out
//! and the step-forward pictures by their joints, in turns (each fit given the other
//! picture, as a player bringing in a new one would), and times every update: the longest
//! frame while a fit runs in the background, the frame that turns a finished fit into assets
//! and entities (target: under 20 ms apart from rendering), the time from a new picture
//! to its character on screen (issue 27's target: 150 ms), and the frame in which a moved
//! correspondence is refitted (issue 27: the change is on screen in the next frame).
//!
//! ```text
//! cargo bench --bench frames
//! ```

mod common;

use bevy::prelude::*;
use bevy_picture_character::{
    core::CorrespondenceSource,
    defaults::paths,
    plugin::{
        AnnotatedJoints, CharacterTemplate, CorrespondenceSet, FitStatus, FittedPictureCharacter,
        PictureCharacter,
    },
};
use common::headless_app;
use std::time::{Duration, Instant};

/// How many fits are timed.
const FITS: usize = 8;

/// How many correspondence moves are timed.
const CHANGES: usize = 8;

fn main() {
    let mut app = headless_app(|_| {});
    let server = app.world().resource::<AssetServer>().clone();
    let specs = paths::CHARACTERS.map(|folder| {
        PictureCharacter::new(
            server.load(format!("{folder}/cutout.png")),
            server.load::<CharacterTemplate>(paths::MANNEQUIN),
            CorrespondenceSource::Joints(
                server.load::<AnnotatedJoints>(format!("{folder}/char_cfg.yaml")),
            ),
        )
    });
    let entity = app.world_mut().spawn(specs[0].clone()).id();

    let (mut while_fitting, mut arriving, mut fit_times) = (Vec::new(), Vec::new(), Vec::new());
    let mut started = Instant::now();
    let mut fits = 0;
    while fits < FITS {
        let frame = Instant::now();
        app.update();
        let took = frame.elapsed();
        match app.world().get::<FitStatus>(entity) {
            Some(FitStatus::Fitting) => while_fitting.push(took),
            Some(FitStatus::Fitted) => {
                arriving.push(took);
                fit_times.push(started.elapsed());
                fits += 1;
                if fits < FITS {
                    // The other picture on the same character.
                    let next = specs[fits % specs.len()].clone();
                    app.world_mut().entity_mut(entity).insert(next);
                    started = Instant::now();
                }
            }
            Some(FitStatus::Failed(error)) => panic!("the fit failed: {error}"),
            _ => {}
        }
        // A 60 Hz app.
        std::thread::sleep(Duration::from_millis(16).saturating_sub(took));
    }
    // The last fit's picture, as it stands.
    let mut current = specs[(FITS - 1) % specs.len()].clone();
    let changes = correspondence_changes(&mut app, entity, &mut current);
    // The settle lands in the longest frame of the wait: its texture is made, its motions
    // retargeted and its assets replaced there.
    let (moved, mut landing) = (Instant::now(), Duration::ZERO);
    while !matches!(
        app.world().get::<FitStatus>(entity),
        Some(FitStatus::Fitted)
    ) {
        let frame = Instant::now();
        app.update();
        landing = landing.max(frame.elapsed());
        std::thread::sleep(Duration::from_millis(16).saturating_sub(frame.elapsed()));
    }
    let settled = moved.elapsed();
    let ms = |d: &Duration| d.as_secs_f64() * 1e3;
    let longest = |frames: &[Duration]| frames.iter().map(ms).fold(0.0, f64::max);
    let median = |frames: &mut Vec<Duration>| {
        frames.sort();
        ms(&frames[frames.len() / 2])
    };
    println!(
        "{FITS} fits: {} frames while fitting, longest {:.2} ms, median {:.2} ms",
        while_fitting.len(),
        longest(&while_fitting),
        median(&mut while_fitting)
    );
    println!(
        "the frame a fit arrives in: longest {:.2} ms, median {:.2} ms",
        longest(&arriving),
        median(&mut arriving)
    );
    println!(
        "from a new picture to its fitted character on screen: median {:.0} ms",
        median(&mut fit_times)
    );
    let mut changes = changes;
    println!(
        "the frame a moved correspondence is refitted in ({CHANGES} moves): longest {:.2} ms, median {:.2} ms",
        longest(&changes),
        median(&mut changes)
    );
    println!(
        "the last move's skin fitted afresh in the background and in place {:.0} ms after it, in a frame of {:.2} ms",
        ms(&settled),
        ms(&landing)
    );
}

/// Moves the character's first correspondence 8 px along the outline and back, [`CHANGES`]
/// times, a frame apart, as a game's own editor would, and times each frame of a change:
/// the character must be refitted in it (re-solved in place; its skin is then fitted afresh
/// in the background).
fn correspondence_changes(
    app: &mut App,
    entity: Entity,
    spec: &mut PictureCharacter,
) -> Vec<Duration> {
    let joints = match &spec.correspondences {
        CorrespondenceSource::Joints(joints) => joints.clone(),
        other => panic!("the benchmark's characters are fitted by their joints, not {other:?}"),
    };
    (0..CHANGES)
        .map(|change| {
            let before = app
                .world()
                .get::<FittedPictureCharacter>(entity)
                .expect("fitted")
                .fit
                .clone();
            let mut pairs = before.pinned_correspondences();
            let along = if change % 2 == 0 { 8.0 } else { -8.0 };
            let contour = &before.contour;
            pairs[0].picture = contour.point_at(contour.arc_position(pairs[0].picture) + along);
            let pairs = app
                .world_mut()
                .resource_mut::<Assets<CorrespondenceSet>>()
                .add(CorrespondenceSet(pairs));
            spec.correspondences = CorrespondenceSource::Posed {
                joints: joints.clone(),
                pairs,
            };
            app.world_mut().entity_mut(entity).insert(spec.clone());
            let frame = Instant::now();
            app.update();
            let took = frame.elapsed();
            let after = &app
                .world()
                .get::<FittedPictureCharacter>(entity)
                .unwrap()
                .fit;
            assert!(
                after.pinned != before.pinned,
                "move {change} was not refitted in the frame of the change"
            );
            std::thread::sleep(Duration::from_millis(16).saturating_sub(took));
            took
        })
        .collect()
}
