//! Body joints, annotations, pose adjustment and landmarks on real files: every humanoid
//! template's joints are recognised, every annotation reads, a posed template points its
//! bones where the annotation does, and landmark correspondences work on any template.

use crate::common::{annotated_request, asset_dir, load, testdata};
use bevy::math::{Quat, Vec2};
use bevy_picture_character::{
    core::{
        Correspondence, FitError, FitOptions, FitRequest, FitSession, OffOutline, PoseTurns,
        TemplatePoint,
        annotation::Annotation,
        body::humanoid::{BodyJoint, Humanoid, Limb, Side},
        body::{Body, four_legged::legs_drawn},
        contour::{DEFAULT_SPACING, contour_loop},
        correspond::CorrespondenceError,
        fit,
        landmark::{Landmark, OutlinePlace, find_places},
        mask::CoverageMask,
        metrics::silhouette_iou,
        pose::{LimbPose, adjust_pose},
        raster::triangle_coverage,
        silhouette::silhouette_loop,
        template::{Skeleton, TemplateModel},
        view::FittingView,
    },
    defaults::paths,
};
use std::path::PathBuf;

fn classify(model: &TemplateModel) -> Humanoid {
    Humanoid::classify(model.skeleton.as_ref().unwrap(), model.skin.as_ref()).unwrap()
}

fn is_ancestor(skeleton: &Skeleton, above: usize, mut below: usize) -> bool {
    while let Some(p) = skeleton.joints[below].parent {
        if p == above {
            return true;
        }
        below = p;
    }
    false
}

/// Each limb runs down its chain, and the character's left is at +X.
fn check_body(name: &str, model: &TemplateModel, humanoid: &Humanoid) {
    let skeleton = model.skeleton.as_ref().unwrap();
    let rest = skeleton.rest_positions();
    for side in Side::BOTH {
        for chain in BodyJoint::limbs(side) {
            let [a, b, c] = chain.map(|p| humanoid.joint(p));
            assert!(
                is_ancestor(skeleton, a, b) && is_ancestor(skeleton, b, c),
                "{name}: {chain:?} is not one chain"
            );
            assert!(is_ancestor(skeleton, humanoid.joint(BodyJoint::Hips), a));
        }
    }
    let x = |part| rest[humanoid.joint(part)].x;
    assert!(
        x(BodyJoint::Hand(Side::Left)) > x(BodyJoint::Hand(Side::Right)),
        "{name}: the left hand is not at +X"
    );
    assert!(
        rest[humanoid.joint(BodyJoint::Head)].y > rest[humanoid.joint(BodyJoint::Hips)].y,
        "{name}: the head is not above the hips"
    );
}

#[test]
fn every_humanoid_template_has_its_body_joints_recognised() {
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let humanoid = classify(&mannequin);
    check_body("mannequin", &mannequin, &humanoid);
    let name = |model: &TemplateModel, humanoid: &Humanoid, part| {
        model.skeleton.as_ref().unwrap().joints[humanoid.joint(part)]
            .name
            .clone()
    };
    assert_eq!(
        name(&mannequin, &humanoid, BodyJoint::LowerLeg(Side::Right)),
        "RightLeg"
    );
    assert_eq!(
        name(&mannequin, &humanoid, BodyJoint::UpperArm(Side::Left)),
        "LeftArm"
    );
    assert_eq!(name(&mannequin, &humanoid, BodyJoint::Chest), "Spine2");

    let Some(data) = testdata("every_humanoid_template_has_its_body_joints_recognised") else {
        return;
    };
    let expected = [
        (
            "khronos/RiggedFigure.glb",
            BodyJoint::Hand(Side::Left),
            "arm_joint_L_3",
        ),
        (
            "khronos/CesiumMan.glb",
            BodyJoint::Foot(Side::Right),
            "leg_joint_R_3",
        ),
        (
            "cc0-humanoids/quaternius_ual2_mannequin_female.glb",
            BodyJoint::LowerArm(Side::Right),
            "lowerarm_r",
        ),
        (
            "cc0-humanoids/quaternius_ubc_superhero_male.glb",
            BodyJoint::Hips,
            "pelvis",
        ),
        // KayKit has a wrist and a hand joint; the wrist is where the hand bends.
        (
            "cc0-humanoids/kaykit_adventurers_rogue_body.glb",
            BodyJoint::Hand(Side::Left),
            "wrist.l",
        ),
    ];
    for (file, part, joint) in expected {
        let model = load(&data.join("gltf").join(file));
        let humanoid = classify(&model);
        check_body(file, &model, &humanoid);
        assert_eq!(name(&model, &humanoid, part), joint, "{file}");
    }
}

