//! Issue 24, the plugin under faults: a template replaced by a broken one while its fit
//! runs, a motion whose joints match nothing, two hundred characters fitted at once — the
//! app keeps running and each character ends fitted or failed, told once; and characters
//! fitted and despawned over and over give their memory back.

use crate::common::{asset_dir, output_dir};
use crate::plugin_fit::{Seen, app_in, load, settled, update_until};
use bevy::prelude::*;
use bevy_picture_character::{
    core::CorrespondenceSource,
    defaults::paths,
    plugin::{AnnotatedJoints, CharacterTemplate, FitStatus, PictureCharacter},
};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// An asset folder for test `name` with the arms-out cut-out, the mannequin (also under a
/// second name, for the one to be broken), the box, and a motion of two joints named like
/// no body's.
fn folder(name: &str) -> PathBuf {
    let dir = output_dir().join("plugin_faults").join(name);
    for sub in ["pictures", "templates", "motions"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    let drawing = asset_dir().join(paths::CHARACTERS[0]);
    for file in ["cutout.png", "char_cfg.yaml"] {
        std::fs::copy(drawing.join(file), dir.join("pictures").join(file)).unwrap();
    }
    for (from, to) in [
        (paths::MANNEQUIN, paths::MANNEQUIN),
        (paths::MANNEQUIN, "templates/replaced.glb"),
        (paths::BOX, paths::BOX),
    ] {
        std::fs::copy(asset_dir().join(from), dir.join(to)).unwrap();
    }
    std::fs::write(
        dir.join("motions/stranger.bvh"),
        "HIERARCHY\nROOT Alpha\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Beta\n {\n  OFFSET 0 5 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 5 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0 0 0 0 0 0 0\n0 1 0 5 0 0 10 0 0\n",
    )
    .unwrap();
    dir
}

fn character(app: &App, template: &str) -> PictureCharacter {
    PictureCharacter::new(
        load(app, "pictures/cutout.png"),
        load::<CharacterTemplate>(app, template),
        CorrespondenceSource::Joints(load::<AnnotatedJoints>(app, "pictures/char_cfg.yaml")),
    )
}

/// How many times `entity` was told it was fitted or failed.
fn messages(app: &App, entity: Entity) -> usize {
    let seen = app.world().resource::<Seen>();
    seen.fitted.iter().filter(|&&e| e == entity).count()
        + seen.failed.iter().filter(|(e, _)| *e == entity).count()
}

/// Runs the ignored test `child` of this module in a process of its own, with `folder` in
/// `PICCHAR_CHILD_FOLDER`: the faults' two hundred fits and the memory's rounds share no
/// task pool, no memory and no CPU time with the other tests (Bevy's task pools are the
/// process's). Returns what it printed; a failure of the child fails the test.
fn run_child(child: &str, folder: &Path) -> String {
    let output = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            &format!("plugin_faults::{child}"),
            "--exact",
            "--ignored",
            "--nocapture",
        ])
        .env("PICCHAR_CHILD_FOLDER", folder)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr),
    );
    assert!(output.status.success(), "{child}: {stdout}{stderr}");
    eprint!("{stderr}");
    stdout.into_owned()
}

fn child_folder() -> PathBuf {
    PathBuf::from(std::env::var_os("PICCHAR_CHILD_FOLDER").expect("run by its parent test"))
}

#[test]
fn faults_during_fits_leave_each_character_fitted_or_failed_and_told_once() {
    run_child("faults_child", &folder("faults"));
}

