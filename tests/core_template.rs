//! Reading templates: the project's own, the Khronos sample models and artist-made humanoids,
//! and the errors bad files get.

use crate::common::{asset_dir, first_primitive, load, testdata};
use bevy::math::{Quat, Vec2, Vec3};
use bevy_picture_character::{
    core::template::{
        TemplateError, TemplateModel, TemplateOptions, Units, UpAxis, connected_pieces,
        load_template, template_from_slice,
    },
    defaults::paths,
    export::glb::{GlbJoint, GlbMaterial, GlbMesh, GlbModel, GlbSkin, write_glb},
};
use std::collections::HashSet;
use std::path::Path;

fn extent(model: &TemplateModel) -> Vec3 {
    let (lo, hi) = model.mesh.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    hi - lo
}

/// How many pieces the mesh is in, counting bridges as connections.
fn pieces_with_bridges(model: &TemplateModel) -> usize {
    let mut triangles = model.mesh.triangles.clone();
    triangles.extend(model.mesh.bridges.iter().map(|&[a, b]| [a, b, b]));
    connected_pieces(model.mesh.positions.len(), &triangles)
        .into_iter()
        .collect::<HashSet<_>>()
        .len()
}

/// The skin is sound: one influence set per vertex, weights summing to one, joints in range.
fn assert_sound_skin(name: &str, model: &TemplateModel) {
    let skeleton = model
        .skeleton
        .as_ref()
        .unwrap_or_else(|| panic!("{name}: no skeleton"));
    let skin = model.skin.as_ref().unwrap();
    assert_eq!(skin.joints.len(), model.mesh.positions.len(), "{name}");
    for (joints, weights) in skin.joints.iter().zip(&skin.weights) {
        let sum: f32 = weights.iter().sum();
        assert!((sum - 1.0).abs() < 1e-4, "{name}: weights sum to {sum}");
        for (&j, &w) in joints.iter().zip(weights) {
            assert!(
                w == 0.0 || (j as usize) < skeleton.joints.len(),
                "{name}: joint {j}"
            );
        }
    }
    for joint in &skeleton.joints {
        assert!(
            joint.rest.is_finite(),
            "{name}: joint {} has a non-finite rest",
            joint.name
        );
    }
}

/// Loads a rigged template, checks its skin and its joint count, and returns it with its
/// extent.
fn load_rigged(path: &Path, joints: usize) -> (TemplateModel, Vec3) {
    let name = path.display().to_string();
    let model = load(path);
    assert_sound_skin(&name, &model);
    assert_eq!(
        model.skeleton.as_ref().unwrap().joints.len(),
        joints,
        "{name}"
    );
    let size = extent(&model);
    eprintln!(
        "{name}: {} vertices, extent {size}",
        model.mesh.positions.len()
    );
    (model, size)
}

#[test]
fn the_mannequin_loads_as_one_welded_surface() {
    let model = load(&asset_dir().join(paths::MANNEQUIN));
    assert_sound_skin("mannequin", &model);
    let skeleton = model.skeleton.as_ref().unwrap();
    assert_eq!(skeleton.joints.len(), 22);
    let hips = skeleton.find("Hips").unwrap();
    assert_eq!(skeleton.joints[hips].parent, None);
    let hand = skeleton.find("LeftHand").unwrap();
    let fore_arm = skeleton.find("LeftForeArm").unwrap();
    assert_eq!(skeleton.joints[hand].parent, Some(fore_arm));
    assert!(
        model.mesh.bridges.is_empty(),
        "one closed surface needs no bridges"
    );
    assert_eq!(pieces_with_bridges(&model), 1);
    let size = extent(&model);
    assert!((1.7..1.85).contains(&size.y), "height {}", size.y);
    // The rest pose is the bind pose: vertices are where the file has them.
    let (positions, _) = first_primitive(&asset_dir().join(paths::MANNEQUIN));
    let first = positions[0];
    assert!(model.mesh.positions[0].abs_diff_eq(first, 1e-6));
}