/// The Khronos Fox stands on four: its front legs are read as arms, and it is told from the
/// humanoids, each of which stands on two.
#[test]
fn a_four_legged_template_is_told_from_the_humanoids() {
    let Some(data) = testdata("a_four_legged_template_is_told_from_the_humanoids") else {
        return;
    };
    let gltf = data.join("gltf");
    let recognise = |model: &TemplateModel| {
        Body::recognise(model.skeleton.as_ref().unwrap(), model.skin.as_ref()).unwrap()
    };
    let fox = load(&gltf.join("khronos/Fox.glb"));
    let body = recognise(&fox);
    assert!(body.is_four_legged());
    let skeleton = fox.skeleton.as_ref().unwrap();
    for (part, joint) in [
        (BodyJoint::Hips, "b_Hip_01"),
        (BodyJoint::Head, "b_Head_05"),
        (BodyJoint::Hand(Side::Right), "b_RightHand_08"),
        (BodyJoint::LowerLeg(Side::Left), "b_LeftLeg02_016"),
        (BodyJoint::Foot(Side::Left), "b_LeftFoot01_017"),
    ] {
        let named = &skeleton.joints[body.humanoid().joint(part)].name;
        assert_eq!(named, joint, "{part:?}");
    }
    let mut humanoids = vec![load(&asset_dir().join(paths::MANNEQUIN))];
    for file in [
        "khronos/RiggedFigure.glb",
        "khronos/CesiumMan.glb",
        "cc0-humanoids/quaternius_ual2_mannequin_female.glb",
        "cc0-humanoids/kaykit_adventurers_rogue_body.glb",
    ] {
        humanoids.push(load(&gltf.join(file)));
    }
    for model in &humanoids {
        assert!(!recognise(model).is_four_legged());
    }
}

/// With every name taken away, a template's body joints are read from its skeleton's shape:
/// the same limbs as its names give.
#[test]
fn nameless_templates_are_read_by_their_shape() {
    let mut files = vec![asset_dir().join(paths::MANNEQUIN)];
    if let Some(data) = testdata("nameless_templates_are_read_by_their_shape") {
        for file in [
            "khronos/RiggedFigure.glb",
            "khronos/CesiumMan.glb",
            "cc0-humanoids/quaternius_ual2_mannequin_female.glb",
            "cc0-humanoids/kaykit_adventurers_rogue_body.glb",
        ] {
            files.push(data.join("gltf").join(file));
        }
    }
    for file in files {
        let model = load(&file);
        let by_name = classify(&model);
        let mut nameless = model.clone();
        let skeleton = nameless.skeleton.as_mut().unwrap();
        for (k, joint) in skeleton.joints.iter_mut().enumerate() {
            joint.name = format!("Bone.{k:03}");
        }
        let by_shape = Humanoid::classify(skeleton, model.skin.as_ref())
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        check_body(&file.display().to_string(), &nameless, &by_shape);
        for part in BodyJoint::limb_joints() {
            assert_eq!(
                by_name.get(part),
                by_shape.get(part),
                "{}: {part:?}",
                file.display()
            );
        }
    }
}

