//! The plugin in an app that loads assets but draws nothing: a `PictureCharacter` (or a
//! project file) becomes a fitted, skinned, textured character with its joints and clips;
//! bad inputs become `CharacterFitFailed` with the error, and no panic; a change during a fit
//! gives exactly one result, from the newest inputs; a failed refit keeps the last good fit;
//! a change of correspondences refits a playing character in place; a running fit tells its
//! stages.

use crate::common::{FOX, PIG, asset_app_with, asset_dir, height_under, output_dir, testdata};
use bevy::{
    animation::AnimationTargetId,
    asset::AssetPath,
    mesh::{VertexAttributeValues, skinning::SkinnedMesh},
    prelude::*,
};
use bevy_picture_character::{
    core::{
        CorrespondenceSource, MaskSource,
        body::humanoid::{Limb, Side},
        compose::{Placement, SceneModel},
        contour::{DEFAULT_SPACING, contour_loop},
        job::{JobError, JobStage},
        mask::CoverageMask,
        metrics::FitFigures,
        stick_figure::StickFigureError,
    },
    defaults::paths,
    plugin::{
        AnnotatedJoints, CharacterFitFailed, CharacterFitted, CharacterTemplate, CorrespondenceSet,
        FitProgress, FitStatus, FittedPictureCharacter, ListedInputs, PictureCharacter,
        PictureCharacterError, PictureCharacterProject, PictureProp, project::project_text,
    },
    prelude::{CharacterMaterial, PlayMotion},
};
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The messages the app sent, kept across frames.
#[derive(Resource, Default)]
pub(crate) struct Seen {
    pub fitted: Vec<Entity>,
    pub failed: Vec<(Entity, String)>,
}

fn collect(
    mut seen: ResMut<Seen>,
    mut fitted: MessageReader<CharacterFitted>,
    mut failed: MessageReader<CharacterFitFailed>,
) {
    seen.fitted.extend(fitted.read().map(|m| m.entity));
    seen.failed
        .extend(failed.read().map(|m| (m.entity, m.error.to_string())));
}

pub(crate) fn app_in(folder: &Path) -> App {
    app_with(folder, |_| {})
}

/// As [`app_in`], with `plugins` added before the app is finished.
pub(crate) fn app_with(folder: &Path, plugins: impl FnOnce(&mut App)) -> App {
    let mut app = asset_app_with(folder, plugins);
    app.init_resource::<Seen>().add_systems(PostUpdate, collect);
    app
}

/// Updates `app` until `done` holds (true) or a minute has passed (false).
pub(crate) fn update_until(app: &mut App, mut done: impl FnMut(&mut World) -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        app.update();
        if done(app.world_mut()) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}

pub(crate) fn settled(world: &World, entities: &[Entity]) -> bool {
    entities.iter().all(|&e| {
        matches!(
            world.get::<FitStatus>(e),
            Some(FitStatus::Fitted | FitStatus::Failed(_))
        )
    })
}

/// Spawns `spec` and updates `app` until it is fitted (failing the test otherwise).
fn spawn_fitted(app: &mut App, spec: PictureCharacter) -> Entity {
    let entity = app.world_mut().spawn(spec).id();
    assert!(update_until(app, |w| settled(w, &[entity])));
    let status = app.world().get::<FitStatus>(entity);
    assert!(matches!(status, Some(FitStatus::Fitted)), "{status:?}");
    entity
}

pub(crate) fn load<A: Asset>(app: &App, path: &str) -> Handle<A> {
    app.world().resource::<AssetServer>().load(path.to_owned())
}

/// A character folder's cut-out, fitted with the mannequin by its joints.
pub(crate) fn cutout_character(app: &App, folder: &str) -> PictureCharacter {
    PictureCharacter::new(
        load(app, &format!("{folder}/cutout.png")),
        load::<CharacterTemplate>(app, paths::MANNEQUIN),
        CorrespondenceSource::Joints(load::<AnnotatedJoints>(
            app,
            &format!("{folder}/char_cfg.yaml"),
        )),
    )
}

/// The bounding box of the character's coverage in a folder's mask.
fn mask_bounds(folder: &str) -> (Vec2, Vec2) {
    let mask = image::open(asset_dir().join(folder).join("mask.png"))
        .unwrap()
        .to_luma8();
    contour_loop(&CoverageMask::from_gray(&mask), DEFAULT_SPACING)
        .unwrap()
        .bounds()
}

