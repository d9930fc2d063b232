//! The whole fit on pictures whose answer is known: a template fitted to its own silhouette
//! comes back where it was, and to a widened silhouette it widens.

use crate::common::{asset_dir, output_dir, projected_positions};
use bevy::math::{Vec2, Vec3};
use bevy_picture_character::{
    core::{
        Correspondence, FitOptions, FitRequest, FittedCharacter,
        contour::{DEFAULT_SPACING, contour_loop},
        deform::silhouette::SilhouetteSpacing,
        fit,
        mask::CoverageMask,
        metrics::{folded_triangles, joints_inside_mask, polygon_iou, silhouette_iou},
        overlay::draw_overlay,
        prop::corner_correspondences,
        raster::triangle_coverage,
        silhouette::silhouette_loop,
        template::{TemplateModel, TemplateOptions, load_template},
        view::FittingView,
    },
    defaults::paths,
};

fn mannequin() -> TemplateModel {
    load_template(
        &asset_dir().join(paths::MANNEQUIN),
        &TemplateOptions::default(),
    )
    .unwrap()
}

/// A view drawing the mannequin 600 px tall on an 800 × 700 picture.
fn view() -> FittingView {
    FittingView {
        scale: 600.0 / 1.78,
        origin: Vec2::new(400.0, 650.0),
    }
}

/// The template's own silhouette, with `x` stretched by `widen` about the picture's centre.
fn silhouette_mask(model: &TemplateModel, view: &FittingView, widen: f32) -> CoverageMask {
    let project = |p: Vec3| {
        let q = view.project_xy(p);
        Vec2::new(400.0 + (q.x - 400.0) * widen, q.y)
    };
    let triangles: Vec<[Vec2; 3]> = model
        .mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| project(model.mesh.positions[v as usize])))
        .collect();
    triangle_coverage(800, 700, &triangles)
}

/// Correspondences at `count` evenly spaced silhouette vertices, each to where `place` puts it.
fn even_correspondences(
    model: &TemplateModel,
    view: &FittingView,
    count: usize,
    place: impl Fn(Vec2) -> Vec2,
) -> Vec<Correspondence> {
    let silhouette = silhouette_loop(&model.mesh, view).unwrap();
    let n = silhouette.vertices.len();
    (0..count)
        .map(|k| {
            let vertex = silhouette.vertices[k * n / count];
            Correspondence::vertex(
                vertex,
                place(view.project_xy(model.mesh.positions[vertex as usize])),
            )
        })
        .collect()
}

/// Fits `model` to `mask` in `view`; returns the fit and its vertices in the picture.
fn fit_in_view(
    model: &TemplateModel,
    view: &FittingView,
    mask: &CoverageMask,
    correspondences: Vec<Correspondence>,
    options: FitOptions,
) -> (FittedCharacter, Vec<Vec2>) {
    let request = FitRequest {
        correspondences,
        template: model.clone(),
        mask: mask.clone(),
        joints: None,
        pose: Default::default(),
        parts: Vec::new(),
        view: Some(*view),
        options,
    };
    let fitted = fit(&request).unwrap();
    let projected = projected_positions(&fitted.model, view);
    (fitted, projected)
}

/// Issue 3 asks for joints within 1% of the height. With the template's own spacing of
/// silhouette vertices the fit gives the template back (0.06%); the paper's equal arc
/// length slides silhouette vertices along the outline (most at the feet) and reaches 2%.
#[test]
fn a_template_fitted_to_its_own_silhouette_stays_where_it_was() {
    let model = mannequin();
    let view = view();
    let mask = silhouette_mask(&model, &view, 1.0);
    for (spacing, joint_bound) in [
        (SilhouetteSpacing::AsTemplate, 0.01),
        (SilhouetteSpacing::EqualArc, 0.02),
    ] {
        let options = FitOptions {
            spacing,
            ..FitOptions::default()
        };
        let (fitted, projected) = fit_in_view(
            &model,
            &view,
            &mask,
            even_correspondences(&model, &view, 24, |p| p),
            options,
        );
        let iou = silhouette_iou(&mask, &projected, &fitted.model.mesh.triangles);
        let bound = polygon_iou(&mask, &fitted.silhouette_targets);
        let before = projected_positions(&model, &view);
        let (folded, fraction) = folded_triangles(&before, &projected, &model.mesh.triangles);
        eprintln!(
            "round trip, {spacing:?}: IoU {iou:.4}, bound IoU {bound:.4}, folded {folded} ({:.2}%), {:?}",
            fraction * 100.0,
            fitted.timings
        );
        assert!(iou >= 0.99, "{spacing:?}: IoU {iou}");
        let height = 600.0;
        let joints_before = model.skeleton.as_ref().unwrap().rest_positions();
        let joints_after = fitted.model.skeleton.as_ref().unwrap().rest_positions();
        let skeleton = &model.skeleton.as_ref().unwrap().joints;
        let mut worst = (0.0f32, "");
        for ((a, b), joint) in joints_before.iter().zip(&joints_after).zip(skeleton) {
            let moved = view.project_xy(*a).distance(view.project_xy(*b));
            if moved > worst.0 {
                worst = (moved, &joint.name);
            }
        }
        eprintln!(
            "round trip, {spacing:?}: the joint that moved most is {} ({:.1} px, {:.2}% of the height)",
            worst.1,
            worst.0,
            worst.0 / height * 100.0
        );
        assert!(
            worst.0 < joint_bound * height,
            "{spacing:?}: {} moved {} px",
            worst.1,
            worst.0
        );
        let inside = joints_inside_mask(
            &mask,
            &joints_after
                .iter()
                .map(|&p| view.project(p))
                .collect::<Vec<_>>(),
        );
        assert_eq!(inside, 1.0);
    }
}

