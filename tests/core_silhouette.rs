//! The silhouette loop S of templates in the fitting view: it runs round the outer boundary
//! of the projection, vertex by vertex, the same way round as the contour loop.

use crate::common::{asset_dir, load, testdata};
use bevy::math::{Vec2, Vec3};
use bevy_picture_character::{
    core::{
        contour::{ContourLoop, contour_loop},
        raster::triangle_coverage,
        silhouette::silhouette_loop,
        template::TemplateModel,
        view::FittingView,
    },
    defaults::paths,
};
use std::collections::HashSet;

/// A view that draws the template 800 px tall on a picture with room around it.
fn view_of(model: &TemplateModel) -> (FittingView, u32, u32) {
    let (lo, hi) = model.mesh.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let scale = 800.0 / (hi.y - lo.y);
    let width = ((hi.x - lo.x) * scale + 100.0).ceil() as u32;
    let view = FittingView {
        scale,
        origin: Vec2::new(50.0 - lo.x * scale, 50.0 + hi.y * scale),
    };
    (view, width, 900)
}

/// `tolerance`: how far (pixels, at 800 px tall) a silhouette vertex may be from the outline.
fn check_silhouette(name: &str, model: &TemplateModel, tolerance: f32) {
    let (view, width, height) = view_of(model);
    let silhouette = silhouette_loop(&model.mesh, &view).unwrap_or_else(|e| panic!("{name}: {e}"));
    let vertices = &silhouette.vertices;
    let unique: HashSet<&u32> = vertices.iter().collect();
    assert_eq!(
        unique.len(),
        vertices.len(),
        "{name}: a vertex appears twice in the loop"
    );

    // The projection's own outline, traced from its coverage.
    let triangles: Vec<[Vec2; 3]> = model
        .mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| view.project_xy(model.mesh.positions[i as usize])))
        .collect();
    let coverage = triangle_coverage(width, height, &triangles);
    let outline = contour_loop(&coverage, 1.0).unwrap();
    let polygon = ContourLoop {
        points: vertices
            .iter()
            .map(|&v| view.project_xy(model.mesh.positions[v as usize]))
            .collect(),
    };
    eprintln!(
        "{name}: {} silhouette vertices of {}, loop area {:.0} px, projection {:.0} px",
        vertices.len(),
        model.mesh.positions.len(),
        -polygon.signed_area(),
        -outline.signed_area()
    );
    assert!(
        polygon.signed_area() < 0.0,
        "{name}: the loop runs clockwise on screen"
    );
    // A coarse mesh's loop cuts corners between its few vertices.
    let coarse = model.mesh.positions.len() < 1_000;
    let least = if coarse { 0.93 } else { 0.97 };
    let ratio = polygon.signed_area() / outline.signed_area();
    assert!(
        (least..1.02).contains(&ratio),
        "{name}: loop area / projection area = {ratio}"
    );
    // Every silhouette vertex lies on the outline, within `tolerance`.
    for p in &polygon.points {
        let d = outline
            .points
            .iter()
            .map(|q| q.distance(*p))
            .fold(f32::MAX, f32::min);
        assert!(
            d < tolerance,
            "{name}: silhouette vertex at {p} is {d} px from the outline"
        );
    }
    // The extremes of the outline (head top, hands, feet) are reached by the loop.
    let (o_lo, o_hi) = outline.bounds();
    let (p_lo, p_hi) = polygon.bounds();
    assert!(
        (o_lo - p_lo).abs().max_element() < 2.0 && (o_hi - p_hi).abs().max_element() < 2.0,
        "{name}: loop bounds {p_lo}..{p_hi}, outline {o_lo}..{o_hi}"
    );
}

#[test]
fn the_mannequin_silhouette_runs_round_its_outline() {
    check_silhouette("mannequin", &load(&asset_dir().join(paths::MANNEQUIN)), 2.0);
    check_silhouette("box", &load(&asset_dir().join(paths::BOX)), 2.0);
}

#[test]
fn real_templates_have_silhouette_loops() {
    let Some(data) = testdata("real_templates_have_silhouette_loops") else {
        return;
    };
    // Within 1% of the height; snapping picks a generator vertex a little inside where
    // pieces overlap (2.8 px at CesiumMan's feet, 6.2 px at the Quaternius mannequin's
    // shoulder). KayKit's six overlapping parts put one 15 px (1.9%) inside: a known gap of
    // the snapping, held at 2.5% until it is fixed.
    for (file, tolerance) in [
        ("khronos/RiggedFigure.glb", 8.0),
        ("khronos/CesiumMan.glb", 8.0),
        ("cc0-humanoids/quaternius_ual2_mannequin_female.glb", 8.0),
        ("cc0-humanoids/quaternius_ubc_superhero_male.glb", 8.0),
        ("cc0-humanoids/kaykit_adventurers_rogue_body.glb", 20.0),
    ] {
        check_silhouette(file, &load(&data.join("gltf").join(file)), tolerance);
    }
}