#[test]
fn every_joint_and_vertex_of_a_real_rig_lies_in_its_limb() {
    let Some(data) = testdata("every_joint_and_vertex_of_a_real_rig_lies_in_its_limb") else {
        return;
    };
    let model = load(&data.join("gltf/cc0-humanoids/quaternius_ual2_mannequin_female.glb"));
    let (skeleton, skin) = (
        model.skeleton.as_ref().unwrap(),
        model.skin.as_ref().unwrap(),
    );
    let humanoid = classify(&model);
    let limbs = humanoid.joint_limbs(skeleton);
    let limb_of = |name: &str| {
        let j = skeleton.joints.iter().position(|j| j.name == name);
        limbs[j.unwrap_or_else(|| panic!("no joint {name}"))]
    };
    // Unreal's names: fingers are their arm's, toes their leg's; the clavicles and the
    // spine are the torso's, the neck the head's.
    for (name, limb) in [
        ("thumb_02_l", Limb::Arm(Side::Left)),
        ("index_03_r", Limb::Arm(Side::Right)),
        ("lowerarm_l", Limb::Arm(Side::Left)),
        ("ball_r", Limb::Leg(Side::Right)),
        ("thigh_l", Limb::Leg(Side::Left)),
        ("clavicle_r", Limb::Torso),
        ("spine_02", Limb::Torso),
        ("neck_01", Limb::Head),
        ("Head", Limb::Head),
    ] {
        assert_eq!(limb_of(name), limb, "{name}");
    }
    // One limb a vertex, and every limb has many.
    let vertices = humanoid.vertex_limbs(skeleton, skin);
    assert_eq!(vertices.len(), model.mesh.positions.len());
    for limb in [
        Limb::Torso,
        Limb::Head,
        Limb::Arm(Side::Left),
        Limb::Arm(Side::Right),
        Limb::Leg(Side::Left),
        Limb::Leg(Side::Right),
    ] {
        let count = vertices.iter().filter(|&&l| l == limb).count();
        assert!(count > 100, "{limb:?}: {count} vertices");
    }
}

#[test]
fn a_skeleton_without_a_body_is_refused_with_what_is_missing() {
    let Some(data) = testdata("a_skeleton_without_a_body_is_refused_with_what_is_missing") else {
        return;
    };
    let model = load(&data.join("gltf/khronos/RiggedSimple.glb"));
    let error = Humanoid::classify(model.skeleton.as_ref().unwrap(), model.skin.as_ref())
        .unwrap_err()
        .to_string();
    assert!(error.contains("has no joint for the"), "{error}");
}

/// The annotated humanoid drawings: the project's two, and AnimatedDrawings' char1, char2
/// and char4 where the test data is (`test` names the test that skips them otherwise).
fn annotated_humanoids(test: &str) -> Vec<PathBuf> {
    let mut folders: Vec<PathBuf> = paths::CHARACTERS
        .iter()
        .map(|c| asset_dir().join(c))
        .collect();
    if let Some(data) = testdata(test) {
        let drawings = data.join("characters/animated-drawings");
        folders.extend(["char1", "char2", "char4"].map(|c| drawings.join(c)));
    }
    folders
}

#[test]
fn every_annotation_reads_with_its_joints_on_the_picture() {
    let folders = annotated_humanoids("every_annotation_reads_with_its_joints_on_the_picture");
    if let Some(data) = testdata("every_annotation_reads_with_its_joints_on_the_picture") {
        // char6 is a pig: its front legs read as a humanoid's arms, and it stands on them.
        let drawings = data.join("characters/animated-drawings");
        let pig = Annotation::load(&drawings.join("char6/char_cfg.yaml")).unwrap();
        assert_eq!(pig.joints.len(), 16);
        let points = pig.body_points().unwrap();
        assert_eq!(points.len(), 15);
        assert_eq!(
            points[&BodyJoint::Hand(Side::Right)],
            pig.position("right_foot_f").unwrap()
        );
        assert_eq!(legs_drawn(&points), 4);
        let mut lame = pig.clone();
        lame.joints.retain(|j| j.name != "left_knee_b");
        let error = lame.body_points().unwrap_err().to_string();
        assert!(error.contains("no `left_knee_b` joint"), "{error}");
    }
    for folder in folders {
        let annotation = Annotation::load(&folder.join("char_cfg.yaml"))
            .unwrap_or_else(|e| panic!("{}: {e}", folder.display()));
        let picture = image::open(folder.join("texture.png")).unwrap();
        assert_eq!(
            (annotation.width, annotation.height),
            (picture.width(), picture.height())
        );
        let points = annotation.body_points().unwrap();
        assert_eq!(points.len(), 15, "{}", folder.display());
        assert_eq!(legs_drawn(&points), 2, "{}", folder.display());
        for p in points.values() {
            assert!(
                p.x >= 0.0 && p.y >= 0.0 && p.x <= picture.width() as f32,
                "{}: {p}",
                folder.display()
            );
        }
    }
}

