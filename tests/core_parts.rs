//! Parts drawn in front of the body (§3), each fitted to its own contour: on a real drawing
//! with an arm marked by a brush, and on an arm drawn across the chest (thicker than the
//! template's), where the character's outline says nothing of the arm.

use crate::common::{annotated_request, asset_dir, load, output_dir, testdata};
use bevy::math::Vec2;
use bevy_picture_character::{
    core::{
        FitError, FitOptions, FitRequest, FitSession, FittedCharacter, PoseTurns,
        annotation::BodyPoints,
        body::{
            Body,
            humanoid::{BodyJoint, Limb, Side},
        },
        fit,
        mask::CoverageMask,
        metrics::silhouette_iou,
        overlay::draw_overlay,
        part::{OccludingPart, PartError},
        raster::triangle_coverage,
        texture::{CharacterTexture, TextureCrop, paint::BrushStroke},
        view::FittingView,
    },
    defaults::paths,
};
use image::{Rgba, RgbaImage};

/// Whether each vertex of `fitted` hangs from `limb`.
pub(crate) fn of_limb(fitted: &FittedCharacter, limb: Limb) -> Vec<bool> {
    let body = fitted.body.as_ref().expect("a fit with a body");
    let posed = &fitted.posed;
    let regions = body.vertex_regions(
        posed.skeleton.as_ref().unwrap(),
        posed.skin.as_ref().unwrap(),
    );
    let region = body.limb_region(limb);
    regions.into_iter().map(|r| r == region).collect()
}

/// The IoU of the fitted `limb` alone (its triangles, where the fit put them) with `mask`.
pub(crate) fn limb_iou(fitted: &FittedCharacter, limb: Limb, mask: &CoverageMask) -> f64 {
    let of_limb = of_limb(fitted, limb);
    let triangles: Vec<[u32; 3]> = fitted
        .posed
        .mesh
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&v| of_limb[v as usize]))
        .copied()
        .collect();
    let projected = fitted.view.project_all_xy(&fitted.model.mesh.positions);
    silhouette_iou(mask, &projected, &triangles)
}

/// Of the vertices of the right forearm and hand of `fitted` (of the right arm, past the
/// elbow) that the view sees over the rest of the body, the share in front of the body's
/// front surface there.
fn in_front_of_body(fitted: &FittedCharacter) -> f64 {
    let of_limb = of_limb(fitted, Limb::Arm(Side::Right));
    let positions = &fitted.model.mesh.positions;
    let humanoid = fitted.body.as_ref().unwrap().humanoid();
    let joints = fitted.model.skeleton.as_ref().unwrap().rest_positions();
    let [shoulder, elbow] = [
        BodyJoint::UpperArm(Side::Right),
        BodyJoint::LowerArm(Side::Right),
    ]
    .map(|j| joints[humanoid.get(j).unwrap()].truncate());
    let past_elbow = |p: bevy::math::Vec3| {
        (p.truncate() - shoulder).dot(elbow - shoulder) >= (elbow - shoulder).length_squared()
    };
    let (lo, hi) = fitted.model.mesh.bounds();
    let cell = (hi.y - lo.y) / 100.0;
    let key = |p: bevy::math::Vec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let mut front = std::collections::HashMap::new();
    for (p, _) in positions.iter().zip(&of_limb).filter(|(_, l)| !**l) {
        let z = front.entry(key(*p)).or_insert(f32::NEG_INFINITY);
        *z = z.max(p.z);
    }
    let over: Vec<bool> = positions
        .iter()
        .zip(&of_limb)
        .filter(|&(p, l)| *l && past_elbow(*p))
        .filter_map(|(p, _)| front.get(&key(*p)).map(|&z| p.z > z))
        .collect();
    over.iter().filter(|&&f| f).count() as f64 / over.len().max(1) as f64
}

/// `a` and `b` combined pixel by pixel by `f` (`f32::min`: where both cover).
pub(crate) fn combined(a: &CoverageMask, b: &CoverageMask, f: fn(f32, f32) -> f32) -> CoverageMask {
    let values = a
        .values()
        .iter()
        .zip(b.values())
        .map(|(x, y)| f(*x, *y))
        .collect();
    CoverageMask::from_values(a.width, a.height, values)
}

