//! The default assets under `assets/` are what the generator makes, and are what they promise:
//! loaded back with the `gltf` crate, Bevy's glTF loader and `bvh_anim`.

use crate::common::{asset_app, asset_dir, first_bevy_mesh, first_primitive, load_gltfs};
use bevy::{
    gltf::{Gltf, GltfNode, GltfSkin},
    math::Vec3,
    mesh::{Mesh, VertexAttributeValues},
    prelude::*,
};
use bevy_picture_character::defaults::{self, mannequin::skeleton::JOINTS, paths};
use std::collections::{HashMap, HashSet};

#[test]
fn committed_assets_are_what_the_generator_makes() {
    let generated = defaults::generate().expect("generate the default assets");
    let again = defaults::generate().expect("generate the default assets again");
    assert_eq!(generated, again, "the generator is not deterministic");
    for file in &generated {
        let path = asset_dir().join(&file.path);
        let committed = std::fs::read(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; run `cargo run --example make_default_assets`",
                path.display()
            )
        });
        assert!(
            committed == file.bytes,
            "{} differs from what the generator makes; run `cargo run --example make_default_assets`",
            file.path
        );
    }
}

/// The mannequin as the `gltf` crate reads it.
struct LoadedMannequin {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<[f32; 2]>,
    indices: Vec<u32>,
    joints: Vec<[u16; 4]>,
    weights: Vec<[f32; 4]>,
    joint_names: Vec<String>,
}

fn load_mannequin() -> LoadedMannequin {
    let (document, buffers, _) =
        gltf::import(asset_dir().join(paths::MANNEQUIN)).expect("read mannequin.glb");
    assert_eq!(document.meshes().count(), 1);
    assert_eq!(document.skins().count(), 1);
    let mesh = document.meshes().next().unwrap();
    let primitive = mesh.primitives().next().unwrap();
    let reader = primitive.reader(|b| Some(&buffers[b.index()]));
    let skin = document.skins().next().unwrap();
    LoadedMannequin {
        positions: reader.read_positions().unwrap().map(Vec3::from).collect(),
        normals: reader.read_normals().unwrap().map(Vec3::from).collect(),
        uvs: reader.read_tex_coords(0).unwrap().into_f32().collect(),
        indices: reader.read_indices().unwrap().into_u32().collect(),
        joints: reader.read_joints(0).unwrap().into_u16().collect(),
        weights: reader.read_weights(0).unwrap().into_f32().collect(),
        joint_names: skin
            .joints()
            .map(|j| j.name().unwrap_or_default().to_string())
            .collect(),
    }
}

#[test]
fn mannequin_is_a_closed_smooth_surface_of_the_promised_size() {
    let m = load_mannequin();
    let n = m.positions.len();
    assert!((5_000..=20_000).contains(&n), "{n} vertices");
    assert_eq!(m.normals.len(), n);
    assert_eq!(m.uvs.len(), n);
    assert!(m.uvs.iter().flatten().all(|&t| (0.0..=1.0).contains(&t)));

    // Closed and manifold: every edge is shared by exactly two triangles, in opposite
    // directions (consistent orientation).
    let mut directed = HashSet::new();
    for tri in m.indices.chunks_exact(3) {
        assert!(
            tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2],
            "degenerate triangle"
        );
        for e in 0..3 {
            let edge = (tri[e], tri[(e + 1) % 3]);
            assert!(
                directed.insert(edge),
                "edge {edge:?} used twice in one direction"
            );
        }
    }
    for &(a, b) in &directed {
        assert!(
            directed.contains(&(b, a)),
            "boundary edge ({a}, {b}): the surface is not closed"
        );
    }
    // One connected piece.
    let mut component: Vec<u32> = (0..n as u32).collect();
    fn find(c: &mut [u32], mut i: u32) -> u32 {
        while c[i as usize] != i {
            c[i as usize] = c[c[i as usize] as usize];
            i = c[i as usize];
        }
        i
    }
    for &(a, b) in &directed {
        let (ra, rb) = (find(&mut component, a), find(&mut component, b));
        component[ra as usize] = rb;
    }
    let roots: HashSet<u32> = (0..n as u32).map(|i| find(&mut component, i)).collect();
    assert_eq!(roots.len(), 1, "the body is in {} pieces", roots.len());
    // Euler characteristic 2: a sphere's topology, no handles.
    let (v, e, f) = (
        n as i64,
        directed.len() as i64 / 2,
        m.indices.len() as i64 / 3,
    );
    assert_eq!(v - e + f, 2, "V - E + F = {}", v - e + f);

    // Normals are unit length, point outwards (agree with the faces), and vary smoothly.
    let mut face_agreement = 0.0;
    for tri in m.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| m.positions[tri[k] as usize]);
        let face = (b - a).cross(c - a).normalize_or_zero();
        for &k in tri {
            face_agreement += face.dot(m.normals[k as usize]) as f64;
        }
    }
    face_agreement /= m.indices.len() as f64;
    assert!(
        face_agreement > 0.9,
        "mean cos(face, vertex normal) = {face_agreement}"
    );
    assert!(m.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-3));

    // Metres, Y up, feet on the ground, about an adult's height, facing +Z (the nose).
    let (lo, hi) = m.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    assert!(
        (1.65..1.9).contains(&(hi.y - lo.y)),
        "height {}",
        hi.y - lo.y
    );
    assert!(lo.y.abs() < 0.01, "lowest point {}", lo.y);
    assert!(
        (1.6..2.0).contains(&(hi.x - lo.x)),
        "T-pose arm span {}",
        hi.x - lo.x
    );
    let nose = m
        .positions
        .iter()
        .filter(|p| p.y > 1.6)
        .max_by(|a, b| a.z.total_cmp(&b.z))
        .unwrap();
    assert!(
        nose.z > 0.1 && nose.x.abs() < 0.02,
        "the face points along +Z: {nose}"
    );
}