#[test]
fn up_axis_and_units_can_be_given() {
    let path = asset_dir().join(paths::MANNEQUIN);
    // Read as if authored Z-up, the standing mannequin lies along Z.
    let z_up = TemplateOptions {
        up: UpAxis::Z,
        ..Default::default()
    };
    let lying = extent(&load_template(&path, &z_up).unwrap());
    assert!((1.7..1.85).contains(&lying.z) && lying.y < 0.5, "{lying}");
    let centimetres = TemplateOptions {
        units: Units::Centimetres,
        ..Default::default()
    };
    let tiny = extent(&load_template(&path, &centimetres).unwrap());
    assert!((tiny.y - 0.0178).abs() < 1e-3, "{tiny}");
}

#[test]
fn the_box_is_a_rigid_template() {
    let model = load(&asset_dir().join(paths::BOX));
    assert!(model.skeleton.is_none() && model.skin.is_none());
    // Faces had their own vertices; welded, a subdivided cube's surface is one closed piece.
    let n = 9usize;
    assert_eq!(model.mesh.positions.len(), 6 * n * n - 12 * n + 8);
    assert_eq!(pieces_with_bridges(&model), 1);
}

#[test]
fn khronos_models_load_y_up_in_metres() {
    let Some(data) = testdata("khronos_models_load_y_up_in_metres") else {
        return;
    };
    let dir = data.join("gltf/khronos");
    for (file, joints) in [
        ("RiggedFigure.glb", 19),
        ("CesiumMan.glb", 19),
        ("RiggedSimple.glb", 2),
        ("SimpleSkin.gltf", 2),
        ("Fox.glb", 24),
    ] {
        let (_, size) = load_rigged(&dir.join(file), joints);
        // RiggedSimple is an abstract 9-unit cylinder; the others are figures in metres.
        if file != "RiggedSimple.glb" {
            assert!(size.max_element() < 3.0, "{file}: {size} is not in metres");
        }
    }
    // CesiumMan and RiggedFigure are authored Z-up under a Z_UP node: they stand along Y.
    for file in ["CesiumMan.glb", "RiggedFigure.glb"] {
        let size = extent(&load(&dir.join(file)));
        assert!(size.y > 2.0 * size.z, "{file} does not stand up: {size}");
    }
    // The fox is in centimetres (about 79 units long): brought to metres.
    let fox = extent(&load(&dir.join("Fox.glb")));
    assert!(
        fox.max_element() > 0.3 && fox.max_element() < 2.0,
        "fox {fox}"
    );
}

#[test]
fn artist_made_humanoids_load_as_one_connected_surface() {
    let Some(data) = testdata("artist_made_humanoids_load_as_one_connected_surface") else {
        return;
    };
    let dir = data.join("gltf/cc0-humanoids");
    for (file, joints) in [
        ("quaternius_ual2_mannequin_female.glb", 65),
        ("quaternius_ubc_superhero_male.glb", 65),
        ("kaykit_adventurers_rogue_body.glb", 41),
    ] {
        let (model, size) = load_rigged(&dir.join(file), joints);
        let pieces = connected_pieces(model.mesh.positions.len(), &model.mesh.triangles)
            .into_iter()
            .collect::<HashSet<_>>()
            .len();
        eprintln!(
            "{file}: {} vertices, {pieces} pieces, {} bridges, extent {size}",
            model.mesh.positions.len(),
            model.mesh.bridges.len()
        );
        assert!((0.5..2.5).contains(&size.y), "{file}: height {}", size.y);
        assert!(size.y > size.z, "{file} stands along Y");
        assert_eq!(
            pieces_with_bridges(&model),
            1,
            "{file}: pieces are not all tied together"
        );
    }
}

