//! The command-line tool, run as a user runs it: `fit` on the project's drawing and the real
//! ones writes a `.glb` that reads back with its texture and motions and a report with every
//! field, `retarget` adds a motion to such a file (or any skinned one) that keeps the character
//! upright, `compose` writes a project's whole scene with its room and camera, and `render`
//! draws that file turning and walking; bad input exits with 1 and names the file, bad usage with 2; nothing is overwritten
//! without `--force`; every command has `--help`.

use crate::common::{
    FOX, PIG, RENDER_LOCK, asset_dir, first_primitive, gpu_or_skip, output_dir, png_files, testdata,
};
use bevy::math::{Mat4, Quat, Vec3};
use bevy_picture_character::{
    core::{subdivide::subdivide, template::load_template},
    defaults::paths,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tool(arguments: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_picture-character"))
        .args(arguments)
        .output()
        .expect("run picture-character")
}

/// A JSON file the tool wrote (a report).
fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// `fit` of `picture` to `template` by `joints`, written to `out`, nothing more.
fn fit_arguments<'a>(
    picture: &'a str,
    template: &'a str,
    joints: &'a str,
    out: &'a str,
) -> [&'a str; 9] {
    [
        "fit",
        "--picture",
        picture,
        "--template",
        template,
        "--joints",
        joints,
        "--out",
        out,
    ]
}

fn cli_dir() -> PathBuf {
    let dir = output_dir().join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(path: &Path) -> String {
    path.to_str().unwrap().to_owned()
}

/// `fit` on the drawing in `folder` (texture.png, mask.png, char_cfg.yaml) with the walk;
/// returns the report.
fn fit_drawing(name: &str, folder: &Path) -> serde_json::Value {
    let (out, report) = (
        cli_dir().join(format!("{name}.glb")),
        cli_dir().join(format!("{name}.json")),
    );
    let output = tool(&[
        "fit",
        "--picture",
        &text(&folder.join("texture.png")),
        "--mask",
        &text(&folder.join("mask.png")),
        "--template",
        &text(&asset_dir().join(paths::MANNEQUIN)),
        "--joints",
        &text(&folder.join("char_cfg.yaml")),
        "--motion",
        &text(&asset_dir().join(paths::WALK)),
        "--out",
        &text(&out),
        "--report",
        &text(&report),
        "--dump-problem",
        &text(&cli_dir().join(format!("{name}_problem"))),
        "--force",
    ]);
    assert!(output.status.success(), "{name}: {}", stderr(&output));
    let (document, _, images) = gltf::import(&out).unwrap();
    assert_eq!(document.animations().count(), 1, "{name}: the walk");
    assert_eq!(images.len(), 1, "{name}: the texture");
    // The skin fit's problem: every pinned vertex of the mesh has a target.
    let problem = cli_dir().join(format!("{name}_problem"));
    let obj = std::fs::read_to_string(problem.join("mesh.obj")).unwrap();
    let vertices = obj.lines().filter(|l| l.starts_with("v ")).count();
    // The bridges between the template's touching pieces, as lines between its vertices.
    let bridges: Vec<Vec<usize>> = obj
        .lines()
        .filter_map(|l| l.strip_prefix("l "))
        .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect();
    let template = load_template(&asset_dir().join(paths::MANNEQUIN), &Default::default()).unwrap();
    assert_eq!(bridges.len(), template.mesh.bridges.len(), "{name}");
    assert!(
        bridges
            .iter()
            .all(|b| b.len() == 2 && b.iter().all(|&v| (1..=vertices).contains(&v)))
    );
    let constraints: serde_json::Value =
        serde_json::from_slice(&std::fs::read(problem.join("constraints.json")).unwrap()).unwrap();
    let pinned = constraints["pinned"].as_array().unwrap();
    assert!(pinned.len() > 100, "{name}: {} pinned", pinned.len());
    assert_eq!(
        pinned.len(),
        constraints["targets"].as_array().unwrap().len()
    );
    assert!(
        pinned
            .iter()
            .all(|v| (v.as_u64().unwrap() as usize) < vertices)
    );
    let report = read_json(&report);
    eprintln!("{name}: {report}");
    report
}

#[test]
fn fit_writes_a_character_and_its_report() {
    let mut drawings = vec![(
        "arms_out".to_string(),
        asset_dir().join(paths::CHARACTERS[0]),
    )];
    if let Some(data) = testdata("fit_writes_a_character_and_its_report") {
        for name in ["char1", "char2", "char4"] {
            drawings.push((
                name.into(),
                data.join("characters/animated-drawings").join(name),
            ));
        }
    }
    for (name, folder) in drawings {
        let report = fit_drawing(&name, &folder);
        for field in [
            "vertices",
            "triangles",
            "silhouette_iou",
            "silhouette_bound_iou",
            "folded_triangles",
            "folded_fraction",
            "joints_inside_mask",
            "joint_error_rel",
            "texture_psnr_db",
        ] {
            assert!(report.get(field).is_some(), "{name}: no {field}");
        }
        for stage in [
            "contour",
            "silhouette",
            "correspond",
            "factor",
            "solve",
            "skeleton",
            "thickness",
            "texture",
            "total",
        ] {
            let ms = report["timings_ms"][stage].as_f64();
            assert!(ms.is_some_and(|ms| ms >= 0.0), "{name}: timing {stage}");
        }
        assert!(report["silhouette_iou"].as_f64().unwrap() > 0.85, "{name}");
        assert!(report["joint_error_rel"].as_f64().unwrap() < 0.06, "{name}");
        // Issue 5's 28 dB at least (an exact match is reported as 100).
        let psnr = report["texture_psnr_db"].as_f64().unwrap();
        assert!((28.0..=100.0).contains(&psnr), "{name}: {psnr}");
    }
}

#[test]
fn bad_input_and_bad_usage_are_told_apart() {
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let picture = text(&folder.join("texture.png"));
    let template = text(&asset_dir().join(paths::MANNEQUIN));
    let joints = text(&folder.join("char_cfg.yaml"));
    let out = cli_dir().join("kept.glb");
    std::fs::write(&out, b"what the user made").unwrap();

    // An existing output is kept without --force.
    let kept = tool(&fit_arguments(&picture, &template, &joints, &text(&out)));
    assert_eq!(kept.status.code(), Some(1));
    assert!(stderr(&kept).contains("--force"), "{}", stderr(&kept));
    assert_eq!(std::fs::read(&out).unwrap(), b"what the user made");

    // A corrupt picture and a missing template: exit 1, naming the file.
    let corrupt = cli_dir().join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let fresh = text(&cli_dir().join("never.glb"));
    for (arguments, named) in [
        (
            vec!["--picture", &text(&corrupt), "--template", &template],
            "corrupt.png",
        ),
        (
            vec!["--picture", &picture, "--template", "missing.glb"],
            "missing.glb",
        ),
    ] {
        let mut all = vec!["fit"];
        all.extend(arguments);
        all.extend(["--joints", &joints, "--out", &fresh]);
        let output = tool(&all);
        assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
        assert!(stderr(&output).contains(named), "{}", stderr(&output));
    }
    // The opaque drawing without its mask: the picture's alpha covers everything.
    let opaque = tool(&fit_arguments(&picture, &template, &joints, &fresh));
    assert_eq!(opaque.status.code(), Some(1));
    assert!(stderr(&opaque).contains("mask"), "{}", stderr(&opaque));
    assert!(!Path::new(&fresh).exists(), "no output from a failed fit");

    // Usage: automatic correspondences as well as joints, a file of no known kind.
    let mut both = fit_arguments(&picture, &template, &joints, &fresh).to_vec();
    both.push("--auto");
    let mut too_fine = fit_arguments(&picture, &template, &joints, &fresh).to_vec();
    too_fine.extend(["--subdivide", "9"]);
    for arguments in [
        both,
        too_fine,
        vec!["inspect", &picture],
        vec!["transmogrify"],
    ] {
        let output = tool(&arguments);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{arguments:?}: {}",
            stderr(&output)
        );
    }
}