#[test]
fn mannequin_skeleton_and_skin_weights_are_sound() {
    let m = load_mannequin();
    assert!(m.joint_names.len() >= 20);
    for name in [
        "Hips",
        "Spine",
        "Spine1",
        "Spine2",
        "Neck",
        "Head",
        "LeftShoulder",
        "LeftArm",
        "LeftForeArm",
        "LeftHand",
        "RightShoulder",
        "RightArm",
        "RightForeArm",
        "RightHand",
        "LeftUpLeg",
        "LeftLeg",
        "LeftFoot",
        "LeftToeBase",
        "RightUpLeg",
        "RightLeg",
        "RightFoot",
        "RightToeBase",
    ] {
        assert!(m.joint_names.iter().any(|n| n == name), "no joint {name}");
    }
    // Bone segments: each joint to its children (leaves get a short stub along the parent
    // bone), to judge whether an influence is near its vertex.
    let segments: Vec<Vec<(Vec3, Vec3)>> = (0..JOINTS.len())
        .map(|j| {
            let start = JOINTS[j].position;
            let ends: Vec<(Vec3, Vec3)> = JOINTS
                .iter()
                .filter(|c| c.parent == Some(j))
                .map(|c| (start, c.position))
                .collect();
            if ends.is_empty() {
                let parent = JOINTS[JOINTS[j].parent.unwrap()].position;
                vec![(start, start + (start - parent).normalize() * 0.15)]
            } else {
                ends
            }
        })
        .collect();
    let distance_to_bone = |p: Vec3, bone: usize| {
        segments[bone]
            .iter()
            .map(|&(a, b)| {
                let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                p.distance(a + (b - a) * t)
            })
            .fold(f32::MAX, f32::min)
    };
    let mut influence_counts = HashMap::new();
    for (v, (joints, weights)) in m.joints.iter().zip(&m.weights).enumerate() {
        let sum: f32 = weights.iter().sum();
        assert!((sum - 1.0).abs() < 1e-5, "vertex {v}: weights sum to {sum}");
        assert!(weights.iter().all(|&w| w >= 0.0));
        let p = m.positions[v];
        let nearest = (0..JOINTS.len())
            .map(|b| distance_to_bone(p, b))
            .fold(f32::MAX, f32::min);
        let mut used = 0;
        for (&joint, &w) in joints.iter().zip(weights) {
            if w == 0.0 {
                continue;
            }
            used += 1;
            let d = distance_to_bone(p, joint as usize);
            assert!(
                d < nearest + 0.12,
                "vertex {v} at {p} is bound ({w}) to {}, {d} m away (nearest bone {nearest} m)",
                JOINTS[joint as usize].name
            );
            // Limbs never pull on the other side of the body.
            let side = JOINTS[joint as usize].position.x;
            assert!(
                side * p.x >= 0.0 || side.abs() < 0.05 || p.x.abs() < 0.05,
                "vertex {v} at {p} is bound to {} on the other side",
                JOINTS[joint as usize].name
            );
        }
        *influence_counts.entry(used).or_insert(0) += 1;
    }
    // Smooth: a good share of the vertices blend two or more bones.
    let blended: usize = influence_counts
        .iter()
        .filter(|(k, _)| **k >= 2)
        .map(|(_, c)| c)
        .sum();
    assert!(
        blended * 10 > m.positions.len(),
        "only {blended} of {} vertices blend bones: {influence_counts:?}",
        m.positions.len()
    );
}