/// A fit of `request` alone and with `part`, compared: each fit's IoU of the part's limb
/// with the part's mask (inside the character's) and of the whole with the character's
/// mask. The fit with the part is drawn over `picture` as `name` under
/// `target/test-output/core_parts/`.
struct Compared {
    limb: [f64; 2],
    outline: [f64; 2],
    alone: FittedCharacter,
    with_part: FittedCharacter,
}

impl Compared {
    /// The limb fitted as a part covers its mask by more than `gain` better than alone and
    /// well (IoU over 0.85), and the character's outline is fitted as well as before.
    fn assert_better_by(&self, gain: f64) {
        let ([before, after], [outline_before, outline_after]) = (self.limb, self.outline);
        assert!(after > before + gain, "{after} as a part, {before} alone");
        assert!(after > 0.85, "{after}");
        assert!(outline_after > outline_before - 0.01, "{outline_after}");
    }
}

fn compare(request: &FitRequest, part: OccludingPart, picture: &RgbaImage, name: &str) -> Compared {
    let marked = combined(&part.mask, &request.mask, f32::min);
    let limb = part.limb;
    let alone = fit(request).unwrap();
    let with_part = fit(&FitRequest {
        parts: vec![part],
        ..request.clone()
    })
    .unwrap();
    let dir = output_dir().join("core_parts");
    std::fs::create_dir_all(&dir).unwrap();
    draw_overlay(picture, &with_part, request.joints.as_ref())
        .save(dir.join(name))
        .unwrap();
    assert_eq!(with_part.parts.len(), 1);
    let fitted_part = &with_part.parts[0];
    assert_eq!(fitted_part.limb, limb);
    assert_eq!(
        fitted_part.targets.len(),
        fitted_part.silhouette.vertices.len()
    );
    let outline = |fitted: &FittedCharacter| {
        let projected = fitted.view.project_all_xy(&fitted.model.mesh.positions);
        silhouette_iou(&request.mask, &projected, &fitted.model.mesh.triangles)
    };
    let compared = Compared {
        limb: [&alone, &with_part].map(|f| limb_iou(f, limb, &marked)),
        outline: [&alone, &with_part].map(outline),
        alone,
        with_part,
    };
    eprintln!(
        "{name}: the {} against its mask, IoU {:.3} alone, {:.3} as a part; the character's \
         outline {:.3}, {:.3}",
        limb.describe(),
        compared.limb[0],
        compared.limb[1],
        compared.outline[0],
        compared.outline[1]
    );
    compared
}

/// On char1 (a real drawing), its right arm marked with a brush along its annotated joints:
/// fitted to its own contour, the arm covers what the brush marked better than it does
/// fitted to the outline alone, and the character's outline is fitted as well as before.
#[test]
fn a_brushed_arm_of_a_real_drawing_is_fitted_to_its_own_contour() {
    let Some(data) = testdata("a_brushed_arm_of_a_real_drawing_is_fitted_to_its_own_contour")
    else {
        return;
    };
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let character = data.join("characters/animated-drawings/char1");
    let annotated = annotated_request(&template, &character, FitOptions::default());
    let joints = &annotated.joints;
    let arm = [
        BodyJoint::UpperArm(Side::Right),
        BodyJoint::LowerArm(Side::Right),
        BodyJoint::Hand(Side::Right),
    ]
    .map(|joint| joints[&joint]);
    // On past the wrist, over the fist.
    let fist = arm[2] + (arm[2] - arm[1]).normalize() * 25.0;
    let stroke = BrushStroke {
        radius: 45.0,
        colour: [255; 4],
        points: vec![arm[0], arm[1], arm[2], fist],
    };
    let mask = &annotated.request.mask;
    let size = (mask.width, mask.height);
    let part = OccludingPart::marked(Limb::Arm(Side::Right), size, None, &[stroke]);
    let compared = compare(
        &annotated.request,
        part,
        &annotated.picture,
        "char1_arm.png",
    );
    compared.assert_better_by(0.0);
}

