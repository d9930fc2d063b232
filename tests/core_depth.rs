//! Issue 23's depth proportions: every fitted drawing, by both humanoid templates, has round
//! limbs, feet that are not skis and no step in depth from one bone to the next, by the
//! default depth rule; the paper's width ratio (§4.4) is measured beside it. Each extent is
//! over the vertices a bone dominates, from the 5th to the 95th percentile.

use crate::common::{asset_dir, fit_annotated, load, testdata};
use bevy::math::{Vec2, Vec3};
use bevy_picture_character::{
    core::{
        FitOptions, FittedCharacter,
        body::humanoid::{BodyJoint, Side},
        deform::{
            depth::{DepthRule, Dominated, Extent, PartKind},
            thickness::{BoneSegment, bone_segments},
        },
        template::TemplateModel,
    },
    defaults::paths,
};

/// Issue 23's bounds: a limb segment's depth over its width across it, a foot's depth as a
/// share of the character's height, and the most the depth may step at a joint (the fitted
/// depth over the posed template's, either side of it).
const ROUND_LIMB: (f32, f32) = (0.6, 1.6);
const FOOT_DEPTH: f32 = 0.18;
const NEIGHBOUR_STEP: f32 = 1.25;

/// A model's vertices and bones in the fitting view, with the vertices each bone dominates.
struct InView {
    vertices: Vec<Vec3>,
    bones: Vec<BoneSegment>,
    extents: Vec<Option<Extent>>,
}

fn in_view(model: &TemplateModel, fitted: &FittedCharacter, dominated: &Dominated) -> InView {
    let skeleton = model.skeleton.as_ref().expect("a skeleton");
    let parents: Vec<Option<usize>> = skeleton.joints.iter().map(|j| j.parent).collect();
    let project =
        |points: &[Vec3]| -> Vec<Vec3> { points.iter().map(|&p| fitted.view.project(p)).collect() };
    let vertices = project(&model.mesh.positions);
    let bones = bone_segments(&project(&skeleton.rest_positions()), &parents);
    let extents = dominated.extents(&vertices, &bones, &parents);
    InView {
        vertices,
        bones,
        extents,
    }
}

/// What one fit's depths are: the least and most of the limb segments' depth over width,
/// the deeper foot's depth over the height, and the largest step at a joint.
#[derive(Debug)]
struct Depths {
    limbs: (f32, f32),
    foot: f32,
    /// The largest step, and where it is.
    step: (f32, String),
}