#[test]
fn a_posed_template_points_its_bones_along_the_annotation() {
    let Some(data) = testdata("a_posed_template_points_its_bones_along_the_annotation") else {
        return;
    };
    for file in [
        asset_dir().join(paths::MANNEQUIN),
        data.join("gltf/cc0-humanoids/quaternius_ual2_mannequin_female.glb"),
    ] {
        let model = load(&file);
        let humanoid = classify(&model);
        // char4 raises both arms beside the head and stands with the legs apart.
        let joints =
            Annotation::load(&data.join("characters/animated-drawings/char4/char_cfg.yaml"))
                .unwrap()
                .body_points()
                .unwrap();
        let posed = adjust_pose(
            &model,
            &humanoid,
            Some(&joints),
            &Default::default(),
            LimbPose::Parallel,
        );
        let before = model.skeleton.as_ref().unwrap().rest_positions();
        let after = posed.skeleton.as_ref().unwrap().rest_positions();
        for side in Side::BOTH {
            for (a, b) in [
                (BodyJoint::UpperArm(side), BodyJoint::LowerArm(side)),
                (BodyJoint::LowerArm(side), BodyJoint::Hand(side)),
                (BodyJoint::UpperLeg(side), BodyJoint::LowerLeg(side)),
                (BodyJoint::LowerLeg(side), BodyJoint::Foot(side)),
            ] {
                let (ja, jb) = (humanoid.joint(a), humanoid.joint(b));
                let bone = (after[jb] - after[ja]).truncate();
                let drawn = joints[&b] - joints[&a];
                let wanted = Vec2::new(drawn.x, -drawn.y);
                let angle = bone.angle_to(wanted).to_degrees().abs();
                assert!(angle < 0.5, "{}: {a:?} is {angle}° off", file.display());
                // Turning keeps every bone's length.
                let length = (before[jb] - before[ja]).length();
                assert!(((after[jb] - after[ja]).length() - length).abs() < 1e-4);
            }
        }
        // The mesh went with the bones: the raised hands are above the head.
        let top = posed.mesh.bounds().1.y;
        let head = after[humanoid.joint(BodyJoint::Head)].y;
        let hand = after[humanoid.joint(BodyJoint::Hand(Side::Left))].y;
        assert!(
            hand > head && top > hand,
            "{}: hand {hand}, head {head}",
            file.display()
        );
    }
}

/// Whether joint `j` hangs, at any depth, from `above` (or is it).
fn hangs_from(skeleton: &Skeleton, above: usize, j: usize) -> bool {
    j == above || is_ancestor(skeleton, above, j)
}

#[test]
fn a_turn_by_hand_turns_the_joint_and_all_below_it_after_the_picture_s_pose() {
    let Some(data) =
        testdata("a_turn_by_hand_turns_the_joint_and_all_below_it_after_the_picture_s_pose")
    else {
        return;
    };
    let joints = Annotation::load(&data.join("characters/animated-drawings/char4/char_cfg.yaml"))
        .unwrap()
        .body_points()
        .unwrap();
    let elbow = BodyJoint::LowerArm(Side::Left);
    let hip = BodyJoint::UpperLeg(Side::Right);
    let turns = PoseTurns::default().with(elbow, 30.0).with(hip, -20.0);
    for file in [
        asset_dir().join(paths::MANNEQUIN),
        data.join("gltf/cc0-humanoids/quaternius_ual2_mannequin_female.glb"),
    ] {
        let model = load(&file);
        let humanoid = classify(&model);
        let skeleton = model.skeleton.as_ref().unwrap();
        // After the picture's pose, and from the rest pose.
        for targets in [Some(&joints), None] {
            let unturned = adjust_pose(
                &model,
                &humanoid,
                targets,
                &PoseTurns::default(),
                LimbPose::Parallel,
            );
            let turned = adjust_pose(&model, &humanoid, targets, &turns, LimbPose::Parallel);
            let before = unturned.skeleton.as_ref().unwrap().rest_positions();
            let after = turned.skeleton.as_ref().unwrap().rest_positions();
            for (joint, degrees) in [(elbow, 30.0f32), (hip, -20.0)] {
                let pivot = humanoid.joint(joint);
                for j in 0..before.len() {
                    if hangs_from(skeleton, pivot, j) {
                        // Counter-clockwise as the picture shows it: about +Z, y up.
                        let wanted = Quat::from_rotation_z(degrees.to_radians())
                            * (before[j] - before[pivot]);
                        let moved = after[j] - after[pivot];
                        assert!(
                            moved.distance(wanted) < 1e-4,
                            "{}: joint {j} below {joint:?} is at {moved}, not {wanted}",
                            file.display()
                        );
                    }
                }
            }
            // What hangs from neither stays where the picture's pose put it.
            for j in 0..before.len() {
                let turned_joint = [elbow, hip]
                    .iter()
                    .any(|&joint| hangs_from(skeleton, humanoid.joint(joint), j));
                if !turned_joint {
                    assert_eq!(after[j], before[j], "{}: joint {j}", file.display());
                }
            }
            // No turns by hand: the picture's pose alone, bit for bit.
            assert_eq!(
                adjust_pose(
                    &model,
                    &humanoid,
                    targets,
                    &PoseTurns::default().with(elbow, 0.0),
                    LimbPose::Parallel,
                )
                .mesh
                .positions,
                unturned.mesh.positions
            );
        }
    }

    // A rigid template has no joints to turn.
    let mask = CoverageMask::from_gray(
        &image::open(data.join("characters/animated-drawings/char4/mask.png"))
            .unwrap()
            .to_luma8(),
    );
    let request = FitRequest {
        template: load(&asset_dir().join(paths::BOX)),
        mask,
        correspondences: Vec::new(),
        joints: None,
        pose: turns,
        parts: Vec::new(),
        view: None,
        options: FitOptions::default(),
    };
    assert!(matches!(fit(&request), Err(FitError::PoseOnRigid)));
}

