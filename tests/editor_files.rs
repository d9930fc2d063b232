//! The editor's files, as a person uses them: an edited character (its pairs and pose)
//! saved to a project opens again to the same fit, bit for bit; a corrupt project is an
//! error in the UI that names it, and the file and the character open stay as they were; a
//! process killed during an edit loses at most the autosave interval, and its work is
//! offered back; a BVH from outside the asset folder is added to the motions (and one that
//! is not a motion changes nothing); the `.glb` is exported with the motions.

use crate::common::{asset_dir, output_dir};
use crate::editor::{act, act_in_background, assert_same_fit, editor, fitted, settle, texture};
use crate::plugin_fit::{app_with, update_until};
use bevy::prelude::*;
use bevy_picture_character::{
    core::{
        Correspondence,
        body::humanoid::{BodyJoint, Side},
        mask::CoverageMask,
        metrics::FitFigures,
    },
    defaults::paths,
    editor::{
        CharacterEditingPlugin, CharacterEditor, EditorAction, EditorFiles, Tool,
        files::{Notice, autosave_path},
        panels::{PathField, controls, project_controls},
    },
    plugin::{FitStatus, FittedPictureCharacter, PictureCharacterProject},
};
use egui_kittest::{Harness, kittest::Queryable};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The edited project, as the test folders hold it.
const PROJECT: &str = paths::ARMS_OUT_PROJECT;

/// A fresh asset folder for test `name` with the arms-out project, its template and motions.
pub(crate) fn project_folder(name: &str) -> PathBuf {
    folder_with_project(name, PROJECT)
}

/// A fresh asset folder for test `name` with `project` (one of the generated pictures'),
/// its picture and joints, the mannequin and the motions.
pub(crate) fn folder_with_project(name: &str, project_file: &str) -> PathBuf {
    let folder = output_dir().join("editor_files").join(name);
    let _ = std::fs::remove_dir_all(&folder);
    let project = Path::new(project_file).parent().unwrap();
    for file in [
        project_file,
        &format!("{}/cutout.png", project.display()),
        &format!("{}/char_cfg.yaml", project.display()),
        paths::MANNEQUIN,
        paths::WALK,
        paths::WAVE,
    ] {
        let to = folder.join(file);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(asset_dir().join(file), to).unwrap();
    }
    folder
}

/// An app editing the arms-out project in `folder`, autosaving every `autosave`, once the
/// editor has adopted the character.
fn editing(folder: &Path, autosave: Duration) -> (App, Entity) {
    editing_project(folder, PROJECT, autosave)
}

/// An app editing `project` in `folder`, autosaving every `autosave`, once the editor has
/// adopted the character.
pub(crate) fn editing_project(folder: &Path, project: &str, autosave: Duration) -> (App, Entity) {
    let mut app = app_with(folder, |app| {
        let mut files = EditorFiles::in_folder(folder);
        files.autosave_every = autosave;
        app.insert_resource(files)
            .add_plugins(CharacterEditingPlugin);
    });
    let project = app
        .world()
        .resource::<AssetServer>()
        .load(project.to_owned());
    let entity = app.world_mut().spawn(PictureCharacterProject(project)).id();
    assert!(update_until(&mut app, |w| adopted(w) == Some(entity)));
    (app, entity)
}

/// The character the editor edits, once adopted and refitted to its own correspondences.
fn adopted(world: &mut World) -> Option<Entity> {
    let entity = world.resource::<CharacterEditor>().edited()?;
    world
        .get::<FitStatus>(entity)
        .is_some_and(|s| matches!(s, FitStatus::Fitted))
        .then_some(entity)
}

pub(crate) fn files(app: &App) -> &EditorFiles {
    app.world().resource::<EditorFiles>()
}

pub(crate) fn done(app: &App) -> String {
    match &files(app).notice {
        Some(Notice::Done(done)) => done.clone(),
        other => panic!("the file action failed: {other:?}"),
    }
}

fn failed(app: &App) -> String {
    match &files(app).notice {
        Some(Notice::Failed(why)) => why.clone(),
        other => panic!("the file action should have failed: {other:?}"),
    }
}