/// The project's character with its right arm drawn across its belly, fitted by its joints:
/// with the arm's own mask as a part, the arm takes the drawn arm's shape, and the outline
/// stays as well fitted; the fit follows a drag and settles back to the same fit.
#[test]
fn the_generated_arm_across_the_body_is_fitted_as_a_part() {
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let folder = asset_dir().join(paths::ARM_ACROSS);
    let annotated = annotated_request(&template, &folder, FitOptions::default());
    let arm = image::open(folder.join("right_arm_mask.png"))
        .unwrap()
        .to_luma8();
    let part = OccludingPart {
        limb: Limb::Arm(Side::Right),
        mask: CoverageMask::from_gray(&arm),
    };
    let request = FitRequest {
        parts: vec![part.clone()],
        ..annotated.request.clone()
    };
    let compared = compare(
        &annotated.request,
        part,
        &annotated.picture,
        "arm_across.png",
    );
    compared.assert_better_by(0.05);

    // The body behind the arm (the belly, front and back) takes the shirt's colours round
    // the arm, not the arm's: of its vertices where the arm is drawn, many wear the arm's
    // skin (the forearm's, the hand's; the rest is under the sleeve) when textured from the
    // picture alone, and hardly any once hidden.
    let fitted = &compared.with_part;
    let arm = of_limb(fitted, Limb::Arm(Side::Right));
    let places = fitted.view.project_all_xy(&fitted.model.mesh.positions);
    let behind: Vec<usize> = (0..places.len())
        .filter(|&v| {
            !arm[v]
                && request.parts[0]
                    .mask
                    .get(places[v].x as i64, places[v].y as i64)
                    > 0.5
        })
        .collect();
    let skin_coloured = |texture: &CharacterTexture| {
        let size = Vec2::new(texture.image.width() as f32, texture.image.height() as f32);
        let skin = behind
            .iter()
            .filter(|&&v| {
                let at = (texture.uvs[v] * size).floor();
                let texel = texture.image.get_pixel(at.x as u32, at.y as u32).0;
                let skin = [247.0, 206.0, 170.0];
                (0..3)
                    .map(|c| (texel[c] as f32 - skin[c]).abs())
                    .sum::<f32>()
                    < 40.0
            })
            .count();
        skin as f64 / behind.len() as f64
    };
    let mut crop = TextureCrop::new(&annotated.picture, &request.mask, None);
    let worn = skin_coloured(&crop.texture(fitted));
    crop.hide_behind(&request.parts);
    let hidden = skin_coloured(&crop.texture(fitted));
    eprintln!(
        "{} body vertices behind the arm: {worn:.3} skin-coloured from the picture alone, \
         {hidden:.3} hidden",
        behind.len()
    );
    assert!(behind.len() > 100, "{}", behind.len());
    assert!(worn > 0.25 && hidden < 0.02, "{worn} {hidden}");

    // In 3D the forearm lies in front of the belly it is drawn over, not inside it.
    let [inside, in_front] = [&compared.alone, fitted].map(in_front_of_body);
    eprintln!(
        "the forearm's vertices over the body, in front of it: {inside:.3} alone, \
         {in_front:.3} as a part"
    );
    assert!(
        in_front > 0.95 && in_front > inside + 0.2,
        "{in_front} {inside}"
    );

    // A drag re-solves with the part still pinned to its contour; back where it was and
    // settled, it is the first fit, bit for bit.
    let mut session = FitSession::start(&request).unwrap();
    let (_, at) = session.fitted().pinned[0];
    let dragged = session.drag(0, at + Vec2::new(0.0, 12.0)).unwrap();
    assert_eq!(dragged.parts, compared.with_part.parts);
    session.drag(0, at).unwrap();
    let settled = session.settle().unwrap();
    assert_eq!(
        settled.model.mesh.positions,
        compared.with_part.model.mesh.positions
    );
}