/// A correspondence on a vertex inside the template's outline is refused, unless the fit
/// is asked to carry it to the outline (what a new pose asks): then it pins the silhouette
/// vertex nearest that vertex, at the same picture point.
#[test]
fn a_vertex_off_the_outline_is_refused_or_carried_to_the_nearest_on_it() {
    let Some(data) =
        testdata("a_vertex_off_the_outline_is_refused_or_carried_to_the_nearest_on_it")
    else {
        return;
    };
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let annotated = annotated_request(
        &template,
        &data.join("characters/animated-drawings/char4"),
        FitOptions::default(),
    );
    let mut session_request = annotated.request.clone();
    let first = fit(&session_request).unwrap();
    let mut pairs = first.pinned_correspondences();
    // The first pair's vertex swapped for the vertex nearest it that is not on the outline.
    let (vertex, at) = first.pinned[0];
    let on_outline = &first.silhouette.vertices;
    let place = |v: u32| {
        first
            .view
            .project_xy(first.posed.mesh.positions[v as usize])
    };
    let inner = (0..first.posed.mesh.positions.len() as u32)
        .filter(|v| !on_outline.contains(v))
        .min_by(|&a, &b| {
            place(a)
                .distance(place(vertex))
                .total_cmp(&place(b).distance(place(vertex)))
        })
        .unwrap();
    pairs[0] = Correspondence::vertex(inner, at);
    session_request.correspondences = pairs.clone();
    match fit(&session_request) {
        Err(FitError::Correspondence(CorrespondenceError::NotOnSilhouette {
            index: 0,
            vertex,
        })) => {
            assert_eq!(vertex, inner)
        }
        other => panic!("refused: {:?}", other.err()),
    }
    session_request.options.off_outline = OffOutline::Carry;
    let session = FitSession::start(&session_request).unwrap();
    let carried = session.first_correspondences();
    assert_eq!(carried.len(), pairs.len());
    assert_eq!(carried[1..], pairs[1..]);
    let TemplatePoint::Vertex(to) = carried[0].template else {
        panic!("a vertex pair");
    };
    assert!(on_outline.contains(&to));
    assert!(place(to).distance(place(inner)) <= place(vertex).distance(place(inner)) + 1e-3);
    assert_eq!(carried[0].picture, at);
    // Given back as carried, they fit the same, bit for bit.
    session_request.correspondences = carried.to_vec();
    session_request.options.off_outline = OffOutline::Refuse;
    assert_eq!(
        fit(&session_request).unwrap().model.mesh.positions,
        session.fitted().model.mesh.positions
    );
}