#[test]
fn a_template_subdivided_on_request_is_fitted_as_finely() {
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let mannequin = asset_dir().join(paths::MANNEQUIN);
    let (out, report) = (cli_dir().join("fine.glb"), cli_dir().join("fine.json"));
    let [picture, mask, joints, template, out_text, report_text] = [
        &folder.join("texture.png"),
        &folder.join("mask.png"),
        &folder.join("char_cfg.yaml"),
        &mannequin,
        &out,
        &report,
    ]
    .map(|path| text(path));
    let mut arguments = fit_arguments(&picture, &template, &joints, &out_text).to_vec();
    arguments.extend([
        "--mask",
        &mask,
        "--report",
        &report_text,
        "--subdivide",
        "2",
        "--force",
    ]);
    let output = tool(&arguments);
    assert!(output.status.success(), "{}", stderr(&output));
    let expected = subdivide(&load_template(&mannequin, &Default::default()).unwrap(), 2);
    let report = read_json(&report);
    assert_eq!(
        report["vertices"].as_u64().unwrap() as usize,
        expected.mesh.positions.len()
    );
    // The character written is the subdivided one (its seams may split vertices).
    let (positions, _) = first_primitive(&out);
    assert!(positions.len() >= expected.mesh.positions.len());
    assert!(report["silhouette_iou"].as_f64().unwrap() > 0.95);
}