/// Drags correspondence `index` `along` pixels along the outline, in two steps.
fn drag(app: &mut App, entity: Entity, index: usize, along: f32) {
    act(app, EditorAction::BeginDrag(index));
    for _ in 0..2 {
        let contour = fitted(app, entity).fit.contour.clone();
        let at = editor(app).correspondences()[index].picture;
        let to = contour.point_at(contour.arc_position(at) + along / 2.0);
        act(app, EditorAction::DragTo { index, to });
    }
    act(app, EditorAction::EndDrag);
    assert_eq!(editor(app).message, None);
}

/// Updates until the character being opened takes the edited one's place, or fails.
pub(crate) fn open(app: &mut App, path: &str) {
    act(app, EditorAction::Open(path.into()));
    assert!(update_until(app, |w| !w
        .resource::<EditorFiles>()
        .is_opening()));
    app.update();
    // The editor takes the fit over with its own correspondences: re-solved for them, then
    // settled in the background.
    assert!(update_until(app, |w| {
        let edited = w.resource::<CharacterEditor>().edited();
        edited
            .and_then(|entity| w.get::<FitStatus>(entity))
            .is_none_or(FitStatus::is_settled)
    }));
}

#[test]
fn a_saved_project_opens_to_the_same_fit_bit_for_bit() {
    let folder = project_folder("saved");
    let (mut app, entity) = editing(&folder, Duration::from_secs(600));
    assert!(!files(&app).is_unsaved(), "as opened");
    assert_eq!(files(&app).project.as_deref(), Some(PROJECT));
    drag(&mut app, entity, 2, 9.0);
    act(&mut app, EditorAction::Delete(5));
    // A joint turned by hand: fitted afresh, its pairs carried to the new outline.
    let turn = EditorAction::Turn {
        joint: BodyJoint::LowerArm(Side::Right),
        degrees: -15.0,
    };
    act_in_background(&mut app, entity, turn);
    assert_eq!(editor(&app).message, None);
    // And a stroke painted on the texture.
    let at = editor(&app).correspondences()[0].picture;
    act(&mut app, EditorAction::SetTool(Tool::Paint));
    act(&mut app, EditorAction::BeginStroke { at });
    act(
        &mut app,
        EditorAction::StrokeTo {
            at: at + Vec2::new(-8.0, 8.0),
        },
    );
    act(&mut app, EditorAction::EndStroke);
    assert!(files(&app).is_unsaved());
    let pairs: Vec<Correspondence> = editor(&app).correspondences().to_vec();
    let pose = editor(&app).pose().cloned();
    let paint = editor(&app).paint().cloned();
    let painted = texture(&app, entity);
    let before = fitted(&app, entity);

    let saved = "pictures/arms_out/edited.picchar.ron";
    act(&mut app, EditorAction::SaveAs(saved.into()));
    assert_eq!(done(&app), format!("saved {saved}"));
    assert!(!files(&app).is_unsaved());
    assert_eq!(files(&app).project.as_deref(), Some(saved));
    assert_eq!(files(&app).recent.first().map(String::as_str), Some(saved));
    let text = std::fs::read_to_string(folder.join(saved)).unwrap();
    // Paths relative to the project, the pose kept from the joints, the pairs listed.
    assert!(
        text.contains(r#"template: "../../templates/mannequin.glb""#),
        "{text}"
    );
    assert!(text.contains(r#"joints: "char_cfg.yaml""#), "{text}");
    assert!(text.contains("pose: {"), "{text}");
    assert!(text.contains("paint: ["), "{text}");
    assert_eq!(text.matches("Vertex(").count(), pairs.len(), "{text}");
    assert!(!folder.join(format!("{saved}.partial")).exists());

    // Opened in its place: the same correspondences and the same fit, bit for bit.
    open(&mut app, saved);
    let reopened = editor(&app).edited().expect("the saved project is edited");
    assert_ne!(reopened, entity);
    assert!(app.world().get_entity(entity).is_err(), "the old one went");
    assert_eq!(editor(&app).correspondences(), pairs);
    assert_eq!(editor(&app).pose().cloned(), pose);
    assert_eq!(editor(&app).paint().cloned(), paint);
    assert_eq!(texture(&app, reopened), painted);
    assert_same_fit(&fitted(&app, reopened), &before);
    assert_eq!(files(&app).project.as_deref(), Some(saved));
    assert!(!files(&app).is_unsaved(), "as saved");
    // Saved again unchanged, it is the same file.
    act(&mut app, EditorAction::Save);
    assert_eq!(std::fs::read_to_string(folder.join(saved)).unwrap(), text);
}

#[test]
fn a_corrupt_project_is_an_error_in_the_ui_and_changes_nothing() {
    let folder = project_folder("corrupt");
    let (mut app, entity) = editing(&folder, Duration::from_secs(600));
    let positions = fitted(&app, entity).fit.model.mesh.positions.clone();
    let broken = "pictures/arms_out/broken.picchar.ron";
    let bytes = b"(picture: \"cutout.png\", template: [1, 2".to_vec();
    std::fs::write(folder.join(broken), &bytes).unwrap();
    open(&mut app, broken);
    let message = editor(&app).message.clone().expect("the failure is said");
    assert!(message.contains(broken), "{message}");
    assert!(message.contains("not valid"), "{message}");
    assert_eq!(std::fs::read(folder.join(broken)).unwrap(), bytes);
    // The character open stays, as it was, and is still the one edited and saved.
    assert_eq!(editor(&app).edited(), Some(entity));
    assert_eq!(fitted(&app, entity).fit.model.mesh.positions, positions);
    assert_eq!(files(&app).project.as_deref(), Some(PROJECT));
    let world = app.world_mut();
    assert_eq!(
        world.query::<&FittedPictureCharacter>().iter(world).count(),
        1
    );

    // The panel shows it, in red, naming the file.
    {
        let world = app.world();
        let editor = world.resource::<CharacterEditor>();
        let status = world.get::<FitStatus>(entity).unwrap();
        let fitted = world.get::<FittedPictureCharacter>(entity);
        let harness = Harness::new_ui(|ui| {
            controls(
                ui,
                editor,
                Some((status, None, fitted)),
                &None,
                &mut Vec::new(),
            )
        });
        harness.get_by_label_contains(broken);
    }

    // Paths out of the folder, files that are not there, files of no known kind: refused.
    for (path, says) in [
        ("../../outside.picchar.ron", "outside the asset folder"),
        ("pictures/none.picchar.ron", "no such file"),
        ("templates/mannequin.glb", "open a project"),
    ] {
        act(&mut app, EditorAction::Open(path.into()));
        let why = failed(&app);
        assert!(why.contains(says), "{path}: {why}");
        assert!(!files(&app).is_opening());
    }
    // The notice is in the project panel, the field's path opened with its button.
    let files = files(&app).clone();
    let mut field = PathField("pictures/arms_out/cutout.png".into());
    let mut harness = Harness::new_ui_state(
        |ui, actions: &mut Vec<EditorAction>| project_controls(ui, &files, &mut field, actions),
        Vec::new(),
    );
    harness.get_by_label_contains("open a project");
    harness.get_by_label("Open").click();
    harness.run();
    assert_eq!(
        harness.state(),
        &[EditorAction::Open("pictures/arms_out/cutout.png".into())]
    );
}

/// The child process of [`a_kill_during_an_edit_loses_at_most_the_autosave_interval`]: edits
/// the project in the folder it is given, twice, and runs until it is killed.
#[test]
#[ignore = "the child process of a_kill_during_an_edit_loses_at_most_the_autosave_interval"]
fn autosave_child() {
    let folder = PathBuf::from(
        std::env::var_os("PICCHAR_AUTOSAVE_CHILD")
            .expect("run by its parent test, which names the folder"),
    );
    let (mut app, entity) = editing(&folder, AUTOSAVE);
    act(&mut app, EditorAction::Delete(0));
    let first = Instant::now();
    while first.elapsed() < 2 * AUTOSAVE {
        app.update();
    }
    drag(&mut app, entity, 3, 7.0);
    let pairs = editor(&app).correspondences().len();
    std::fs::write(folder.join("edited"), pairs.to_string()).unwrap();
    // Bounded, should the parent not kill it.
    let edited = Instant::now();
    while edited.elapsed() < Duration::from_secs(120) {
        app.update();
        std::thread::sleep(Duration::from_millis(5));
    }
}

const AUTOSAVE: Duration = Duration::from_millis(500);

#[test]
fn a_kill_during_an_edit_loses_at_most_the_autosave_interval() {
    let folder = project_folder("killed");
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["editor_files::autosave_child", "--exact", "--ignored"])
        .env("PICCHAR_AUTOSAVE_CHILD", &folder)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let marker = folder.join("edited");
    let start = Instant::now();
    while !marker.exists() && start.elapsed() < Duration::from_secs(120) {
        assert!(child.try_wait().unwrap().is_none(), "the child ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    let pairs: usize = std::fs::read_to_string(&marker).unwrap().parse().unwrap();
    // Killed one interval (and a margin for a frame) after its last edit.
    std::thread::sleep(AUTOSAVE + Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();

    let autosave = folder.join(autosave_path(PROJECT));
    let text = std::fs::read_to_string(&autosave).expect("the autosave is beside the project");
    assert_eq!(text.matches("Vertex(").count(), pairs, "{text}");
    // The project itself was not touched.
    assert_eq!(
        std::fs::read(folder.join(PROJECT)).unwrap(),
        std::fs::read(asset_dir().join(PROJECT)).unwrap()
    );

    // Opened again, the project offers the work back; recovered, it is the last edit.
    let (mut app, _) = editing(&folder, Duration::from_secs(600));
    let recovery = files(&app)
        .recovery
        .clone()
        .expect("the work is offered back");
    assert_eq!(recovery.autosave, autosave_path(PROJECT));
    act(&mut app, EditorAction::Recover);
    assert!(update_until(&mut app, |w| !w
        .resource::<EditorFiles>()
        .is_opening()));
    app.update();
    assert_eq!(editor(&app).correspondences().len(), pairs);
    assert_eq!(files(&app).project.as_deref(), Some(PROJECT));
    assert!(files(&app).is_unsaved(), "recovered, not saved");
    act(&mut app, EditorAction::Save);
    assert!(!autosave.exists(), "saved: the autosave goes");
}

#[test]
fn a_motion_from_outside_is_added_and_the_character_exported_with_it() {
    let folder = project_folder("motions");
    let (mut app, entity) = editing(&folder, Duration::from_secs(600));
    let clips = fitted(&app, entity).clips.len();
    let outside = output_dir().join("editor_files/dropped");
    std::fs::create_dir_all(&outside).unwrap();
    let dropped = outside.join("wave_again.bvh");
    std::fs::copy(asset_dir().join(paths::WAVE), &dropped).unwrap();
    let garbage = outside.join("garbage.bvh");
    std::fs::write(&garbage, "HIERARCHY\nROOT").unwrap();

    act(&mut app, EditorAction::AddMotion(garbage.clone()));
    assert!(failed(&app).contains("garbage.bvh"), "{}", failed(&app));
    app.update();
    assert!(matches!(
        app.world().get::<FitStatus>(entity),
        Some(FitStatus::Fitted)
    ));

    act(&mut app, EditorAction::AddMotion(dropped));
    assert!(
        done(&app).contains("motions/wave_again.bvh"),
        "{}",
        done(&app)
    );
    assert!(folder.join("motions/wave_again.bvh").is_file(), "copied in");
    assert!(update_until(&mut app, |w| {
        w.get::<FittedPictureCharacter>(entity)
            .is_some_and(|f| f.clips.len() == clips + 1)
    }));
    assert_eq!(editor(&app).edited(), Some(entity), "still edited");
    assert!(files(&app).is_unsaved());
    let names: Vec<String> = fitted(&app, entity)
        .clips
        .iter()
        .map(|(n, _)| n.clone())
        .collect();
    assert!(names.contains(&"wave_again".to_owned()), "{names:?}");

    act(
        &mut app,
        EditorAction::Export("exported/arms_out.glb".into()),
    );
    assert!(
        done(&app).contains(&format!("{} motions", clips + 1)),
        "{}",
        done(&app)
    );
    let (document, _, _) = gltf::import(folder.join("exported/arms_out.glb")).unwrap();
    assert_eq!(document.animations().count(), clips + 1);
    assert!(document.skins().count() == 1);

    // A file that is there is not replaced unasked: the first export to it is refused and
    // leaves it; the same export again, next, is the user's yes.
    let exported = folder.join("exported/arms_out.glb");
    std::fs::write(&exported, b"the user's own file").unwrap();
    act(
        &mut app,
        EditorAction::Export("exported/arms_out.glb".into()),
    );
    assert!(
        failed(&app).contains("exists: export to it again to replace it"),
        "{}",
        failed(&app)
    );
    assert_eq!(std::fs::read(&exported).unwrap(), b"the user's own file");
    act(
        &mut app,
        EditorAction::Export("exported/arms_out.glb".into()),
    );
    assert!(done(&app).starts_with("exported"), "{}", done(&app));
    assert!(gltf::Gltf::open(&exported).is_ok());

    act(&mut app, EditorAction::RemoveMotion(clips));
    assert!(update_until(&mut app, |w| {
        w.get::<FittedPictureCharacter>(entity)
            .is_some_and(|f| f.clips.len() == clips)
    }));
}

/// Issue 22: a picture with no joints beside it opens fitted to the joints found in its
/// outline; edited, it saves as pairs on that pose (`AutomaticPosed`), and the saved project
/// opens to the same fit, bit for bit.
#[test]
fn a_picture_without_joints_opens_fitted_to_the_joints_found_in_its_outline() {
    let folder = project_folder("found_joints");
    let picture = "pictures/alone/cutout.png";
    std::fs::create_dir_all(folder.join("pictures/alone")).unwrap();
    std::fs::copy(
        folder.join("pictures/arms_out/cutout.png"),
        folder.join(picture),
    )
    .unwrap();
    let (mut app, _) = editing(&folder, Duration::from_secs(600));
    open(&mut app, picture);
    let entity = editor(&app).edited().expect("the picture opened");
    let status = app.world().get::<FitStatus>(entity);
    assert!(matches!(status, Some(FitStatus::Fitted)), "{status:?}");
    let cutout = image::open(folder.join(picture)).unwrap().to_rgba8();
    let iou = FitFigures::measure(
        &fitted(&app, entity).fit,
        &CoverageMask::from_alpha(&cutout),
        None,
    )
    .iou;
    assert!(iou > 0.95, "IoU {iou}");

    drag(&mut app, entity, 0, 12.0);
    let saved = "pictures/alone/alone.picchar.ron";
    act(&mut app, EditorAction::SaveAs(saved.into()));
    assert_eq!(done(&app), format!("saved {saved}"));
    let text = std::fs::read_to_string(folder.join(saved)).unwrap();
    assert!(text.contains("AutomaticPosed("), "{text}");
    let edited = fitted(&app, entity).clone();
    open(&mut app, saved);
    let reopened = editor(&app).edited().unwrap();
    assert_same_fit(&fitted(&app, reopened), &edited);

    // A joint found, shown with how sure of it the estimate was, moved by hand: saved with
    // the joints listed in the project, and opened again to the same fit.
    let hand = BodyJoint::Hand(Side::Right);
    let shown = |app: &App| {
        let view = editor(app).view().unwrap();
        *view.joints.iter().find(|j| j.joint == hand).unwrap()
    };
    let found = shown(&app);
    assert!(
        found.confidence.is_some_and(|c| (0.0..=1.0).contains(&c)),
        "{found:?}"
    );
    let to = found.at + Vec2::new(0.0, 6.0);
    act(&mut app, EditorAction::MoveJoint { joint: hand, to });
    settle(&mut app, reopened);
    assert_eq!(editor(&app).message, None);
    assert_eq!(shown(&app).at, to);
    assert_eq!(shown(&app).confidence, None, "placed by hand");
    let moved = "pictures/alone/moved.picchar.ron";
    act(&mut app, EditorAction::SaveAs(moved.into()));
    assert_eq!(done(&app), format!("saved {moved}"));
    let text = std::fs::read_to_string(folder.join(moved)).unwrap();
    assert!(text.contains("Posed("), "{text}");
    assert!(text.contains("Hand(Right): ("), "{text}");
    let edited = fitted(&app, reopened).clone();
    open(&mut app, moved);
    let again = editor(&app).edited().unwrap();
    assert_eq!(shown(&app).at, to);
    assert_same_fit(&fitted(&app, again), &edited);
}