#[test]
fn a_picture_character_becomes_a_skinned_textured_character_with_its_motion() {
    let mut app = app_in(&asset_dir());
    let spec = cutout_character(&app, paths::CHARACTERS[0]).with_motion(load(&app, paths::WALK));
    let entity = app.world_mut().spawn(spec).id();
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let world = app.world_mut();
    assert!(
        matches!(world.get::<FitStatus>(entity), Some(FitStatus::Fitted)),
        "{:?}",
        world.get::<FitStatus>(entity)
    );
    assert_eq!(world.resource::<Seen>().fitted, vec![entity]);
    let fitted = world.get::<FittedPictureCharacter>(entity).unwrap().clone();

    // The fit is of this picture: its contour spans the character's coverage.
    let (lo, hi) = fitted.fit.contour.bounds();
    let (mask_lo, mask_hi) = mask_bounds(paths::CHARACTERS[0]);
    assert!(lo.distance(mask_lo) < 2.0 && hi.distance(mask_hi) < 2.0);

    // The mesh: the fitted vertices, with texture coordinates and the skin.
    let vertices = fitted.fit.model.mesh.positions.len();
    let mesh = world.resource::<Assets<Mesh>>().get(&fitted.mesh).unwrap();
    assert_eq!(mesh.count_vertices(), vertices);
    assert!(mesh.attribute(Mesh::ATTRIBUTE_UV_0).is_some());
    assert!(matches!(
        mesh.attribute(Mesh::ATTRIBUTE_JOINT_INDEX),
        Some(VertexAttributeValues::Uint16x4(j)) if j.len() == vertices
    ));

    // The skeleton: named, parented joint entities with target ids, bound by the inverse
    // bind poses of the fitted rest pose.
    let skeleton = fitted.fit.model.skeleton.as_ref().unwrap();
    assert_eq!(fitted.joints.len(), skeleton.joints.len());
    for (joint, &e) in skeleton.joints.iter().zip(&fitted.joints) {
        assert_eq!(world.get::<Name>(e).unwrap().as_str(), joint.name);
        assert!(world.get::<AnimationTargetId>(e).is_some());
        let parent = world.get::<ChildOf>(e).unwrap().parent();
        let expected = joint.parent.map_or(fitted.body, |p| fitted.joints[p]);
        assert_eq!(parent, expected, "{}'s parent", joint.name);
    }
    let bindposes = world
        .resource::<Assets<bevy::mesh::skinning::SkinnedMeshInverseBindposes>>()
        .get(fitted.inverse_bindposes.as_ref().unwrap())
        .unwrap();
    assert_eq!(bindposes.len(), skeleton.joints.len());
    let skinned: Vec<&SkinnedMesh> = world.query::<&SkinnedMesh>().iter(world).collect();
    assert_eq!(skinned.len(), 1);
    assert_eq!(skinned[0].joints, fitted.joints);

    // The texture and its material; the walk as a clip, playing on the body.
    let texture = world
        .resource::<Assets<Image>>()
        .get(&fitted.texture)
        .unwrap();
    assert!(texture.width() > 100 && texture.height() > 100);
    let material = world
        .resource::<Assets<CharacterMaterial>>()
        .get(&fitted.material)
        .unwrap();
    assert_eq!(
        material.base.base_color_texture.as_ref(),
        Some(&fitted.texture)
    );
    assert_eq!(material.extension.texture_size, texture.size().as_vec2());
    assert_eq!(fitted.clips.len(), 1);
    assert_eq!(fitted.clips[0].0, "walk");
    let clip = world
        .resource::<Assets<AnimationClip>>()
        .get(&fitted.clips[0].1)
        .unwrap();
    assert!(clip.duration() > 0.5, "walk lasts {} s", clip.duration());
    assert_eq!(
        world.get::<PlayMotion>(fitted.body).unwrap().clip,
        fitted.clips[0].1
    );
}

#[test]
fn a_drawing_on_paper_is_fitted_with_the_mask_estimated_from_its_background() {
    let mut app = app_in(&asset_dir());
    let folder = paths::CHARACTERS[1];
    let spec = PictureCharacter {
        picture: load(&app, &format!("{folder}/texture.png")),
        mask: MaskSource::Automatic,
        ..cutout_character(&app, folder)
    };
    let entity = spawn_fitted(&mut app, spec);
    let world = app.world();
    let (lo, hi) = world
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .fit
        .contour
        .bounds();
    let (mask_lo, mask_hi) = mask_bounds(folder);
    assert!(
        lo.distance(mask_lo) < 3.0 && hi.distance(mask_hi) < 3.0,
        "the estimated outline spans {lo}–{hi}, the drawn mask {mask_lo}–{mask_hi}"
    );
}

#[test]
fn a_project_file_gives_the_character_its_motions_and_the_scene_its_props() {
    let mut app = app_in(&asset_dir());
    let walker = load(&app, paths::ARMS_OUT_PROJECT);
    let scene = load(&app, paths::ROOM_SCENE_PROJECT);
    let across = load(&app, paths::ARM_ACROSS_PROJECT);
    let walker = app.world_mut().spawn(PictureCharacterProject(walker)).id();
    let scene = app.world_mut().spawn(PictureCharacterProject(scene)).id();
    let across = app.world_mut().spawn(PictureCharacterProject(across)).id();
    let brushed = load(&app, paths::ARM_BRUSHED_PROJECT);
    let brushed = app.world_mut().spawn(PictureCharacterProject(brushed)).id();
    let mut stages = Vec::new();
    assert!(update_until(&mut app, |w| {
        let stage = w.get::<FitProgress>(scene).and_then(FitProgress::stage);
        if let Some(stage) = stage.filter(|s| stages.last() != Some(s)) {
            stages.push(stage);
        }
        settled(w, &[walker, scene, across, brushed])
    }));
    let world = app.world();
    assert_eq!(world.resource::<Seen>().failed, vec![]);
    // While it ran, the scene's fit told the stages it was in, in order, the longest (the
    // backdrop's completion) among them; fitted, it has no progress left. The stages are
    // seen once a frame, and a frame on a loaded machine can outlast the fit's own stage
    // (it was missed once in a run beside the whole suite), so that one is not asked for.
    assert!(stages.windows(2).all(|w| w[0] < w[1]), "{stages:?}");
    assert!(
        stages.len() >= 2 && stages.contains(&JobStage::Backdrop),
        "{stages:?}"
    );
    assert!(world.get::<FitProgress>(scene).is_none());

    let walker = world.get::<FittedPictureCharacter>(walker).unwrap();
    let names: Vec<&str> = walker.clips.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["walk", "wave"]);
    assert!(walker.props.is_empty() && walker.room.is_none());
    // The arm drawn across the body is fitted to its own mask (§3).
    let across = world.get::<FittedPictureCharacter>(across).unwrap();
    let limbs: Vec<Limb> = across.fit.parts.iter().map(|p| p.limb).collect();
    assert_eq!(limbs, [Limb::Arm(Side::Right)]);
    // So is the one marked by the brush's strokes alone.
    let marked = &world.get::<PictureCharacter>(brushed).unwrap().parts;
    assert!(marked.len() == 1 && marked[0].mask.is_none() && marked[0].strokes.0.len() == 2);
    let brushed = world.get::<FittedPictureCharacter>(brushed).unwrap();
    let limbs: Vec<Limb> = brushed.fit.parts.iter().map(|p| p.limb).collect();
    assert_eq!(limbs, [Limb::Arm(Side::Right)]);

    // The room: one prop (the books), the completed picture behind them as a wall and a
    // floor, the floor under the box.
    let room = world.get::<FittedPictureCharacter>(scene).unwrap();
    assert_eq!(room.props.len(), 1);
    let spawned = room.room.expect("the room");
    let laid_out = spawned.layout;
    // Each of the room's entities is among the fit's parts, which a new fit despawns.
    let parts: Vec<Entity> = room.parts().collect();
    assert!(spawned.entities().iter().all(|e| parts.contains(e)));
    let books = world.get::<Mesh3d>(room.props[0]).unwrap();
    let books_mesh = world.resource::<Assets<Mesh>>().get(&books.0).unwrap();
    let Some(VertexAttributeValues::Float32x3(books)) =
        books_mesh.attribute(Mesh::ATTRIBUTE_POSITION)
    else {
        panic!("the books' positions");
    };
    // The character stands on the books: their top, at the depth of its feet, is within a
    // picture pixel of its lowest point.
    let pixel = 1.0 / room.layout.view.scale;
    let character = &room.fit.model.mesh.positions;
    let lowest = character.iter().map(|p| p.y).fold(f32::MAX, f32::min);
    let feet: Vec<Vec3> = character
        .iter()
        .copied()
        .filter(|p| p.y < lowest + 2.0 * pixel)
        .collect();
    let (feet_lo, feet_hi) = feet.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| {
        (lo.min(p), hi.max(p))
    });
    let under_feet = (feet_lo + feet_hi) / 2.0;
    let top =
        height_under(books_mesh, under_feet.x, under_feet.z).expect("the books under the feet");
    assert!(
        (lowest - top).abs() < pixel,
        "feet at {lowest}, the books' top under them at {top} ({pixel} m a pixel)"
    );
    // The floor is under the books, the wall behind everything.
    let bottom = books.iter().map(|p| p[1]).fold(f32::MAX, f32::min);
    assert!((room.layout.ground_height - bottom).abs() < 1e-4);
    assert!((laid_out.floor_height - bottom).abs() < 1e-4);
    let z_backdrop = laid_out.wall_depth;
    assert!(books.iter().all(|p| p[2] > z_backdrop));
    assert!(
        room.fit
            .model
            .mesh
            .positions
            .iter()
            .all(|p| p.z > z_backdrop)
    );
}