#[test]
fn box_template_is_a_rigid_unit_box() {
    let (document, _, _) = gltf::import(asset_dir().join(paths::BOX)).expect("read box.glb");
    assert_eq!(document.skins().count(), 0, "the box is rigid");
    let (positions, indices) = first_primitive(&asset_dir().join(paths::BOX));
    let (lo, hi) = positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    assert!(lo.abs_diff_eq(Vec3::new(-0.5, 0.0, -0.5), 1e-6), "{lo}");
    assert!(hi.abs_diff_eq(Vec3::new(0.5, 1.0, 0.5), 1e-6), "{hi}");
    // Outward faces: each triangle's normal points away from the centre.
    let centre = Vec3::new(0.0, 0.5, 0.0);
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| positions[tri[k] as usize]);
        assert!((b - a).cross(c - a).dot((a + b + c) / 3.0 - centre) > 0.0);
    }
    assert!(
        positions.len() > 8,
        "faces are subdivided so the fit can bend them"
    );
}

#[test]
fn bevy_loads_the_templates() {
    let mut app = asset_app(&asset_dir());
    let [mannequin, rigid_box] = load_gltfs(&mut app, &[paths::MANNEQUIN, paths::BOX])
        .try_into()
        .unwrap();
    let world = app.world();
    let gltfs = world.resource::<Assets<Gltf>>();
    let gltf = gltfs.get(&mannequin).expect("the mannequin loaded");
    assert_eq!(gltf.skins.len(), 1);
    let skin = world
        .resource::<Assets<GltfSkin>>()
        .get(&gltf.skins[0])
        .unwrap();
    let nodes = world.resource::<Assets<GltfNode>>();
    let names: Vec<&str> = skin
        .joints
        .iter()
        .map(|j| nodes.get(j).unwrap().name.as_str())
        .collect();
    let expected: Vec<&str> = JOINTS.iter().map(|j| j.name).collect();
    assert_eq!(names, expected);
    let mesh = first_bevy_mesh(world, gltf);
    let vertices = mesh.count_vertices();
    assert_eq!(vertices, load_mannequin().positions.len());
    let Some(VertexAttributeValues::Float32x4(weights)) =
        mesh.attribute(Mesh::ATTRIBUTE_JOINT_WEIGHT)
    else {
        panic!("no joint weights in Bevy's mesh");
    };
    assert!(
        weights
            .iter()
            .all(|w| (w.iter().sum::<f32>() - 1.0).abs() < 1e-5)
    );
    assert!(mesh.attribute(Mesh::ATTRIBUTE_JOINT_INDEX).is_some());

    let rigid = gltfs.get(&rigid_box).expect("the box loaded");
    assert!(rigid.skins.is_empty());
    assert_eq!(rigid.meshes.len(), 1);
}

#[test]
fn motions_are_valid_bvh_on_the_mannequin_skeleton() {
    for (path, seconds) in [(paths::WALK, 2.0), (paths::WAVE, 3.0)] {
        let text = std::fs::read(asset_dir().join(path)).unwrap();
        let bvh = bvh_anim::from_bytes(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
        let names: Vec<String> = bvh.joints().map(|j| j.data().name().to_string()).collect();
        let expected: Vec<&str> = JOINTS.iter().map(|j| j.name).collect();
        assert_eq!(names, expected, "{path}: joints in the mannequin's order");
        // Offsets are the mannequin's bones, in centimetres.
        for (j, joint) in bvh.joints().enumerate() {
            let offset = joint.data().offset();
            let expected = defaults::mannequin::skeleton::local_offset(j) * 100.0;
            if j > 0 {
                let got = Vec3::new(offset.x, offset.y, offset.z);
                assert!(
                    got.abs_diff_eq(expected, 1e-3),
                    "{path} {}: {got} vs {expected}",
                    names[j]
                );
            }
        }
        let leaves = bvh.joints().filter(|j| j.data().has_end_site()).count();
        assert_eq!(leaves, 5, "{path}: End Sites on the head, hands and toes");
        let frame_time = bvh.frame_time().as_secs_f32();
        assert!(
            (frame_time - 1.0 / 30.0).abs() < 1e-6,
            "{path}: frame time {frame_time}"
        );
        let frames = bvh.num_frames();
        assert_eq!(frames, (seconds * 30.0) as usize, "{path}: frame count");
        assert_eq!(bvh.frames().count(), frames);
        assert!(bvh.frames().all(|f| f.len() == 6 + 3 * (JOINTS.len() - 1)));
    }
}
