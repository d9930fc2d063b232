//! Properties of the whole fit (proptest): any valid set of correspondences — at least three,
//! on distinct silhouette vertices, in the same cyclic order on both loops — gives a fit
//! without a panic and without a NaN, with each of the skin energies and spacings.

use crate::common::{asset_dir, load};
use bevy::math::Vec2;
use bevy_picture_character::{
    core::{
        Correspondence, FitOptions, FitRequest,
        contour::{DEFAULT_SPACING, contour_loop},
        deform::{silhouette::SilhouetteSpacing, skin::SkinEnergy},
        fit,
        mask::CoverageMask,
        silhouette::silhouette_loop,
        view::FittingView,
    },
    defaults::paths,
};
use proptest::{prelude::*, test_runner::TestRunner};

#[test]
fn random_valid_correspondences_never_panic_or_give_nan() {
    let template = load(&asset_dir().join(paths::MANNEQUIN));
    let picture = asset_dir().join(paths::CHARACTERS[0]).join("mask.png");
    let mask = CoverageMask::from_gray(&image::open(&picture).expect("mask.png").to_luma8());
    let contour = contour_loop(&mask, DEFAULT_SPACING).expect("a contour");
    let view = FittingView::over_contour(contour.bounds(), template.mesh.bounds());
    let silhouette = silhouette_loop(&template.mesh, &view).expect("a silhouette");
    let n = silhouette.vertices.len();

    let strategy = (
        proptest::collection::btree_set(0..n, 3..12),
        proptest::collection::btree_set(0u32..10_000, 12),
        0.0f32..1.0,
        proptest::sample::select(SkinEnergy::ALL.to_vec()),
        proptest::sample::select(vec![
            SilhouetteSpacing::EqualArc,
            SilhouetteSpacing::AsTemplate,
        ]),
    );
    let mut runner = TestRunner::new(ProptestConfig {
        cases: 12,
        ..ProptestConfig::default()
    });
    runner
        .run(&strategy, |(positions, arcs, start, energy, spacing)| {
            // The k-th silhouette position goes to the k-th contour place, both in loop order.
            let perimeter = contour.perimeter();
            let correspondences: Vec<Correspondence> = positions
                .iter()
                .zip(&arcs)
                .map(|(&i, &arc)| {
                    let s = (start + arc as f32 / 10_000.0).fract() * perimeter;
                    Correspondence::vertex(silhouette.vertices[i], contour.point_at(s))
                })
                .collect();
            let request = FitRequest {
                template: template.clone(),
                mask: mask.clone(),
                correspondences,
                joints: None,
                pose: Default::default(),
                parts: Vec::new(),
                view: Some(view),
                options: FitOptions {
                    energy,
                    spacing,
                    ..FitOptions::default()
                },
            };
            let fitted = fit(&request).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let finite = |p: &bevy::math::Vec3| p.is_finite();
            prop_assert!(fitted.model.mesh.positions.iter().all(finite));
            let skeleton = fitted.model.skeleton.as_ref().expect("a skeleton");
            prop_assert!(skeleton.rest_positions().iter().all(finite));
            prop_assert!(
                fitted
                    .silhouette_targets
                    .iter()
                    .all(|p: &Vec2| p.is_finite())
            );
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
}