/// The room with two characters, from its project: both fitted, the friend spawned with its
/// joints playing its own motion and standing on the floor; moved by its placement alone,
/// without a refit; and the character written back as a project holds both.
#[test]
fn a_project_of_two_characters_fits_both_and_writes_both_back() {
    let mut app = app_in(&asset_dir());
    let project = load(&app, paths::ROOM_PAIR_PROJECT);
    let entity = app.world_mut().spawn(PictureCharacterProject(project)).id();
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let world = app.world();
    assert_eq!(world.resource::<Seen>().failed, vec![]);
    let fitted = world.get::<FittedPictureCharacter>(entity).unwrap().clone();
    let [friend] = &fitted.companions[..] else {
        panic!("{} companions", fitted.companions.len());
    };
    let names: Vec<&str> = friend.clips.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["wave"]);
    assert!(world.get::<PlayMotion>(friend.body).is_some());
    assert!(fitted.parts().any(|part| part == friend.body));
    let drawn = world.get::<Transform>(friend.body).unwrap().translation;
    // Nearer the viewer than the first character, who stands on the books.
    assert!(drawn.z > 0.5, "{drawn}");

    let fits_before = world.resource::<Seen>().fitted.len();
    app.world_mut()
        .get_mut::<PictureCharacter>(entity)
        .unwrap()
        .companions[0]
        .placement
        .offset = (0.5, 0.0);
    app.update();
    app.update();
    let world = app.world();
    let moved = world.get::<Transform>(friend.body).unwrap().translation;
    assert!(
        moved.abs_diff_eq(drawn + Vec3::X * 0.5, 1e-4),
        "{drawn} → {moved}"
    );
    assert_eq!(world.resource::<Seen>().fitted.len(), fits_before);
    assert!(matches!(
        world.get::<FitStatus>(entity),
        Some(FitStatus::Fitted)
    ));

    let listed = ListedInputs {
        pairs: world.resource::<Assets<CorrespondenceSet>>(),
        joints: world.resource::<Assets<AnnotatedJoints>>(),
    };
    let spec = world.get::<PictureCharacter>(entity).unwrap();
    let text = project_text(
        spec,
        None,
        &listed,
        &AssetPath::from(paths::ROOM_PAIR_PROJECT),
    )
    .unwrap();
    for part in [
        "friend_mask.png",
        "friend_cfg.yaml",
        "../../motions/wave.bvh",
        "offset:(0.5,0.0)",
    ] {
        assert!(
            text.replace([' ', '\n'], "").contains(part),
            "{part} missing from {text}"
        );
    }
}

/// A folder of bad inputs beside copies of the good ones they go with.
fn bad_inputs() -> std::path::PathBuf {
    let dir = output_dir().join("plugin_bad_inputs");
    let pictures = dir.join("pictures");
    std::fs::create_dir_all(&pictures).unwrap();
    std::fs::create_dir_all(dir.join("templates")).unwrap();
    for file in [paths::MANNEQUIN, paths::BOX] {
        std::fs::copy(asset_dir().join(file), dir.join(file)).unwrap();
    }
    let good = asset_dir().join(paths::CHARACTERS[0]);
    for file in ["cutout.png", "char_cfg.yaml"] {
        std::fs::copy(good.join(file), pictures.join(file)).unwrap();
    }
    // Bytes that start like a PNG and then stop.
    std::fs::write(
        pictures.join("corrupt.png"),
        b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR",
    )
    .unwrap();
    image::RgbaImage::new(64, 64)
        .save(pictures.join("empty.png"))
        .unwrap();
    image::GrayImage::from_pixel(50, 40, image::Luma([255]))
        .save(pictures.join("small_mask.png"))
        .unwrap();
    // A round blob: an outline with no limbs to find.
    image::RgbaImage::from_fn(64, 64, |x, y| {
        let inside = (x as f32 - 32.0).hypot(y as f32 - 32.0) < 20.0;
        image::Rgba([200, 100, 50, if inside { 255 } else { 0 }])
    })
    .save(pictures.join("blob.png"))
    .unwrap();
    std::fs::write(
        pictures.join("outside.picchar.ron"),
        r#"(picture: "../../secret.png", template: "../templates/mannequin.glb",
            correspondences: Joints("char_cfg.yaml"))"#,
    )
    .unwrap();
    std::fs::write(
        pictures.join("one_joint.picchar.ron"),
        r#"(picture: "cutout.png", template: "../templates/mannequin.glb",
            correspondences: Joints({Hips: (200.0, 300.0)}))"#,
    )
    .unwrap();
    dir
}