#[test]
fn landmark_correspondences_fit_without_vertex_numbers() {
    let model = load(&asset_dir().join(paths::MANNEQUIN));
    let view = FittingView {
        scale: 600.0 / 1.78,
        origin: Vec2::new(400.0, 650.0),
    };
    // The mask: the mannequin's own silhouette, widened by a quarter about x = 400.
    let widen = |p: Vec2| Vec2::new(400.0 + (p.x - 400.0) * 1.25, p.y);
    let projected: Vec<Vec2> = model
        .mesh
        .positions
        .iter()
        .map(|&p| widen(view.project_xy(p)))
        .collect();
    let triangles: Vec<[Vec2; 3]> = model
        .mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| projected[v as usize]))
        .collect();
    let mask: CoverageMask = triangle_coverage(800, 700, &triangles);
    // Where the landmarks are on the template, and so where they are in the widened picture.
    let humanoid = classify(&model);
    let rest = model.skeleton.as_ref().unwrap().rest_positions();
    let body = humanoid
        .parts()
        .into_iter()
        .map(|(part, j)| (part, view.project_xy(rest[j])))
        .collect();
    let silhouette = silhouette_loop(&model.mesh, &view).unwrap();
    let outline: Vec<Vec2> = silhouette
        .vertices
        .iter()
        .map(|&v| view.project_xy(model.mesh.positions[v as usize]))
        .collect();
    let correspondences: Vec<Correspondence> = find_places(&outline, &body)
        .into_iter()
        .filter_map(|(place, i)| match place {
            OutlinePlace::Landmark(l) => Some(Correspondence::landmark(l, widen(outline[i]))),
            OutlinePlace::Across { .. } => None,
        })
        .collect();
    assert_eq!(correspondences.len(), Landmark::ALL.len());
    let request = FitRequest {
        template: model.clone(),
        mask,
        correspondences,
        joints: None,
        pose: Default::default(),
        parts: Vec::new(),
        view: Some(view),
        options: FitOptions::default(),
    };
    let fitted = fit(&request).unwrap();
    let after: Vec<Vec2> = fitted
        .model
        .mesh
        .positions
        .iter()
        .map(|&p| view.project_xy(p))
        .collect();
    let iou = silhouette_iou(&request.mask, &after, &fitted.model.mesh.triangles);
    eprintln!("landmarks only, widened ×1.25: IoU {iou:.4}");
    assert!(iou > 0.95, "IoU {iou}");

    // A rigid template has no skeleton to find landmarks with.
    let rigid = load(&asset_dir().join(paths::BOX));
    let request = FitRequest {
        template: rigid,
        correspondences: vec![Correspondence::landmark(Landmark::HeadTop, Vec2::ZERO); 3],
        ..request
    };
    assert!(matches!(fit(&request), Err(FitError::LandmarksOnRigid)));
}

/// The neck side and the armpit are both the most concave point near the shoulder, on the
/// outline's runs from the hand to the head top and to the foot: on the project's drawings
/// and the real ones (arms out, pigtails, arms raised) one lies above the shoulder joint and
/// the other below it.
#[test]
fn a_neck_side_is_found_above_each_shoulder_and_an_armpit_below() {
    for folder in
        annotated_humanoids("a_neck_side_is_found_above_each_shoulder_and_an_armpit_below")
    {
        let joints = Annotation::load(&folder.join("char_cfg.yaml"))
            .unwrap()
            .body_points()
            .unwrap();
        let mask =
            CoverageMask::from_gray(&image::open(folder.join("mask.png")).unwrap().to_luma8());
        let contour = contour_loop(&mask, DEFAULT_SPACING).unwrap();
        let places = find_places(&contour.points, &joints);
        let at = |landmark| {
            places
                .iter()
                .find(|&&(place, _)| place == OutlinePlace::Landmark(landmark))
                .map(|&(_, i)| contour.points[i])
                .unwrap_or_else(|| panic!("{}: no {}", folder.display(), landmark.name()))
        };
        for side in Side::BOTH {
            let shoulder = joints[&BodyJoint::UpperArm(side)];
            let (neck_side, armpit) = (at(Landmark::NeckSide(side)), at(Landmark::Armpit(side)));
            // Picture y grows downward.
            assert!(
                neck_side.y < shoulder.y && armpit.y > shoulder.y,
                "{} {side:?}: neck side {neck_side}, armpit {armpit}, shoulder {shoulder}",
                folder.display()
            );
        }
    }
}