/// The child process of [`faults_during_fits_leave_each_character_fitted_or_failed_and_told_once`].
#[test]
#[ignore = "the child process of faults_during_fits_leave_each_character_fitted_or_failed_and_told_once"]
fn faults_child() {
    let mut app = app_in(&child_folder());
    // The box is at hand before the fits start, to break a template with in one step.
    let rigid = load::<CharacterTemplate>(&app, paths::BOX);
    assert!(update_until(&mut app, |w| w
        .resource::<Assets<CharacterTemplate>>()
        .contains(&rigid)));
    let replaced = character(&app, "templates/replaced.glb");
    let replaced = app.world_mut().spawn(replaced).id();
    let stranger =
        character(&app, paths::MANNEQUIN).with_motion(load(&app, "motions/stranger.bvh"));
    let stranger = app.world_mut().spawn(stranger).id();
    let crowd: Vec<Entity> = (0..200)
        .map(|_| {
            let spec = character(&app, paths::MANNEQUIN);
            app.world_mut().spawn(spec).id()
        })
        .collect();

    // The template swapped for one without a skeleton (as a file changed on disk would be)
    // while its character is being fitted.
    assert!(update_until(&mut app, |w| matches!(
        w.get::<FitStatus>(replaced),
        Some(FitStatus::Fitting)
    )));
    let template = load::<CharacterTemplate>(&app, "templates/replaced.glb");
    let mut templates = app.world_mut().resource_mut::<Assets<CharacterTemplate>>();
    let box_template = templates.get(&rigid).unwrap().clone();
    templates.insert(template.id(), box_template).unwrap();
    // A fit is delivered a frame after it lands, unless its inputs changed before it landed:
    // told fitted in the first frame after the swap, it had landed before it (as the swap
    // can come after a fit's end while the character still says it is fitting), and the
    // failure must follow; told later, the old template's fit was delivered after the
    // change, which must not be.
    app.update();
    let landed_before_the_swap = app.world().resource::<Seen>().fitted.contains(&replaced);

    let mut all = crowd.clone();
    all.extend([replaced, stranger]);
    assert!(update_until(&mut app, |w| settled(w, &all)));
    // The app runs on, and no late result arrives.
    for _ in 0..30 {
        app.update();
        std::thread::sleep(Duration::from_millis(2));
    }
    let world = app.world();
    let Some(FitStatus::Failed(error)) = world.get::<FitStatus>(replaced) else {
        panic!(
            "the broken template: {:?}",
            world.get::<FitStatus>(replaced)
        );
    };
    eprintln!("the template replaced by a rigid one: {error}");
    let Some(FitStatus::Failed(error)) = world.get::<FitStatus>(stranger) else {
        panic!(
            "the motion matching nothing: {:?}",
            world.get::<FitStatus>(stranger)
        );
    };
    assert!(error.to_string().contains("motion `stranger`"), "{error}");
    let seen = app.world().resource::<Seen>();
    let fitted_first = usize::from(landed_before_the_swap);
    assert_eq!(
        seen.fitted.iter().filter(|&&e| e == replaced).count(),
        fitted_first,
        "the replaced template's character told fitted after the swap"
    );
    let expected = |e: Entity| 1 + if e == replaced { fitted_first } else { 0 };
    let twice: Vec<(Entity, usize, Vec<&String>)> = all
        .iter()
        .filter(|&&e| messages(&app, e) != expected(e))
        .map(|&e| {
            let failures = seen.failed.iter().filter(|(f, _)| *f == e).map(|(_, m)| m);
            (
                e,
                seen.fitted.iter().filter(|&&f| f == e).count(),
                failures.collect(),
            )
        })
        .collect();
    assert!(
        twice.is_empty(),
        "{} of {} characters not told exactly once (entity, times fitted, failures): {twice:?}",
        twice.len(),
        all.len()
    );
    let fitted = crowd
        .iter()
        .filter(|&&e| matches!(world.get::<FitStatus>(e), Some(FitStatus::Fitted)))
        .count();
    assert_eq!(fitted, crowd.len(), "every one of the crowd is fitted");
}

/// The child process of [`fitted_and_despawned_characters_give_their_memory_back`]: fits
/// and despawns characters in rounds, printing its resident memory after each.
#[test]
#[ignore = "the child process of fitted_and_despawned_characters_give_their_memory_back"]
fn memory_child() {
    let mut app = app_in(&child_folder());
    for round in 0..ROUNDS {
        let characters: Vec<Entity> = (0..PER_ROUND)
            .map(|_| {
                let spec = character(&app, paths::MANNEQUIN);
                app.world_mut().spawn(spec).id()
            })
            .collect();
        assert!(update_until(&mut app, |w| settled(w, &characters)));
        for entity in characters {
            app.world_mut().despawn(entity);
        }
        // Their assets go once their handles are dropped, a frame or two later.
        for _ in 0..10 {
            app.update();
        }
        app.world_mut().resource_mut::<Seen>().fitted.clear();
        println!("round {round}: {:.1} MiB resident", resident_mib());
    }
}

const ROUNDS: usize = 10;
const PER_ROUND: usize = 20;

fn resident_mib() -> f64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("Linux's /proc");
    let pages: f64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096.0 / (1 << 20) as f64
}

/// Fitting and despawning 200 characters, 20 at a time, leaves the resident memory within
/// 10% of where it was after the first 20 (what the first round leaves is the app's
/// working set: the shared template, picture and caches, the allocator's arenas). In a
/// process of its own, so no other test's memory is counted.
#[test]
fn fitted_and_despawned_characters_give_their_memory_back() {
    let stdout = run_child("memory_child", &folder("memory"));
    let curve: Vec<f64> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("round "))
        .filter_map(|l| l.split(": ").nth(1)?.split(' ').next()?.parse().ok())
        .collect();
    eprintln!("resident memory after each round of {PER_ROUND}: {curve:?} MiB");
    assert_eq!(curve.len(), ROUNDS, "{stdout}");
    let (first, last) = (curve[0], curve[ROUNDS - 1]);
    assert!(
        last <= first * 1.1,
        "resident memory grew from {first:.1} to {last:.1} MiB over {} characters",
        ROUNDS * PER_ROUND
    );
}
