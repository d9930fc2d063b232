//! Does the app keep its frame rate while a character is fitted? An app with the plugin (and
//! Bevy's default plugins but no renderer) fits the mannequin (18k vertices) to the arms-out
//! picture by its joints, again and again (each time the component changes, as a drag would
//! change it), and times
//! every update: the longest frame while a fit runs in the background, and the frame that
//! turns a finished fit into assets and entities. Target: under 20 ms apart from rendering.
//!
//! ```text
//! cargo bench --bench frames
//! ```

mod common;

use bevy::prelude::*;
use bevy_picture_character::{
    core::CorrespondenceSource,
    defaults::paths,
    plugin::{AnnotatedJoints, CharacterTemplate, FitStatus, PictureCharacter},
};
use common::headless_app;
use std::time::{Duration, Instant};

/// How many fits are timed.
const FITS: usize = 8;

fn main() {
    let mut app = headless_app(|_| {});
    let server = app.world().resource::<AssetServer>().clone();
    let spec = PictureCharacter::new(
        server.load(format!("{}/cutout.png", paths::CHARACTERS[0])),
        server.load::<CharacterTemplate>(paths::MANNEQUIN),
        CorrespondenceSource::Joints(
            server.load::<AnnotatedJoints>(format!("{}/char_cfg.yaml", paths::CHARACTERS[0])),
        ),
    );
    let entity = app.world_mut().spawn(spec.clone()).id();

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
                // Fit again, as a change to the component (a drag in the editor) would.
                app.world_mut().entity_mut(entity).insert(spec.clone());
                started = Instant::now();
            }
            Some(FitStatus::Failed(error)) => panic!("the fit failed: {error}"),
            _ => {}
        }
        // A 60 Hz app.
        std::thread::sleep(Duration::from_millis(16).saturating_sub(took));
    }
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
        "from a change to the fitted character on screen: median {:.0} ms",
        median(&mut fit_times)
    );
}