/// The mannequin's right arm turned down and across its belly, drawn thicker than the
/// template's: the character's outline hardly shows the forearm, so fitted to the outline
/// alone it keeps the template's width; marked as a part, it takes the drawn arm's.
#[test]
fn an_arm_drawn_across_the_body_takes_its_drawn_width_as_a_part() {
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let skeleton = template.skeleton.as_ref().unwrap();
    let body = Body::recognise(skeleton, template.skin.as_ref()).unwrap();
    let turns = PoseTurns::default()
        .with(BodyJoint::UpperArm(Side::Right), 70.0)
        .with(BodyJoint::LowerArm(Side::Right), 100.0);
    let posed = body.pose(&template, None, &turns);
    let (width, height) = (400, 560);
    let bounds = posed.mesh.bounds();
    let view = FittingView::over_contour((Vec2::new(60.0, 30.0), Vec2::new(340.0, 530.0)), bounds);
    let projected = view.project_all_xy(&posed.mesh.positions);
    let skeleton = posed.skeleton.as_ref().unwrap();
    let regions = body.vertex_regions(skeleton, posed.skin.as_ref().unwrap());
    let limb = Limb::Arm(Side::Right);
    let arm_region = body.limb_region(limb);
    let corners = |t: &[u32; 3]| t.map(|v| projected[v as usize]);
    let (arm, rest): (Vec<[u32; 3]>, Vec<[u32; 3]>) = posed
        .mesh
        .triangles
        .iter()
        .partition(|t| t.iter().all(|&v| regions[v as usize] == arm_region));
    // The drawn arm: the template's, half as thick again about its bones.
    let rest_positions = skeleton.rest_positions();
    let humanoid = body.humanoid();
    let bone = |joint: BodyJoint| view.project_xy(rest_positions[humanoid.get(joint).unwrap()]);
    let arm_points = [
        bone(BodyJoint::UpperArm(Side::Right)),
        bone(BodyJoint::LowerArm(Side::Right)),
        bone(BodyJoint::Hand(Side::Right)),
    ];
    let thicker: Vec<[Vec2; 3]> = arm
        .iter()
        .map(|t| {
            corners(t).map(|p| {
                let on_bone = nearest_on(&arm_points, p);
                on_bone + (p - on_bone) * 1.5
            })
        })
        .collect();
    let drawn_arm = triangle_coverage(width, height, &thicker);
    let rest_triangles: Vec<[Vec2; 3]> = rest.iter().map(corners).collect();
    let character = triangle_coverage(width, height, &rest_triangles);
    let mask = combined(&character, &drawn_arm, f32::max);
    let picture = RgbaImage::from_fn(width, height, |x, y| {
        let (arm, body) = (
            drawn_arm.get(x as i64, y as i64),
            mask.get(x as i64, y as i64),
        );
        match (arm > 0.5, body > 0.5) {
            (true, _) => Rgba([200, 120, 60, 255]),
            (false, true) => Rgba([90, 140, 200, 255]),
            _ => Rgba([255, 255, 255, 255]),
        }
    });
    let joints: BodyPoints = humanoid
        .parts()
        .into_iter()
        .map(|(joint, j)| (joint, view.project_xy(rest_positions[j])))
        .collect();
    let request = FitRequest {
        template: template.clone(),
        mask: mask.clone(),
        correspondences: Vec::new(),
        joints: Some(joints.clone()),
        pose: PoseTurns::default(),
        parts: Vec::new(),
        view: Some(view),
        options: FitOptions::default(),
    };
    let part = OccludingPart {
        limb,
        mask: drawn_arm.clone(),
    };
    compare(&request, part.clone(), &picture, "across.png").assert_better_by(0.05);

    // The same part twice, the torso as a part, and a part painted off the character are
    // each refused with the reason.
    let refused = |parts: Vec<OccludingPart>| {
        fit(&FitRequest {
            parts,
            ..request.clone()
        })
        .err()
    };
    assert!(matches!(
        refused(vec![part.clone(), part.clone()]),
        Some(FitError::Part(PartError::Twice(l))) if l == limb
    ));
    let torso = OccludingPart {
        limb: Limb::Torso,
        ..part.clone()
    };
    assert!(matches!(
        refused(vec![torso]),
        Some(FitError::Part(PartError::Trunk(_)))
    ));
    let nowhere = OccludingPart {
        limb,
        mask: CoverageMask::from_values(width, height, vec![0.0; (width * height) as usize]),
    };
    let error = refused(vec![nowhere]).expect("an unmarked part is refused");
    assert!(
        error.to_string().contains("right arm"),
        "the error names the part: {error}"
    );
}

/// The point of the polyline `points` nearest `p`.
fn nearest_on(points: &[Vec2], p: Vec2) -> Vec2 {
    points
        .windows(2)
        .map(|w| {
            let (a, axis) = (w[0], w[1] - w[0]);
            a + axis * ((p - a).dot(axis) / axis.length_squared()).clamp(0.0, 1.0)
        })
        .min_by(|x, y| x.distance(p).total_cmp(&y.distance(p)))
        .unwrap()
}