#[test]
fn bad_inputs_fail_with_an_error_that_names_them_and_nothing_panics() {
    let mut app = app_in(&bad_inputs());
    let joints = || CorrespondenceSource::Joints(load(&app, "pictures/char_cfg.yaml"));
    let mannequin = || load::<CharacterTemplate>(&app, paths::MANNEQUIN);
    let cases: Vec<(&str, PictureCharacter)> = vec![
        (
            "a corrupt PNG",
            PictureCharacter::new(load(&app, "pictures/corrupt.png"), mannequin(), joints()),
        ),
        (
            "an empty mask",
            PictureCharacter::new(load(&app, "pictures/empty.png"), mannequin(), joints()),
        ),
        (
            "a mask of another size",
            PictureCharacter::new(load(&app, "pictures/cutout.png"), mannequin(), joints())
                .with_mask(load(&app, "pictures/small_mask.png")),
        ),
        (
            "automatic correspondences for a figure without limbs",
            PictureCharacter::new(
                load(&app, "pictures/blob.png"),
                mannequin(),
                CorrespondenceSource::Automatic,
            ),
        ),
        (
            "a template without a skin, given joints",
            PictureCharacter::new(
                load(&app, "pictures/cutout.png"),
                load(&app, paths::BOX),
                joints(),
            ),
        ),
        (
            "a missing template",
            PictureCharacter::new(
                load(&app, "pictures/cutout.png"),
                load(&app, "templates/none.glb"),
                joints(),
            ),
        ),
    ];
    let mut entities: Vec<(&str, Entity)> = cases
        .into_iter()
        .map(|(name, spec)| (name, app.world_mut().spawn(spec).id()))
        .collect();
    let outside = load(&app, "pictures/outside.picchar.ron");
    entities.push((
        "a project with a path outside the asset folder",
        app.world_mut().spawn(PictureCharacterProject(outside)).id(),
    ));
    let one_joint = load(&app, "pictures/one_joint.picchar.ron");
    entities.push((
        "a project listing too few joints",
        app.world_mut()
            .spawn(PictureCharacterProject(one_joint))
            .id(),
    ));
    let all: Vec<Entity> = entities.iter().map(|&(_, e)| e).collect();
    assert!(update_until(&mut app, |w| settled(w, &all)));

    let world = app.world();
    let failed = &world.resource::<Seen>().failed;
    assert!(world.resource::<Seen>().fitted.is_empty());
    for (case, entity) in &entities {
        let Some(FitStatus::Failed(error)) = world.get::<FitStatus>(*entity) else {
            panic!("{case}: {:?}", world.get::<FitStatus>(*entity));
        };
        eprintln!("{case}: {error}");
        let messages: Vec<&String> = failed
            .iter()
            .filter(|(e, _)| e == entity)
            .map(|(_, m)| m)
            .collect();
        assert_eq!(messages, [&error.to_string()], "{case}: one message");
        assert!(world.get::<FittedPictureCharacter>(*entity).is_none());
        let expected = match *case {
            "a corrupt PNG" => {
                matches!(**error, PictureCharacterError::Asset { input: "picture", ref path, .. } if path.contains("corrupt.png"))
            }
            "an empty mask" => matches!(**error, PictureCharacterError::Job(JobError::Fit(_))),
            "a mask of another size" => {
                matches!(
                    **error,
                    PictureCharacterError::Job(JobError::MaskSize { width: 50, .. })
                )
            }
            "automatic correspondences for a figure without limbs" => {
                matches!(
                    **error,
                    PictureCharacterError::Job(JobError::StickFigure(
                        StickFigureError::TooFewEnds { .. }
                    ))
                )
            }
            "a template without a skin, given joints" => {
                matches!(**error, PictureCharacterError::Job(JobError::Fit(_)))
            }
            "a missing template" => matches!(
                **error,
                PictureCharacterError::Asset {
                    input: "template",
                    ..
                }
            ),
            "a project listing too few joints" => error
                .to_string()
                .contains("the listed joints have no Chest"),
            _ => error.to_string().contains("outside the asset folder"),
        };
        assert!(expected, "{case}: {error:?}");
    }
}

#[test]
fn a_change_during_a_fit_gives_one_result_from_the_newest_inputs() {
    let mut app = app_in(&asset_dir());
    let first = cutout_character(&app, paths::CHARACTERS[0]);
    let second = cutout_character(&app, paths::CHARACTERS[1]);
    let entity = app.world_mut().spawn(first).id();
    assert!(update_until(&mut app, |w| matches!(
        w.get::<FitStatus>(entity),
        Some(FitStatus::Fitting)
    )));
    app.world_mut().entity_mut(entity).insert(second);
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    // A few frames more: the dropped fit never arrives.
    for _ in 0..20 {
        app.update();
        std::thread::sleep(Duration::from_millis(5));
    }
    let world = app.world();
    assert_eq!(world.resource::<Seen>().fitted, vec![entity]);
    let fitted = world.get::<FittedPictureCharacter>(entity).unwrap();
    let (lo, hi) = fitted.fit.contour.bounds();
    let (mask_lo, mask_hi) = mask_bounds(paths::CHARACTERS[1]);
    assert!(
        lo.distance(mask_lo) < 2.0 && hi.distance(mask_hi) < 2.0,
        "the fit is of the second picture"
    );
    let (first_lo, first_hi) = mask_bounds(paths::CHARACTERS[0]);
    assert!(first_lo.distance(mask_lo) + first_hi.distance(mask_hi) > 10.0);
}