#[test]
fn every_command_has_help_and_inspect_shows_skeletons() {
    for arguments in [
        vec!["--help"],
        vec!["fit", "--help"],
        vec!["compose", "--help"],
        vec!["inspect", "--help"],
    ] {
        let output = tool(&arguments);
        assert!(output.status.success(), "{arguments:?}");
        assert!(String::from_utf8_lossy(&output.stdout).contains("Usage"));
    }
    let walk = text(&asset_dir().join(paths::WALK));
    let mannequin = text(&asset_dir().join(paths::MANNEQUIN));
    let shown = tool(&["inspect", &walk]);
    let shown = String::from_utf8_lossy(&shown.stdout);
    assert!(
        shown.contains("60 frames") && shown.contains("LeftUpLeg"),
        "{shown}"
    );
    let mapped = tool(&["inspect", &walk, "--against", &mannequin]);
    assert!(mapped.status.success(), "{}", stderr(&mapped));
    let mapped = String::from_utf8_lossy(&mapped.stdout);
    assert!(mapped.contains("LeftForeArm"), "{mapped}");
}

#[test]
fn compose_writes_the_room_scene_whole_and_refuses_a_project_that_leaves_its_folder() {
    let out = cli_dir().join("composed_room.glb");
    let project = text(&asset_dir().join(paths::ROOM_SCENE_PROJECT));
    let output = tool(&["compose", &project, "--out", &text(&out), "--force"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let (document, _, _) = gltf::import(&out).unwrap();
    let names: Vec<String> = document
        .nodes()
        .filter(|node| node.mesh().is_some())
        .filter_map(|node| node.name().map(str::to_owned))
        .collect();
    assert_eq!(
        names,
        [
            "composed_room_mesh",
            "composed_room_prop_0_mesh",
            "composed_room_room_mesh",
            "composed_room_plain_wall_mesh",
            "composed_room_ground_mesh"
        ]
    );
    let animations: Vec<_> = document.animations().filter_map(|a| a.name()).collect();
    assert_eq!(animations, ["walk"]);
    let camera = document.cameras().next().expect("the matching camera");
    let gltf::camera::Projection::Perspective(lens) = camera.projection() else {
        panic!("a perspective camera");
    };
    assert!((lens.aspect_ratio().unwrap() - 960.0 / 720.0).abs() < 1e-4);
    assert!(
        document
            .extensions_used()
            .any(|extension| extension == "KHR_materials_unlit")
    );
    // Written again only with --force.
    let again = tool(&["compose", &project, "--out", &text(&out)]);
    assert_eq!(again.status.code(), Some(1));
    assert!(stderr(&again).contains("--force"), "{}", stderr(&again));

    // Placed elsewhere: the skeleton under a node that moves it, the books' mesh moved.
    let assets = cli_dir().join("compose_placed/assets");
    for (from, to) in [
        ("picture.png", "room/picture.png"),
        ("character_mask.png", "room/character_mask.png"),
        ("books_mask.png", "room/books_mask.png"),
        ("char_cfg.yaml", "room/char_cfg.yaml"),
    ] {
        let to = assets.join(to);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(asset_dir().join(paths::ROOM_SCENE).join(from), to).unwrap();
    }
    std::fs::create_dir_all(assets.join("templates")).unwrap();
    for template in [paths::MANNEQUIN, paths::BOX] {
        std::fs::copy(asset_dir().join(template), assets.join(template)).unwrap();
    }
    let placed_project = assets.join("room/placed.picchar.ron");
    std::fs::write(
        &placed_project,
        r#"(picture: "picture.png", mask: Image("character_mask.png"),
            template: "../templates/mannequin.glb", correspondences: Joints("char_cfg.yaml"),
            props: [(mask: "books_mask.png", template: "../templates/box.glb",
                     placement: (offset: (-1.0, 0.5)))],
            backdrop: true, placement: (offset: (1.0, 0.0), turn: 90.0))"#,
    )
    .unwrap();
    let placed_out = cli_dir().join("composed_placed.glb");
    let output = tool(&[
        "compose",
        &text(&placed_project),
        "--out",
        &text(&placed_out),
        "--force",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let (document, _, _) = gltf::import(&placed_out).unwrap();
    let node = |name: &str| {
        document
            .nodes()
            .find(|node| node.name() == Some(name))
            .unwrap_or_else(|| panic!("no node {name}"))
    };
    let (_, turned, _) = node("composed_placed_placement").transform().decomposed();
    let turned = Quat::from_array(turned);
    assert!((turned * Vec3::Z).abs_diff_eq(Vec3::X, 1e-5), "{turned}");
    let (moved, _, _) = node("composed_placed_prop_0_mesh").transform().decomposed();
    assert!(Vec3::from(moved).abs_diff_eq(Vec3::new(-1.0, 0.0, 0.5), 1e-5));

    // A project whose picture is outside the asset folder: refused, naming the field.
    let folder = cli_dir().join("compose_bad/assets/scene");
    std::fs::create_dir_all(&folder).unwrap();
    let leaving = folder.join("leaving.picchar.ron");
    std::fs::write(
        &leaving,
        r#"(picture: "../../outside.png", template: "t.glb", correspondences: Automatic)"#,
    )
    .unwrap();
    let refused = tool(&[
        "compose",
        &text(&leaving),
        "--out",
        &text(&folder.join("x.glb")),
    ]);
    assert_eq!(refused.status.code(), Some(1), "{}", stderr(&refused));
    assert!(
        stderr(&refused).contains("picture") && stderr(&refused).contains("leaving.picchar.ron"),
        "{}",
        stderr(&refused)
    );
    assert!(!folder.join("x.glb").exists());
    // One the asset folder given does not hold: a usage error.
    let elsewhere = text(&cli_dir().join("compose_bad/assets/scene"));
    let outside = tool(&[
        "compose",
        &project,
        "--assets",
        &elsewhere,
        "--out",
        &text(&folder.join("y.glb")),
    ]);
    assert_eq!(outside.status.code(), Some(2), "{}", stderr(&outside));
    assert!(
        stderr(&outside).contains("--assets"),
        "{}",
        stderr(&outside)
    );
}

#[test]
fn render_draws_the_fitted_character_turning_and_walking() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !gpu_or_skip("render_draws_the_fitted_character_turning_and_walking") {
        return;
    }
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let out = cli_dir().join("render");
    let _ = std::fs::remove_dir_all(&out);
    let character = text(&cli_dir().join("rendered.glb"));
    let (picture, template, joints) = (
        text(&folder.join("texture.png")),
        text(&asset_dir().join(paths::MANNEQUIN)),
        text(&folder.join("char_cfg.yaml")),
    );
    let mut arguments = fit_arguments(&picture, &template, &joints, &character).to_vec();
    let (mask, walk) = (
        text(&folder.join("mask.png")),
        text(&asset_dir().join(paths::WALK)),
    );
    arguments.extend(["--mask", &mask, "--motion", &walk, "--force"]);
    let fitted = tool(&arguments);
    assert!(fitted.status.success(), "{}", stderr(&fitted));

    let (turntable, walking) = (text(&out.join("turntable")), text(&out.join("walk")));
    let turn = [
        "render",
        "--character",
        &character,
        "--out",
        &turntable,
        "--turntable",
    ];
    for arguments in [
        turn.to_vec(),
        vec![
            "render",
            "--character",
            &character,
            "--out",
            &walking,
            "--frames",
            "3",
        ],
    ] {
        let output = tool(&arguments);
        assert!(
            output.status.success(),
            "{arguments:?}: {}",
            stderr(&output)
        );
    }
    // The sky is the stage's; a character covers a good part of every frame.
    let sky = [158u8, 190, 225];
    let mut walked: Vec<image::RgbaImage> = Vec::new();
    for frame in [
        "turntable/turntable_front",
        "turntable/turntable_side",
        "walk/frame_0000",
        "walk/frame_0002",
    ] {
        let picture = image::open(out.join(format!("{frame}.png")))
            .unwrap()
            .to_rgba8();
        assert_eq!(picture.dimensions(), (640, 800));
        let upper = picture.height() / 2;
        let not_sky = (0..upper)
            .flat_map(|y| (0..picture.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let p = picture.get_pixel(x, y);
                (0..3).any(|c| p[c].abs_diff(sky[c]) > 12)
            })
            .count();
        eprintln!("{frame}: {not_sky} pixels of the upper half are not sky");
        assert!(not_sky > 5000, "{frame}: the character is missing");
        if frame.starts_with("walk") {
            walked.push(picture);
        }
    }
    // The walk moves: two frames apart, the character is not where it was.
    let moved = walked[0]
        .pixels()
        .zip(walked[1].pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        moved > 1000,
        "only {moved} pixels changed between walk frames"
    );

    // Frames of a file without motions, and an existing frame without --force: input errors.
    let still = text(&asset_dir().join(paths::MANNEQUIN));
    let no_motion = tool(&[
        "render",
        "--character",
        &still,
        "--out",
        &walking,
        "--frames",
        "2",
        "--force",
    ]);
    assert_eq!(no_motion.status.code(), Some(1), "{}", stderr(&no_motion));
    let again = tool(&turn);
    assert_eq!(again.status.code(), Some(1));
    assert!(stderr(&again).contains("--force"), "{}", stderr(&again));
}

#[test]
fn a_folder_of_drawings_is_fitted_in_one_run() {
    let batch = cli_dir().join("batch");
    let _ = std::fs::remove_dir_all(&batch);
    let (drawings, out) = (batch.join("drawings"), batch.join("out"));
    std::fs::create_dir_all(&drawings).unwrap();
    let mut expected = vec![("arms_out", true)];
    std::os::unix::fs::symlink(
        asset_dir().join(paths::CHARACTERS[0]),
        drawings.join("arms_out"),
    )
    .unwrap();
    if let Some(data) = testdata("a_folder_of_drawings_is_fitted_in_one_run") {
        // char6 is a four-legged animal: its annotation cannot drive a humanoid, and says so.
        for (name, fits) in [("char1", true), ("char6", false)] {
            let folder = data.join("characters/animated-drawings").join(name);
            std::os::unix::fs::symlink(folder, drawings.join(name)).unwrap();
            expected.push((name, fits));
        }
    }
    let output = tool(&[
        "fit",
        "--drawings",
        &text(&drawings),
        "--template",
        &text(&asset_dir().join(paths::MANNEQUIN)),
        "--out",
        &text(&out),
    ]);
    let table = String::from_utf8_lossy(&output.stdout);
    eprintln!("{table}");
    let all_fit = expected.iter().all(|&(_, fits)| fits);
    assert_eq!(
        output.status.code(),
        Some(if all_fit { 0 } else { 1 }),
        "{}",
        stderr(&output)
    );
    for (name, fits) in expected {
        let row = table
            .lines()
            .find(|l| l.starts_with(name))
            .expect("a row a drawing");
        assert_eq!(!row.contains("failed"), fits, "{row}");
        if name == "char6" {
            assert!(
                row.contains("stand on 4 legs but the template on 2"),
                "{row}"
            );
        }
        assert_eq!(out.join(format!("{name}.glb")).exists(), fits, "{name}");
        assert_eq!(out.join(format!("{name}.json")).exists(), fits, "{name}");
    }
}

#[test]
fn a_drawing_without_a_mask_is_fitted_to_the_mask_estimated_from_its_paper() {
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let (out, report) = (
        cli_dir().join("auto_mask.glb"),
        cli_dir().join("auto_mask.json"),
    );
    let output = tool(&[
        "fit",
        "--picture",
        &text(&folder.join("texture.png")),
        "--mask",
        "auto",
        "--template",
        &text(&asset_dir().join(paths::MANNEQUIN)),
        "--joints",
        &text(&folder.join("char_cfg.yaml")),
        "--out",
        &text(&out),
        "--report",
        &text(&report),
        "--force",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let report = read_json(&report);
    let iou = report["silhouette_iou"].as_f64().unwrap();
    eprintln!("arms out on its paper, mask estimated: IoU {iou:.4}");
    assert!(iou > 0.95, "IoU {iou}");
}

/// World-space positions of the named nodes of a glTF file in the first key of animation
/// `animation`: the rest pose of the node hierarchy with the animated rotations and
/// translations of that key put in.
fn posed_at_first_key(path: &Path, animation: usize, names: &[&str]) -> Vec<Vec3> {
    use gltf::animation::util::ReadOutputs;
    let (document, buffers, _) = gltf::import(path).unwrap();
    let mut locals: Vec<(Vec3, Quat, Vec3)> = document
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            (Vec3::from(t), Quat::from_array(r), Vec3::from(s))
        })
        .collect();
    let animation = document.animations().nth(animation).unwrap();
    for channel in animation.channels() {
        let node = channel.target().node().index();
        let reader = channel.reader(|b| Some(&buffers[b.index()]));
        match reader.read_outputs().unwrap() {
            ReadOutputs::Rotations(r) => {
                locals[node].1 = Quat::from_array(r.into_f32().next().unwrap())
            }
            ReadOutputs::Translations(mut t) => locals[node].0 = Vec3::from(t.next().unwrap()),
            _ => {}
        }
    }
    let mut parents = vec![None; locals.len()];
    for node in document.nodes() {
        for child in node.children() {
            parents[child.index()] = Some(node.index());
        }
    }
    names
        .iter()
        .map(|name| {
            let mut n = document
                .nodes()
                .find(|node| node.name() == Some(name))
                .unwrap_or_else(|| panic!("no node {name}"))
                .index();
            let mut world = Mat4::IDENTITY;
            loop {
                let (t, r, s) = locals[n];
                world = Mat4::from_scale_rotation_translation(s, r, t) * world;
                match parents[n] {
                    Some(p) => n = p,
                    None => break,
                }
            }
            world.transform_point3(Vec3::ZERO)
        })
        .collect()
}

#[test]
fn retarget_adds_a_motion_to_a_character_file_and_keeps_it_upright() {
    let wave = text(&asset_dir().join(paths::WAVE));
    // The project's mannequin, and a Khronos model whose skeleton hangs under a node turning
    // its Z-up authoring upright.
    let mut characters = vec![(
        asset_dir().join(paths::MANNEQUIN),
        ["Head", "Hips", "LeftFoot"],
    )];
    if let Some(data) = testdata("retarget_adds_a_motion_to_a_character_file_and_keeps_it_upright")
    {
        characters.push((
            data.join("gltf/khronos/CesiumMan.glb"),
            [
                "Skeleton_neck_joint_2",
                "Skeleton_torso_joint_1",
                "leg_joint_L_5",
            ],
        ));
    }
    for (character, [head, hips, foot]) in characters {
        let name = character.file_stem().unwrap().to_string_lossy().to_string();
        let out = cli_dir().join(format!("{name}_waving.glb"));
        let output = tool(&[
            "retarget",
            "--motion",
            &wave,
            "--character",
            &text(&character),
            "--out",
            &text(&out),
            "--force",
        ]);
        assert!(output.status.success(), "{name}: {}", stderr(&output));
        let (before, _, _) = gltf::import(&character).unwrap();
        let (after, _, _) = gltf::import(&out).unwrap();
        assert_eq!(after.animations().count(), before.animations().count() + 1);
        assert_eq!(
            first_primitive(&out).0.len(),
            first_primitive(&character).0.len(),
            "{name}: the mesh is kept"
        );
        let added = after.animations().count() - 1;
        let skin_joints: Vec<usize> = after
            .skins()
            .flat_map(|s| s.joints().map(|j| j.index()).collect::<Vec<_>>())
            .collect();
        assert!(
            after
                .animations()
                .nth(added)
                .unwrap()
                .channels()
                .all(|c| skin_joints.contains(&c.target().node().index())),
            "{name}: the motion moves the skin's joints"
        );
        // In the file's world (Y up), the waving character stands: head over hips over feet,
        // its feet near where they were at rest.
        let posed = posed_at_first_key(&out, added, &[head, hips, foot]);
        let rest = posed_at_rest(&character, &[head, foot]);
        let height = rest[0].y - rest[1].y;
        eprintln!(
            "{name}: head, hips and foot at the wave's first key {posed:?}; rest height {height:.3}"
        );
        assert!(
            posed[0].y > posed[1].y && posed[1].y > posed[2].y,
            "{name}: upright"
        );
        assert!(
            (posed[2].y - rest[1].y).abs() < 0.1 * height,
            "{name}: the foot at {} against {} at rest",
            posed[2].y,
            rest[1].y
        );
    }
}

/// World-space positions of the named nodes in the file's rest pose.
fn posed_at_rest(path: &Path, names: &[&str]) -> Vec<Vec3> {
    let (document, _, _) = gltf::import(path).unwrap();
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .unwrap();
    let mut found = vec![Vec3::ZERO; names.len()];
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(i) = names.iter().position(|n| node.name() == Some(n)) {
            found[i] = world.transform_point3(Vec3::ZERO);
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    found
}

/// Correspondences a person would place on a cut-out standing with its arms down: the top of
/// the head, the outermost points of the hands and the lowest points of the feet, each found
/// on the alpha (the character's left on the picture's right).
fn cutout_landmarks(cutout: &image::RgbaImage) -> String {
    let (w, h) = cutout.dimensions();
    let opaque: Vec<(u32, u32)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| cutout.get_pixel(x, y).0[3] >= 128)
        .collect();
    let top = opaque
        .iter()
        .min_by_key(|p| (p.1, (p.0 as i32 - w as i32 / 2).abs()))
        .unwrap();
    let bottom = opaque.iter().map(|p| p.1).max().unwrap();
    let foot = |right_of_centre: bool| {
        opaque
            .iter()
            .filter(|p| p.1 + 2 >= bottom && (p.0 >= w / 2) == right_of_centre)
            .min_by_key(|p| (p.0 as i32 - w as i32 / 2).abs().wrapping_neg())
            .unwrap()
    };
    let hand = |right: bool| {
        opaque
            .iter()
            .filter(|p| p.1 > h / 3 && p.1 < bottom * 4 / 5)
            .max_by_key(|p| if right { p.0 as i32 } else { -(p.0 as i32) })
            .unwrap()
    };
    let pair = |name: &str, &(x, y): &(u32, u32)| {
        format!("(template: Landmark(\"{name}\"), picture: ({x}.5, {y}.5)),")
    };
    format!(
        "(correspondences: [{} {} {} {} {}])",
        pair("head_top", top),
        pair("right_hand", hand(false)),
        pair("left_hand", hand(true)),
        pair("right_foot", foot(false)),
        pair("left_foot", foot(true)),
    )
}

/// Fits `inputs` (the picture and mask arguments) with `template` and no joints, as `name`,
/// and reads the joints its report lists as found, each checked to be one that
/// `annotation` names, with a confidence: each name and how far (pixels) from the
/// annotated joint.
fn fitted_from_the_outline(
    inputs: &[&str],
    template: &Path,
    name: &str,
    annotation: &bevy_picture_character::core::annotation::Annotation,
) -> (serde_json::Value, Vec<(String, f64)>) {
    let out = cli_dir().join(format!("{name}.glb"));
    let report = cli_dir().join(format!("{name}.json"));
    let mut arguments = vec!["fit"];
    arguments.extend(inputs);
    let (template, out_text, report_text) = (text(template), text(&out), text(&report));
    arguments.extend(["--template", &template, "--out", &out_text]);
    arguments.extend(["--report", &report_text, "--force"]);
    let output = tool(&arguments);
    assert!(output.status.success(), "{}", stderr(&output));
    let report = read_json(&report);
    let found = report["estimated_joints"]
        .as_object()
        .expect("estimated joints");
    assert_eq!(found.len(), 15, "{found:?}");
    let joints = found
        .iter()
        .map(|(name, joint)| {
            let at = annotation.position(name).expect("an AnimatedDrawings name");
            let (x, y) = (joint["x"].as_f64().unwrap(), joint["y"].as_f64().unwrap());
            let confidence = joint["confidence"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&confidence), "{name}: {confidence}");
            let off = (x - at.x as f64).hypot(y - at.y as f64);
            (name.clone(), off)
        })
        .collect();
    (report, joints)
}

/// Issue 22: a cut-out and a template are enough; the report lists the joints found, under
/// AnimatedDrawings' names, each with its confidence.
#[test]
fn a_cut_out_is_fitted_from_the_joints_found_in_its_outline() {
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let annotation =
        bevy_picture_character::core::annotation::Annotation::load(&folder.join("char_cfg.yaml"))
            .unwrap();
    let cutout = text(&folder.join("cutout.png"));
    let template = asset_dir().join(paths::MANNEQUIN);
    let (report, found) =
        fitted_from_the_outline(&["--picture", &cutout], &template, "found", &annotation);
    for (name, off) in found {
        // Within a sixth of the picture's height of where the generator put it.
        assert!(off < annotation.height as f64 / 6.0, "{name}: {off} px off");
    }
    let iou = report["silhouette_iou"].as_f64().unwrap();
    assert!(iou > 0.9, "IoU {iou}");
}

/// Issue 22's four-legged drawing: the pig and the Fox are enough too, and the report names
/// the joints found as a four-legged annotation does.
#[test]
fn a_four_legged_drawing_is_fitted_from_the_joints_found_in_its_outline() {
    let Some(data) =
        testdata("a_four_legged_drawing_is_fitted_from_the_joints_found_in_its_outline")
    else {
        return;
    };
    let folder = data.join(PIG);
    let annotation =
        bevy_picture_character::core::annotation::Annotation::load(&folder.join("char_cfg.yaml"))
            .unwrap();
    let (picture, mask) = (
        text(&folder.join("texture.png")),
        text(&folder.join("mask.png")),
    );
    let inputs = ["--picture", &picture, "--mask", &mask];
    let template = data.join(FOX);
    let (report, found) = fitted_from_the_outline(&inputs, &template, "pig", &annotation);
    for (name, off) in found {
        // The feet within a tenth of the picture's height of the annotated ones.
        if name.contains("foot") {
            assert!(
                off < annotation.height as f64 / 10.0,
                "{name}: {off} px off"
            );
        }
    }
    let iou = report["silhouette_iou"].as_f64().unwrap();
    assert!(iou > 0.92, "IoU {iou}");
}

#[test]
fn cut_out_characters_are_fitted_through_their_alpha() {
    let Some(data) = testdata("cut_out_characters_are_fitted_through_their_alpha") else {
        return;
    };
    let folder = data.join("characters/kenney-toon");
    for picture in png_files(&folder) {
        let name = picture.file_stem().unwrap().to_string_lossy().to_string();
        let cutout = image::open(&picture).unwrap().to_rgba8();
        let correspondences = cli_dir().join(format!("{name}.ron"));
        std::fs::write(&correspondences, cutout_landmarks(&cutout)).unwrap();
        let (out, report) = (
            cli_dir().join(format!("{name}.glb")),
            cli_dir().join(format!("{name}.json")),
        );
        let output = tool(&[
            "fit",
            "--picture",
            &text(&picture),
            "--template",
            &text(&asset_dir().join(paths::MANNEQUIN)),
            "--correspondences",
            &text(&correspondences),
            "--motion",
            &text(&asset_dir().join(paths::WALK)),
            "--out",
            &text(&out),
            "--report",
            &text(&report),
            "--force",
        ]);
        assert!(output.status.success(), "{name}: {}", stderr(&output));
        let report = read_json(&report);
        let (iou, folded) = (
            report["silhouette_iou"].as_f64().unwrap(),
            report["folded_fraction"].as_f64().unwrap(),
        );
        eprintln!("{name}: IoU {iou:.4}, {:.2}% folded", folded * 100.0);
        assert!(
            report["joint_error_rel"].is_null(),
            "{name}: no annotations to compare"
        );
        let (document, _, images) = gltf::import(&out).unwrap();
        assert_eq!(document.animations().count(), 1, "{name}: the walk");
        assert_eq!(images.len(), 1, "{name}: the texture");
        assert!(iou > 0.85, "{name}: IoU {iou}");
    }
}

#[test]
fn correspondences_placed_by_hand_are_fitted_on_the_pose_of_the_joints() {
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let picture = folder.join("cutout.png");
    let pairs = cli_dir().join("arms_out_landmarks.ron");
    let cutout = image::open(&picture).unwrap().to_rgba8();
    std::fs::write(&pairs, cutout_landmarks(&cutout)).unwrap();
    let (picture, pairs) = (text(&picture), text(&pairs));
    let template = text(&asset_dir().join(paths::MANNEQUIN));
    let joints = text(&folder.join("char_cfg.yaml"));
    // The pose's source: the annotated joints, those found in the outline, or none.
    let fit = |name: &str, pose: &[&str]| {
        let (out, report) = (
            text(&cli_dir().join(format!("{name}.glb"))),
            text(&cli_dir().join(format!("{name}.json"))),
        );
        let mut arguments = vec![
            "fit",
            "--picture",
            &picture,
            "--template",
            &template,
            "--correspondences",
            &pairs,
            "--out",
            &out,
            "--report",
            &report,
            "--force",
        ];
        arguments.extend(pose);
        let output = tool(&arguments);
        assert!(output.status.success(), "{name}: {}", stderr(&output));
        read_json(Path::new(&report))
    };
    // With the joints: the template posed to them, fitted to the hand-placed pairs, and
    // measured against the joints.
    let posed = fit("arms_out_posed", &["--joints", joints.as_str()]);
    let unposed = fit("arms_out_unposed", &[]);
    // With `--auto`: on the template posed to the joints found (as the editor saves an
    // automatic fit edited), which the report lists.
    let found = fit("arms_out_found_pose", &["--auto"]);
    assert!(found["estimated_joints"].is_object(), "{found}");
    for report in [&posed, &unposed, &found] {
        let iou = report["silhouette_iou"].as_f64().unwrap();
        assert!(iou >= 0.9, "IoU {iou}");
    }
    let error = posed["joint_error_rel"]
        .as_f64()
        .expect("measured by the joints");
    assert!(error < 0.1, "joint error {error}");
    assert!(unposed["joint_error_rel"].is_null());

    // Found automatically and given by hand at once: a usage error.
    let both = tool(&[
        "fit",
        "--picture",
        &picture,
        "--template",
        &template,
        "--joints",
        &joints,
        "--auto",
        "--out",
        &text(&cli_dir().join("never.glb")),
    ]);
    assert_eq!(both.status.code(), Some(2), "{}", stderr(&both));
}

/// Issue 24: the tool killed while it writes its output leaves the file that was there
/// whole. The kill is sent the moment the output's temporary file appears beside it (the
/// write has begun, the rename has not happened); what the kill leaves must be the old file,
/// byte for byte, or the new one, whole.
#[test]
fn a_kill_during_the_write_leaves_the_old_file() {
    let dir = cli_dir().join("killed");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("character.glb");
    let old = b"the character the user fitted yesterday".to_vec();
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let (picture, template, joints) = (
        text(&folder.join("cutout.png")),
        text(&asset_dir().join(paths::MANNEQUIN)),
        text(&folder.join("char_cfg.yaml")),
    );
    let mut interrupted = 0;
    for attempt in 0..8 {
        std::fs::write(&out, &old).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_picture-character"))
            .args(fit_arguments(&picture, &template, &joints, &text(&out)))
            .arg("--force")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::inherit())
            .spawn()
            .unwrap();
        let partial = |dir: &Path| {
            std::fs::read_dir(dir)
                .unwrap()
                .flatten()
                .any(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        };
        let started = std::time::Instant::now();
        let killed = loop {
            if partial(&dir) {
                child.kill().unwrap();
                child.wait().unwrap();
                break true;
            }
            if let Some(status) = child.try_wait().unwrap() {
                assert!(status.success(), "attempt {attempt}: the fit failed");
                break false;
            }
            assert!(started.elapsed() < std::time::Duration::from_secs(300));
        };
        let now = std::fs::read(&out).unwrap();
        if killed && now == old {
            interrupted += 1;
        } else {
            // The kill came after the rename (or the fit ended between two looks): the new
            // file is there, whole.
            gltf::Gltf::from_slice(&now)
                .unwrap_or_else(|e| panic!("attempt {attempt}: a broken file was left: {e}"));
        }
        for leftover in std::fs::read_dir(&dir).unwrap().flatten() {
            let _ = std::fs::remove_file(leftover.path());
        }
        if interrupted >= 2 {
            break;
        }
    }
    eprintln!("writes interrupted, the old file left whole: {interrupted}");
    assert!(
        interrupted > 0,
        "no kill landed during the write; it never was tested"
    );
}