#[test]
fn a_widened_silhouette_widens_the_character_and_its_depth() {
    let model = mannequin();
    let view = view();
    let widen = 1.3;
    let mask = silhouette_mask(&model, &view, widen);
    let place = |p: Vec2| Vec2::new(400.0 + (p.x - 400.0) * widen, p.y);
    let (fitted, projected) = fit_in_view(
        &model,
        &view,
        &mask,
        even_correspondences(&model, &view, 16, place),
        FitOptions::default(),
    );
    let iou = silhouette_iou(&mask, &projected, &fitted.model.mesh.triangles);
    eprintln!("widened ×{widen}: IoU {iou:.4}");
    assert!(iou > 0.97, "IoU {iou}");
    // The torso is wider, so (§4.4) it is deeper too.
    let depth = |m: &TemplateModel| {
        let torso: Vec<f32> = m
            .mesh
            .positions
            .iter()
            .filter(|p| (1.1..1.4).contains(&p.y) && p.x.abs() < 0.1)
            .map(|p| p.z)
            .collect();
        torso.iter().copied().fold(f32::MIN, f32::max)
            - torso.iter().copied().fold(f32::MAX, f32::min)
    };
    let ratio = depth(&fitted.model) / depth(&model);
    eprintln!("torso depth ratio {ratio:.3}");
    assert!(ratio > 1.1, "torso depth ×{ratio}");
}

#[test]
fn a_rigid_box_fits_the_stack_of_books_without_a_skeleton() {
    let model = load_template(&asset_dir().join(paths::BOX), &TemplateOptions::default()).unwrap();
    let scene = asset_dir().join(paths::ROOM_SCENE);
    let mask = CoverageMask::from_gray(
        &image::open(scene.join("books_mask.png"))
            .expect("books_mask.png")
            .to_luma8(),
    );
    let contour = contour_loop(&mask, DEFAULT_SPACING).unwrap();
    let (lo, hi) = contour.bounds();
    let view = FittingView::over_contour((lo, hi), model.mesh.bounds());
    let correspondences = corner_correspondences(&model, &mask, &view).unwrap();
    let (fitted, projected) =
        fit_in_view(&model, &view, &mask, correspondences, FitOptions::default());
    let iou = silhouette_iou(&mask, &projected, &fitted.model.mesh.triangles);
    let bound = polygon_iou(&mask, &fitted.silhouette_targets);
    eprintln!(
        "box on the books: IoU {iou:.4} (bound {bound:.4}, {} silhouette vertices)",
        fitted.silhouette.vertices.len()
    );
    let picture = image::open(scene.join("picture.png")).unwrap().to_rgba8();
    draw_overlay(&picture, &fitted, None)
        .save(output_dir().join("fit_box_books.png"))
        .unwrap();
    // The box's outline has few vertices, so its straight edges cut across the books' steps:
    // the bound is what it can reach, and the skin fit must reach it.
    assert!(
        bound > 0.93 && iou > bound - 0.01,
        "IoU {iou}, bound {bound}"
    );
    assert!(fitted.model.skeleton.is_none() && fitted.body.is_none());
    // No thickness adjustment for a rigid template: the depth stays the box's.
    let depth = |m: &TemplateModel| {
        let (lo, hi) = m.mesh.bounds();
        hi.z - lo.z
    };
    assert!((depth(&fitted.model) - depth(&model)).abs() < 1e-4);
}

/// Issue 24: an annotated joint or a correspondence far outside the picture (a mistyped
/// coordinate made the fit allocate gigabytes, or read as correspondences that cross) or not
/// a number is refused before anything is posed, naming what is wrong.
#[test]
fn a_point_far_outside_the_picture_is_refused() {
    use crate::common::annotated_request;
    use bevy_picture_character::core::{
        FitError,
        body::humanoid::{BodyJoint, Side},
    };
    let template = mannequin();
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let request = annotated_request(&template, &folder, FitOptions::default()).request;
    let far = [
        Vec2::new(1e30, 10.0),
        Vec2::new(f32::NAN, 10.0),
        Vec2::new(10.0, -1e6),
    ];
    for at in far {
        let mut moved = request.clone();
        let joints = moved.joints.as_mut().unwrap();
        joints.insert(BodyJoint::Hand(Side::Left), at);
        let error = fit(&moved).unwrap_err();
        assert!(
            matches!(
                error,
                FitError::JointOutsidePicture {
                    joint: BodyJoint::Hand(Side::Left),
                    ..
                }
            ),
            "{at}: {error}"
        );
        assert!(error.to_string().contains("far outside"), "{error}");

        let given = FitRequest {
            joints: None,
            correspondences: vec![
                Correspondence::vertex(0, Vec2::new(100.0, 100.0)),
                Correspondence::vertex(1, at),
            ],
            ..request.clone()
        };
        let error = fit(&given).unwrap_err();
        assert!(
            matches!(
                error,
                FitError::CorrespondenceOutsidePicture { index: 1, .. }
            ),
            "{at}: {error}"
        );
    }
}