fn small_model(joint_count: usize, weights: [f32; 4]) -> GlbModel {
    GlbModel {
        name: "Test".into(),
        mesh: GlbMesh {
            name: "Tri".into(),
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uvs: vec![Vec2::ZERO; 3],
            indices: vec![0, 1, 2],
        },
        material: GlbMaterial {
            name: "M".into(),
            base_color: [1.0; 4],
            metallic: 0.0,
            roughness: 1.0,
            base_color_texture: None,
            reflectance: None,
            unlit: false,
        },
        skin: Some(GlbSkin {
            joints: (0..joint_count)
                .map(|j| GlbJoint {
                    name: format!("j{j}"),
                    parent: j.checked_sub(1),
                    translation: Vec3::Y * 0.01,
                    rotation: Quat::IDENTITY,
                    scale: Vec3::ONE,
                })
                .collect(),
            joint_indices: vec![[0, 0, 0, 0]; 3],
            weights: vec![weights; 3],
        }),
        animations: Vec::new(),
    }
}

#[test]
fn bad_templates_get_errors_that_name_the_problem() {
    let options = TemplateOptions::default();
    let bytes = write_glb(&small_model(2, [0.6, 0.0, 0.0, 0.0])).unwrap();
    let error = template_from_slice("light.glb", &bytes, &options).unwrap_err();
    assert!(
        matches!(error, TemplateError::WeightsDoNotSumToOne { .. }),
        "{error}"
    );
    assert!(
        error.to_string().contains("light.glb") && error.to_string().contains("0.6"),
        "{error}"
    );

    let bytes = write_glb(&small_model(300, [1.0, 0.0, 0.0, 0.0])).unwrap();
    let error = template_from_slice("big.glb", &bytes, &options).unwrap_err();
    assert!(
        matches!(error, TemplateError::TooManyJoints { count: 300, .. }),
        "{error}"
    );

    let error = template_from_slice("junk.glb", b"glTF not really", &options).unwrap_err();
    assert!(matches!(error, TemplateError::Gltf { .. }), "{error}");

    let empty =
        br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{"name":"empty"}]}"#;
    let error = template_from_slice("empty.gltf", empty, &options).unwrap_err();
    assert!(matches!(error, TemplateError::NoMesh { .. }), "{error}");

    let named = TemplateOptions {
        skin: Some("Nope".into()),
        ..Default::default()
    };
    let bytes = write_glb(&small_model(2, [1.0, 0.0, 0.0, 0.0])).unwrap();
    let error = template_from_slice("named.glb", &bytes, &named).unwrap_err();
    assert!(matches!(error, TemplateError::NoSuchSkin { .. }), "{error}");
    assert!(template_from_slice("ok.glb", &bytes, &options).is_ok());
}