#[test]
fn a_change_to_an_input_asset_fits_the_character_again() {
    let mut app = app_in(&asset_dir());
    let spec = cutout_character(&app, paths::CHARACTERS[0]);
    let CorrespondenceSource::Joints(joints) = spec.correspondences.clone() else {
        unreachable!()
    };
    let entity = app.world_mut().spawn(spec).id();
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let before = app
        .world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .fit
        .clone();
    // The joints edited (as a file reloaded would be): all moved 6 px down.
    for point in app
        .world_mut()
        .resource_mut::<Assets<AnnotatedJoints>>()
        .get_mut(&joints)
        .unwrap()
        .0
        .values_mut()
    {
        point.y += 6.0;
    }
    app.update();
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let world = app.world();
    assert_eq!(world.resource::<Seen>().fitted, vec![entity, entity]);
    let after = &world.get::<FittedPictureCharacter>(entity).unwrap().fit;
    assert_ne!(
        after.pinned, before.pinned,
        "the refit used the moved joints"
    );
}

#[test]
fn a_placed_character_and_prop_stand_where_placed_and_move_without_a_refit() {
    let mut app = app_in(&asset_dir());
    let room = paths::ROOM_SCENE;
    let books = PictureProp {
        mask: load(&app, &format!("{room}/books_mask.png")),
        template: load(&app, paths::BOX),
        placement: Placement {
            offset: (-1.0, 0.5),
            ..Placement::default()
        },
    };
    let mut spec = PictureCharacter::new(
        load(&app, &format!("{room}/picture.png")),
        load::<CharacterTemplate>(&app, paths::MANNEQUIN),
        CorrespondenceSource::Joints(load(&app, &format!("{room}/char_cfg.yaml"))),
    )
    .with_mask(load(&app, &format!("{room}/character_mask.png")))
    .with_prop(books);
    spec.placement = Placement {
        offset: (0.8, -0.3),
        turn: 90.0,
        scale: 1.5,
    };
    let entity = spawn_fitted(&mut app, spec);
    let world = app.world();
    let fitted = world.get::<FittedPictureCharacter>(entity).unwrap().clone();
    let lowest = |positions: &[Vec3]| positions.iter().map(|p| p.y).fold(f32::MAX, f32::min);
    let placed = |app: &App, entity: Entity| *app.world().get::<Transform>(entity).unwrap();
    // The character's feet moved along the ground, its lowest point still on the floor, and
    // turned a quarter about them: its front (+z) faces +x.
    let body = placed(&app, fitted.body);
    let feet_before = lowest(&fitted.fit.model.mesh.positions);
    let positions: Vec<Vec3> = fitted
        .fit
        .model
        .mesh
        .positions
        .iter()
        .map(|&p| body.transform_point(p))
        .collect();
    assert!((lowest(&positions) - feet_before).abs() < 1e-4);
    assert!(
        (body.rotation * Vec3::Z).abs_diff_eq(Vec3::X, 1e-5),
        "{:?}",
        body.rotation
    );
    assert!((body.scale - Vec3::splat(1.5)).length() < 1e-5);
    let books = placed(&app, fitted.props[0]);
    assert!(
        books
            .translation
            .abs_diff_eq(Vec3::new(-1.0, 0.0, 0.5), 1e-4),
        "{books:?}"
    );

    // Moved again: no fit, the character where it now stands.
    let told = app.world().resource::<Seen>().fitted.len();
    app.world_mut()
        .get_mut::<PictureCharacter>(entity)
        .unwrap()
        .placement = Placement::default();
    for _ in 0..3 {
        app.update();
    }
    let world = app.world();
    assert!(matches!(
        world.get::<FitStatus>(entity),
        Some(FitStatus::Fitted)
    ));
    let after = world.get::<FittedPictureCharacter>(entity).unwrap();
    assert!(Arc::ptr_eq(&after.fit, &fitted.fit), "not fitted again");
    assert_eq!(world.resource::<Seen>().fitted.len(), told);
    assert!(
        placed(&app, fitted.body)
            .to_matrix()
            .abs_diff_eq(Mat4::IDENTITY, 1e-5)
    );
}

/// The scene-space positions of `body`'s hips (its joint the clip translates) over `frames`
/// frames of a thirtieth of a second each.
fn hips_path(app: &mut App, hips: Entity, frames: usize) -> Vec<Vec3> {
    (0..frames)
        .map(|_| {
            app.update();
            app.world()
                .get::<GlobalTransform>(hips)
                .unwrap()
                .translation()
        })
        .collect()
}

#[test]
fn a_travelling_character_stops_at_a_props_side() {
    use bevy::time::TimeUpdateStrategy;
    let mut app = app_in(&asset_dir());
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        1.0 / 30.0,
    )));
    // A box drawn beside the cut-out's feet, standing on the same floor (its mask made here,
    // as linear data).
    let folder = paths::CHARACTERS[0];
    let cutout = image::open(asset_dir().join(folder).join("cutout.png"))
        .unwrap()
        .to_rgba8();
    let (width, height) = cutout.dimensions();
    let drawn = |x: u32, y: u32| cutout.get_pixel(x, y).0[3] > 128;
    let feet_row = (0..height)
        .rev()
        .find(|&y| (0..width).any(|x| drawn(x, y)))
        .unwrap();
    let right = (0..width)
        .rev()
        .find(|&x| (0..height).any(|y| drawn(x, y)))
        .unwrap();
    let box_mask = image::GrayImage::from_fn(width, height, |x, y| {
        let inside = (right + 5..(right + 80).min(width)).contains(&x)
            && (feet_row - 90..=feet_row).contains(&y);
        image::Luma([if inside { 255 } else { 0 }])
    });
    let mask = app
        .world_mut()
        .resource_mut::<Assets<Image>>()
        .add(Image::from_dynamic(
            box_mask.into(),
            false,
            bevy::asset::RenderAssetUsages::all(),
        ));
    let mut spec = cutout_character(&app, folder)
        .with_motion(load(&app, paths::WALK))
        .with_prop(PictureProp {
            mask,
            template: load(&app, paths::BOX),
            placement: Placement::default(),
        });
    spec.root_motion = true;
    let entity = spawn_fitted(&mut app, spec);
    let fitted = app
        .world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .clone();
    let skeleton = fitted.fit.model.skeleton.as_ref().unwrap();
    let hips = skeleton
        .joints
        .iter()
        .position(|j| j.name.contains("Hips") || j.name.contains("hips"))
        .map(|j| fitted.joints[j])
        .expect("a hips joint");

    let stopped = walks_up_to_the_prop(&mut app, entity, SceneModel::Prop(0), hips);
    eprintln!("the walk stopped {stopped:.3} m from the box's side");
}