fn measure(fitted: &FittedCharacter) -> Depths {
    let skeleton = fitted.model.skeleton.as_ref().expect("a skeleton");
    let skin = fitted.model.skin.as_ref().expect("a skin");
    let body = fitted.body.as_ref().expect("a body");
    let dominated = Dominated::new(skin, skeleton.joints.len());
    let after = in_view(&fitted.model, fitted, &dominated);
    let before = in_view(&fitted.posed, fitted, &dominated);
    let kinds = PartKind::of_joints(body, skeleton);

    let mut limbs = (f32::MAX, f32::MIN);
    for (k, extent) in after.extents.iter().enumerate() {
        if let (PartKind::LimbSegment, Some(e)) = (kinds[k], extent) {
            let round = e.depth / e.across;
            limbs = (limbs.0.min(round), limbs.1.max(round));
        }
    }

    let ys = after.vertices.iter().map(|p| p.y);
    let height = ys.clone().fold(f32::MIN, f32::max) - ys.fold(f32::MAX, f32::min);
    let parts = body.humanoid().joint_parts(skeleton);
    let foot = Side::BOTH
        .into_iter()
        .filter_map(|side| {
            let of_foot = |k: usize| {
                matches!(parts[k], Some(BodyJoint::Foot(s) | BodyJoint::Toes(s)) if s == side)
            };
            let points = (0..parts.len())
                .filter(|&k| of_foot(k))
                .flat_map(|k| dominated.of(k))
                .map(|&v| after.vertices[v as usize]);
            // Only its depth is wanted: any direction across will do.
            Extent::of(points, Vec2::X)
        })
        .map(|e| e.depth / height)
        .fold(0.0, f32::max);

    // The fitted depth over the posed template's, of bone `k`'s vertices between `along.0`
    // and `along.1` of the way down it (on the posed template).
    let scale_near = |k: usize, along: (f32, f32)| {
        let bone = before.bones[k];
        let (a, b) = (bone.start.truncate(), bone.end.truncate());
        let t = |v: u32| {
            let p = before.vertices[v as usize].truncate();
            ((p - a).dot(b - a) / (b - a).length_squared().max(1e-6)).clamp(0.0, 1.0)
        };
        let near: Vec<u32> = dominated
            .of(k)
            .iter()
            .copied()
            .filter(|&v| (along.0..=along.1).contains(&t(v)))
            .collect();
        let extent =
            |of: &InView| Extent::of(near.iter().map(|&v| of.vertices[v as usize]), Vec2::X);
        match (extent(&after), extent(&before)) {
            (Some(a), Some(b)) if b.depth > 1e-3 => Some(a.depth / b.depth),
            _ => None,
        }
    };
    // At each joint between a bone and its only child: the last quarter of the one against
    // the first quarter of the other. Not where a limb leaves the trunk (a stick arm on a
    // wide body is a step the drawing makes), nor inside a hand or a foot (one piece, one
    // scale: what differs between a finger's few vertices is where the fit moved them).
    let mut step = (1.0f32, String::new());
    for (k, joint) in skeleton.joints.iter().enumerate() {
        let Some(parent) = joint.parent else { continue };
        let siblings = skeleton.joints.iter().filter(|j| j.parent == Some(parent));
        let leaves_trunk = kinds[parent] == PartKind::Trunk && kinds[k] == PartKind::LimbSegment;
        let in_one_piece =
            matches!(kinds[k], PartKind::Hand | PartKind::Foot) && kinds[parent] == kinds[k];
        if siblings.count() > 1 || leaves_trunk || in_one_piece {
            continue;
        }
        if let (Some(mine), Some(theirs)) =
            (scale_near(k, (0.0, 0.25)), scale_near(parent, (0.75, 1.0)))
        {
            let this = (mine / theirs).max(theirs / mine);
            if this > step.0 {
                step = (
                    this,
                    format!("{} on {}", joint.name, skeleton.joints[parent].name),
                );
            }
        }
    }
    Depths { limbs, foot, step }
}

#[test]
fn fitted_depths_follow_what_each_part_is() {
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let mut cases: Vec<(String, &TemplateModel, std::path::PathBuf)> = paths::CHARACTERS
        .iter()
        .map(|folder| {
            let name = folder.rsplit('/').next().unwrap();
            (
                format!("mannequin_{name}"),
                &mannequin,
                asset_dir().join(folder),
            )
        })
        .collect();
    let quaternius;
    if let Some(data) = testdata("fitted_depths_follow_what_each_part_is") {
        quaternius = load(&data.join("gltf/cc0-humanoids/quaternius_ual2_mannequin_female.glb"));
        for (name, template) in [("mannequin", &mannequin), ("quaternius", &quaternius)] {
            for drawing in ["char1", "char2", "char4"] {
                let folder = data.join("characters/animated-drawings").join(drawing);
                cases.push((format!("{name}_{drawing}"), template, folder));
            }
        }
    }
    let mut failures = Vec::new();
    for (label, template, folder) in &cases {
        for depth in DepthRule::ALL {
            let options = FitOptions {
                depth,
                ..FitOptions::default()
            };
            let fit =
                fit_annotated(template, folder, options).unwrap_or_else(|e| panic!("{label}: {e}"));
            let d = measure(&fit.fitted);
            eprintln!(
                "{label} ({}): limb depth/width {:.2}–{:.2}, foot depth {:.3} of the height, step between bones ×{:.2} ({})",
                depth.name(),
                d.limbs.0,
                d.limbs.1,
                d.foot,
                d.step.0,
                d.step.1
            );
            if depth != DepthRule::default() {
                continue;
            }
            if d.limbs.0 < ROUND_LIMB.0 || d.limbs.1 > ROUND_LIMB.1 {
                failures.push(format!("{label}: limb depth/width {:?}", d.limbs));
            }
            if d.foot > FOOT_DEPTH {
                failures.push(format!("{label}: foot depth {:.3} of the height", d.foot));
            }
            if d.step.0 > NEIGHBOUR_STEP {
                failures.push(format!(
                    "{label}: a step of ×{:.2} at {}",
                    d.step.0, d.step.1
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