/// Issue 24's hostile templates: a node graph that loops (walking it never ended) and a
/// `.gltf` whose buffer lies outside its folder (it was read from there) are refused, each
/// with an error naming the file and what to do.
#[test]
fn hostile_templates_are_refused_not_followed() {
    let options = TemplateOptions::default();
    for (name, nodes, fault) in [
        (
            "loop",
            r#"[{"children":[1]},{"children":[0]}]"#,
            "its own ancestor",
        ),
        ("own child", r#"[{"children":[0]}]"#, "its own ancestor"),
        (
            "two parents",
            r#"[{"children":[2]},{"children":[2]},{}]"#,
            "two parents",
        ),
    ] {
        let json = format!(r#"{{"asset":{{"version":"2.0"}},"nodes":{nodes}}}"#);
        let error = template_from_slice(name, json.as_bytes(), &options).unwrap_err();
        assert!(
            matches!(error, TemplateError::NodeGraph { .. }) && error.to_string().contains(fault),
            "{name}: {error}"
        );
    }

    let folder = crate::common::output_dir().join("hostile_templates/inside");
    std::fs::create_dir_all(folder.join("below")).unwrap();
    std::fs::write(folder.join("../secret.bin"), [0u8; 4]).unwrap();
    std::fs::write(folder.join("below/data.bin"), [0u8; 4]).unwrap();
    let with_buffer = |uri: &str| {
        let path = folder.join("template.gltf");
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":"{uri}","byteLength":4}}],"nodes":[{{}}]}}"#
        );
        std::fs::write(&path, json).unwrap();
        load_template(&path, &options).unwrap_err()
    };
    for uri in [
        "../secret.bin",
        "below/../../secret.bin",
        "%2E%2E/secret.bin",
        "/etc/hostname",
        "file:///etc/hostname",
        // A backslash, escaped once for Rust and once for JSON.
        "..\\\\secret.bin",
    ] {
        let error = with_buffer(uri);
        assert!(
            matches!(error, TemplateError::BufferOutsideFolder { .. })
                && error.to_string().contains("template.gltf"),
            "{uri}: {error}"
        );
    }
    // A name that decodes to bytes that are not text (gltf's decoder panics on it).
    assert!(matches!(
        with_buffer("%ff.bin"),
        TemplateError::BufferOutsideFolder { .. }
    ));
    // A link inside the folder to a file outside it.
    let link = folder.join("below/link.bin");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(folder.join("../secret.bin"), &link).unwrap();
    let error = with_buffer("below/link.bin");
    assert!(
        matches!(error, TemplateError::BufferOutsideFolder { .. }),
        "{error}"
    );
    // Bytes (an asset, a .glb given whole) have no folder for a buffer file to be in.
    let json =
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"data.bin","byteLength":4}],"nodes":[{}]}"#;
    let error = template_from_slice("bytes.gltf", json.as_bytes(), &options).unwrap_err();
    assert!(
        matches!(error, TemplateError::ExternalBuffer { buffer: 0, .. }),
        "{error}"
    );
    // A buffer below the file's folder, or in the file itself, is read (the file then has no
    // mesh, which is its own error).
    for uri in [
        "below/data.bin",
        "data:application/octet-stream;base64,AAAAAA==",
    ] {
        let error = with_buffer(uri);
        assert!(
            matches!(error, TemplateError::NoMesh { .. }),
            "{uri}: {error}"
        );
    }
}