/// How near the hips of a body walking with its motion's travel come to the side of the
/// prop `model` of `entity`'s scene, once the prop is placed 0.6 m ahead of them in the way
/// the walk goes; they must never go into it, and must come within 0.3 m of it.
fn walks_up_to_the_prop(app: &mut App, entity: Entity, model: SceneModel, hips: Entity) -> f32 {
    let prop = (app.world().get::<FittedPictureCharacter>(entity))
        .and_then(|fitted| fitted.entity_of(model))
        .unwrap();
    // Beside the path, the walk travels freely: the way it goes, and how far in a second.
    let free = hips_path(app, hips, 30);
    let way = (free[29] - free[0]).with_y(0.0);
    assert!(way.length() > 0.3, "the walk travels {way}");
    let way = way.normalize();

    // The box put in the path, 0.6 m ahead of where the hips are now.
    let books_at = |app: &App| {
        let mesh = &app.world().get::<Mesh3d>(prop).unwrap().0;
        let mesh = app.world().resource::<Assets<Mesh>>().get(mesh).unwrap();
        let Some(VertexAttributeValues::Float32x3(positions)) =
            mesh.attribute(Mesh::ATTRIBUTE_POSITION)
        else {
            panic!("the box's positions");
        };
        let placed = app.world().get::<GlobalTransform>(prop).unwrap();
        positions
            .iter()
            .map(|&p| placed.transform_point(Vec3::from(p)))
            .fold((Vec2::MAX, Vec2::MIN), |(lo, hi), p| {
                (lo.min(p.xz()), hi.max(p.xz()))
            })
    };
    let (lo, hi) = books_at(app);
    let start = app
        .world()
        .get::<GlobalTransform>(hips)
        .unwrap()
        .translation();
    let target = start + way * 0.6 + way * (hi - lo).max_element() / 2.0;
    let moved = target.xz() - (lo + hi) / 2.0;
    app.world_mut()
        .get_mut::<PictureCharacter>(entity)
        .unwrap()
        .place(
            model,
            Placement {
                offset: (moved.x, moved.y),
                ..Placement::default()
            },
        );
    app.update();
    let (lo, hi) = books_at(app);
    let blocked = hips_path(app, hips, 45);
    // The hips never went into the box, and came up to its side.
    let inside = |p: &Vec3| p.x > lo.x && p.x < hi.x && p.z > lo.y && p.z < hi.y;
    assert!(
        !blocked.iter().any(inside),
        "walked into the box at {lo}..{hi}"
    );
    let nearest = blocked
        .iter()
        .map(|p| {
            let outside = (lo - p.xz()).max(p.xz() - hi).max(Vec2::ZERO);
            outside.length()
        })
        .fold(f32::MAX, f32::min);
    assert!(nearest < 0.3, "stopped {nearest} m short of the box");
    nearest
}

/// The friend of the room with two characters, walking with its motion's travel, stops at
/// the books' side as the first character would.
#[test]
fn a_travelling_companion_stops_at_a_props_side() {
    use bevy::time::TimeUpdateStrategy;
    let mut app = app_in(&asset_dir());
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        1.0 / 30.0,
    )));
    let project = load(&app, paths::ROOM_PAIR_PROJECT);
    let entity = app.world_mut().spawn(PictureCharacterProject(project)).id();
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let walk = load(&app, paths::WALK);
    let mut spec = app.world().get::<PictureCharacter>(entity).unwrap().clone();
    spec.root_motion = true;
    spec.companions[0].motions = vec![walk];
    app.world_mut().entity_mut(entity).insert(spec);
    assert!(update_until(&mut app, |w| {
        settled(w, &[entity]) && w.resource::<Seen>().fitted.len() == 2
    }));
    let friend = app
        .world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .companions[0]
        .clone();
    let hips = (friend.joints.iter().copied())
        .find(|&joint| {
            let name = app
                .world()
                .get::<Name>(joint)
                .unwrap()
                .as_str()
                .to_lowercase();
            name.contains("hips")
        })
        .expect("a hips joint");
    let stopped = walks_up_to_the_prop(&mut app, entity, SceneModel::Prop(0), hips);
    eprintln!("the friend's walk stopped {stopped:.3} m from the books' side");
}

#[test]
fn a_failed_refit_keeps_the_last_good_fit() {
    let mut app = app_in(&asset_dir());
    let spec = cutout_character(&app, paths::CHARACTERS[0]);
    let entity = app.world_mut().spawn(spec.clone()).id();
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let body = app
        .world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .body;
    // A template without a skin cannot be fitted to joints.
    let broken = PictureCharacter {
        template: load(&app, paths::BOX),
        ..spec
    };
    app.world_mut().entity_mut(entity).insert(broken);
    assert!(update_until(&mut app, |w| matches!(
        w.get::<FitStatus>(entity),
        Some(FitStatus::Failed(_))
    )));
    let world = app.world();
    assert_eq!(
        world.get::<FittedPictureCharacter>(entity).unwrap().body,
        body
    );
    assert!(world.get_entity(body).is_ok());
    assert_eq!(world.resource::<Seen>().failed.len(), 1);
}

/// The entities whose `CharacterFitted` an observer on them saw.
#[derive(Resource, Default)]
struct Observed(Vec<Entity>);

/// How far the walk on `body` has played (seconds), once its player has started.
pub(crate) fn walk_elapsed(world: &mut World, body: Entity) -> Option<f32> {
    let player = world.get::<AnimationPlayer>(body)?;
    player.playing_animations().next().map(|(_, a)| a.elapsed())
}