/// Issue 24: accessors that hold what their attribute cannot, or reach past their buffer,
/// are refused by name (gltf's reader panics on the first and overflows on the second; the
/// fuzzing harness found both).
#[test]
fn accessors_that_do_not_fit_their_attribute_or_their_buffer_are_refused() {
    use bevy_picture_character::fuzz::mutate::{glb_chunks, glb_from_chunks};
    let bytes = write_glb(&small_model(3, [1.0, 0.0, 0.0, 0.0])).unwrap();
    let options = TemplateOptions::default();
    assert!(template_from_slice("good.glb", &bytes, &options).is_ok());
    let (json, bin) = glb_chunks(&bytes).unwrap();
    let root: serde_json::Value = serde_json::from_slice(json).unwrap();
    let attribute = |name: &str| {
        root["meshes"][0]["primitives"][0]["attributes"][name]
            .as_u64()
            .unwrap() as usize
    };
    let indices = root["meshes"][0]["primitives"][0]["indices"]
        .as_u64()
        .unwrap() as usize;
    let cases: [(&str, usize, &str, serde_json::Value); 6] = [
        (
            "JOINTS_0",
            attribute("JOINTS_0"),
            "componentType",
            5126.into(),
        ),
        ("WEIGHTS_0", attribute("WEIGHTS_0"), "type", "VEC2".into()),
        (
            "POSITION",
            attribute("POSITION"),
            "byteOffset",
            4_294_967_292u64.into(),
        ),
        ("POSITION", attribute("POSITION"), "count", 1000.into()),
        ("POSITION", attribute("POSITION"), "count", 0.into()),
        ("indices", indices, "componentType", 5126.into()),
    ];
    // A sparse accessor without a view (all zeros but its substitutes) of far more joints
    // than the mesh has vertices: gltf would allocate for all of them.
    let mut sparse = root.clone();
    let joints = attribute("JOINTS_0");
    let view = sparse["accessors"][joints]
        .as_object_mut()
        .unwrap()
        .remove("bufferView")
        .unwrap();
    sparse["accessors"][joints]["count"] = 34_359_738_368u64.into();
    sparse["accessors"][joints]["sparse"] = serde_json::json!({
        "count": 1,
        "indices": {"bufferView": view, "componentType": 5125},
        "values": {"bufferView": view},
    });
    let glb = glb_from_chunks(&serde_json::to_vec(&sparse).unwrap(), bin);
    let error = template_from_slice("sparse.glb", &glb, &options).unwrap_err();
    assert!(
        matches!(
            &error,
            TemplateError::Accessor {
                what: "JOINTS_0",
                ..
            }
        ),
        "{error}"
    );
    // A stride shorter than the positions' elements.
    let mut strided = root.clone();
    let view = strided["accessors"][attribute("POSITION")]["bufferView"]
        .as_u64()
        .unwrap() as usize;
    strided["bufferViews"][view]["byteStride"] = 4.into();
    let glb = glb_from_chunks(&serde_json::to_vec(&strided).unwrap(), bin);
    let error = template_from_slice("strided.glb", &glb, &options).unwrap_err();
    assert!(error.to_string().contains("stride"), "{error}");
    // A header claiming less than itself.
    let mut short = bytes.clone();
    short[8..12].copy_from_slice(&4u32.to_le_bytes());
    let error = template_from_slice("short.glb", &short, &options).unwrap_err();
    assert!(matches!(error, TemplateError::Gltf { .. }), "{error}");

    for (what, accessor, field, value) in cases {
        let mut broken = root.clone();
        broken["accessors"][accessor][field] = value.clone();
        let glb = glb_from_chunks(&serde_json::to_vec(&broken).unwrap(), bin);
        let error = template_from_slice("broken.glb", &glb, &options).unwrap_err();
        assert!(
            matches!(&error, TemplateError::Accessor { what: w, .. } if *w == what),
            "{what} {field} = {value}: {error}"
        );
        assert!(
            error.to_string().starts_with("broken.glb: accessor"),
            "{error}"
        );
    }
}

/// Issue 24: a mesh in more pieces than a template may have (each would be tied to its
/// nearest neighbour in a pass over the mesh) is refused by count; one piece fewer is read.
#[test]
fn a_mesh_in_too_many_pieces_is_refused() {
    use bevy_picture_character::core::template::MAX_TEMPLATE_PIECES;
    let scattered = |pieces: usize| {
        let mut model = small_model(1, [1.0, 0.0, 0.0, 0.0]);
        model.skin = None;
        let mesh = &mut model.mesh;
        mesh.positions = (0..pieces)
            .flat_map(|k| {
                // On a grid, ten units apart: farther than pieces that touch.
                let at = Vec3::new((k % 25) as f32 * 10.0, (k / 25) as f32 * 10.0, 0.0);
                [at, at + Vec3::X, at + Vec3::Y]
            })
            .collect();
        mesh.normals = vec![Vec3::Z; mesh.positions.len()];
        mesh.uvs = vec![Vec2::ZERO; mesh.positions.len()];
        mesh.indices = (0..mesh.positions.len() as u32).collect();
        write_glb(&model).unwrap()
    };
    let options = TemplateOptions::default();
    let error = template_from_slice("dust.glb", &scattered(MAX_TEMPLATE_PIECES + 1), &options)
        .expect_err("refused");
    assert!(
        matches!(error, TemplateError::TooManyPieces { pieces, .. } if pieces == MAX_TEMPLATE_PIECES + 1),
        "{error}"
    );
    let model = template_from_slice("pieces.glb", &scattered(40), &options).unwrap();
    assert_eq!(pieces_with_bridges(&model), 1, "tied into one");
}