#[test]
fn a_change_of_correspondences_refits_a_playing_character_in_place() {
    let mut app = app_in(&asset_dir());
    app.init_resource::<Observed>();
    let spec = cutout_character(&app, paths::CHARACTERS[0]).with_motion(load(&app, paths::WALK));
    let entity = app.world_mut().spawn(spec.clone()).id();
    app.world_mut().entity_mut(entity).observe(
        |fitted: On<CharacterFitted>, mut observed: ResMut<Observed>| {
            observed.0.push(fitted.entity);
        },
    );
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let first = app
        .world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .clone();
    assert_eq!(app.world().resource::<Observed>().0, [entity]);
    assert!(update_until(&mut app, |w| walk_elapsed(w, first.body)
        .is_some_and(|t| t > 0.1)));

    // The first fit's correspondences as a file, the first moved 8 px along the outline.
    let contour = &first.fit.contour;
    let mut pairs = first.fit.pinned_correspondences();
    pairs[0].picture = contour.point_at(contour.arc_position(pairs[0].picture) + 8.0);
    let file = app
        .world_mut()
        .resource_mut::<Assets<CorrespondenceSet>>()
        .add(CorrespondenceSet(pairs));
    let played = walk_elapsed(app.world_mut(), first.body).unwrap();
    // On the same pose: the joints kept.
    let joints = spec.correspondences.joints().unwrap().clone();
    app.world_mut().entity_mut(entity).insert(PictureCharacter {
        correspondences: CorrespondenceSource::Posed {
            joints,
            pairs: file.clone(),
        },
        ..spec
    });
    // Re-solved in the frame of the change (nothing factored), the mesh asset holding it.
    app.update();
    let refitted = |app: &App| {
        app.world()
            .get::<FittedPictureCharacter>(entity)
            .unwrap()
            .clone()
    };
    let resolved = refitted(&app);
    assert!(matches!(
        app.world().get::<FitStatus>(entity),
        Some(FitStatus::Settling)
    ));
    assert_ne!(
        resolved.fit.pinned, first.fit.pinned,
        "the moved pair was used"
    );
    let timings = resolved.fit.timings;
    assert_eq!(
        (timings.contour, timings.silhouette, timings.factor),
        (0.0, 0.0, 0.0)
    );
    assert!(timings.solve > 0.0);
    let meshes = app.world().resource::<Assets<Mesh>>();
    let Some(VertexAttributeValues::Float32x3(positions)) = meshes
        .get(&resolved.mesh)
        .unwrap()
        .attribute(Mesh::ATTRIBUTE_POSITION)
    else {
        panic!("the mesh's positions");
    };
    assert!(
        (resolved.fit.model.mesh.positions.iter().zip(positions))
            .all(|(p, q)| p.distance(Vec3::from(*q)) < 1e-6),
        "the mesh asset holds the re-solved vertices"
    );
    assert_eq!(app.world().resource::<Observed>().0, [entity]);
    // Then the skin fitted afresh in the background, on the outline and silhouette loop of
    // the first fit, in its place: one message for the refit.
    assert!(update_until(&mut app, |w| matches!(
        w.get::<FitStatus>(entity),
        Some(FitStatus::Fitted)
    )));
    let second = refitted(&app);
    assert_eq!(app.world().resource::<Seen>().fitted, [entity, entity]);
    assert_eq!(app.world().resource::<Observed>().0, [entity, entity]);
    assert_eq!(second.fit.pinned, resolved.fit.pinned);
    let timings = second.fit.timings;
    assert_eq!((timings.contour, timings.silhouette), (0.0, 0.0));
    assert!(timings.factor > 0.0 && timings.solve > 0.0);
    // The same entities and assets, their contents the refit's.
    assert_eq!(
        (second.body, &second.joints, &second.mesh, &second.clips),
        (first.body, &first.joints, &first.mesh, &first.clips)
    );
    let world = app.world_mut();
    assert!(first.joints.iter().all(|&j| world.get_entity(j).is_ok()));
    let mesh = world.resource::<Assets<Mesh>>().get(&second.mesh).unwrap();
    let Some(VertexAttributeValues::Float32x3(positions)) =
        mesh.attribute(Mesh::ATTRIBUTE_POSITION)
    else {
        panic!("the mesh's positions");
    };
    let moved = second.fit.model.mesh.positions.iter().zip(positions);
    assert!(
        moved
            .clone()
            .all(|(p, q)| p.distance(Vec3::from(*q)) < 1e-6)
    );
    assert!(
        first
            .fit
            .model
            .mesh
            .positions
            .iter()
            .zip(positions)
            .any(|(p, q)| p.distance(Vec3::from(*q)) > 1e-4),
        "the mesh asset holds the refitted vertices"
    );
    let bones = &second.fit.model.skeleton.as_ref().unwrap().joints;
    let hand = bones
        .iter()
        .position(|j| j.name.ends_with("LeftHand"))
        .unwrap();
    let placed = world
        .get::<Transform>(second.joints[hand])
        .unwrap()
        .translation;
    let parent_rest = bones[bones[hand].parent.unwrap()].rest;
    let expected = (parent_rest.inverse() * bones[hand].rest).w_axis.truncate();
    assert!(
        placed.distance(expected) < 1e-5,
        "the joints moved to the refit's rest"
    );
    // The walk played on through the refit.
    let playing = walk_elapsed(world, first.body).unwrap();
    assert!(
        playing >= played,
        "the walk was at {played} s, then {playing} s"
    );

    // The file edited (as one reloaded would be): refitted in place again.
    let moved_back = first.fit.pinned[0].1;
    app.world_mut()
        .resource_mut::<Assets<CorrespondenceSet>>()
        .get_mut(&file)
        .unwrap()
        .0[0]
        .picture = moved_back;
    assert!(update_until(&mut app, |w| w.resource::<Observed>().0.len() == 3));
    let third = refitted(&app);
    assert_eq!((third.body, &third.mesh), (first.body, &first.mesh));
    assert_eq!(third.fit.timings.contour, 0.0);
    assert!(third.fit.pinned[0].1.distance(moved_back) < 1e-3);
}

#[test]
fn correspondences_changed_frame_after_frame_are_each_re_solved_and_the_last_set_settled() {
    let mut app = app_in(&asset_dir());
    let spec = cutout_character(&app, paths::CHARACTERS[0]);
    let entity = spawn_fitted(&mut app, spec.clone());
    let first = app
        .world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .fit
        .clone();
    let joints = spec.correspondences.joints().unwrap().clone();
    let contour = &first.contour;
    let mut pairs = first.pinned_correspondences();
    let start = contour.arc_position(pairs[0].picture);
    let mut last = None;
    // A game moving one correspondence 3 px a frame, as fast as the settles can't keep up.
    for step in 1..=4 {
        pairs[0].picture = contour.point_at(start + 3.0 * step as f32);
        let file = app
            .world_mut()
            .resource_mut::<Assets<CorrespondenceSet>>()
            .add(CorrespondenceSet(pairs.clone()));
        let moved = PictureCharacter {
            correspondences: CorrespondenceSource::Posed {
                joints: joints.clone(),
                pairs: file,
            },
            ..spec.clone()
        };
        app.world_mut().entity_mut(entity).insert(moved.clone());
        app.update();
        let world = app.world();
        assert!(matches!(
            world.get::<FitStatus>(entity),
            Some(FitStatus::Settling)
        ));
        let fit = &world.get::<FittedPictureCharacter>(entity).unwrap().fit;
        let target = fit.pinned.iter().map(|p| p.1);
        assert!(
            target.clone().any(|t| t.distance(pairs[0].picture) < 1e-3),
            "step {step} re-solved in its frame"
        );
        last = Some(moved);
    }
    assert!(update_until(&mut app, |w| matches!(
        w.get::<FitStatus>(entity),
        Some(FitStatus::Fitted)
    )));
    let settled = app
        .world()
        .get::<FittedPictureCharacter>(entity)
        .unwrap()
        .fit
        .clone();
    assert!(settled.timings.factor > 0.0, "the skin fitted afresh");
    assert!(
        app.world().resource::<Seen>().fitted.len() == 2,
        "one message for the moves"
    );
    // What settles is what a first fit of the last set gives, vertex for vertex.
    let fresh = spawn_fitted(&mut app, last.unwrap());
    let fresh = &app
        .world()
        .get::<FittedPictureCharacter>(fresh)
        .unwrap()
        .fit;
    assert_eq!(settled.pinned, fresh.pinned);
    assert_eq!(settled.model.mesh.positions, fresh.model.mesh.positions);
}

/// Issue 22's four-legged drawing in the plugin: the pig fitted by the Fox from the joints
/// found in its outline, then given its annotation, which refits it in place (a new pose on
/// the same template and outline, in the background): the same entities, fitted as well.
#[test]
fn a_four_legged_drawing_is_fitted_in_the_plugin_and_refitted_in_place_to_its_annotation() {
    let Some(data) = testdata(
        "a_four_legged_drawing_is_fitted_in_the_plugin_and_refitted_in_place_to_its_annotation",
    ) else {
        return;
    };
    let mut app = app_in(&data);
    let pig = PIG;
    let spec = PictureCharacter {
        mask: MaskSource::Image(load(&app, &format!("{pig}/mask.png"))),
        ..PictureCharacter::new(
            load(&app, &format!("{pig}/texture.png")),
            load::<CharacterTemplate>(&app, FOX),
            CorrespondenceSource::Automatic,
        )
    };
    let entity = app.world_mut().spawn(spec).id();
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let mask = CoverageMask::from_gray(
        &image::open(data.join(pig).join("mask.png"))
            .unwrap()
            .to_luma8(),
    );
    let figures = |app: &App| {
        let world = app.world();
        assert_eq!(world.resource::<Seen>().failed, vec![]);
        let fitted = world.get::<FittedPictureCharacter>(entity).unwrap();
        assert!(fitted.fit.body.as_ref().unwrap().is_four_legged());
        let iou = FitFigures::measure(&fitted.fit, &mask, None).iou;
        (fitted.body, fitted.joints.clone(), iou)
    };
    let (body, joints, found_iou) = figures(&app);
    assert!(found_iou > 0.93, "IoU {found_iou} from the joints found");

    let annotated = load::<AnnotatedJoints>(&app, &format!("{pig}/char_cfg.yaml"));
    app.world_mut()
        .get_mut::<PictureCharacter>(entity)
        .unwrap()
        .correspondences = CorrespondenceSource::Joints(annotated);
    assert!(update_until(&mut app, |w| {
        matches!(w.get::<FitStatus>(entity), Some(FitStatus::Refitting))
    }));
    assert!(update_until(&mut app, |w| settled(w, &[entity])));
    let (body_after, joints_after, annotated_iou) = figures(&app);
    eprintln!(
        "pig: IoU {found_iou:.4} from the joints found, {annotated_iou:.4} from the annotation"
    );
    assert_eq!((body_after, joints_after), (body, joints));
    assert!(
        annotated_iou > 0.93,
        "IoU {annotated_iou} from the annotation"
    );
    assert_ne!(annotated_iou, found_iou);
}

/// Issue 22: a cut-out and a template are enough for the plugin too; the fit to the joints
/// found in the outline covers the cut-out as the fit to the annotated joints does.
#[test]
fn a_cut_out_is_fitted_from_the_joints_found_in_its_outline() {
    let mut app = app_in(&asset_dir());
    let annotated = cutout_character(&app, paths::CHARACTERS[0]);
    let automatic = PictureCharacter {
        correspondences: CorrespondenceSource::Automatic,
        ..annotated.clone()
    };
    let entities = [annotated, automatic].map(|spec| app.world_mut().spawn(spec).id());
    assert!(update_until(&mut app, |w| settled(w, &entities)));
    let cutout = image::open(asset_dir().join(paths::CHARACTERS[0]).join("cutout.png"))
        .unwrap()
        .to_rgba8();
    let mask = CoverageMask::from_alpha(&cutout);
    let [by_hand, by_outline] = entities.map(|entity| {
        let world = app.world();
        assert!(matches!(
            world.get::<FitStatus>(entity),
            Some(FitStatus::Fitted)
        ));
        let fit = &world.get::<FittedPictureCharacter>(entity).unwrap().fit;
        FitFigures::measure(fit, &mask, None).iou
    });
    eprintln!("IoU {by_outline:.4} from the joints found, {by_hand:.4} from the annotated");
    assert!(
        by_outline >= by_hand - 0.02,
        "{by_outline} against {by_hand}"
    );
}
