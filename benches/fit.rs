//! The fitting stages on the mannequin, fitted back to its own silhouette: contour loop,
//! silhouette loop, skin factorisation and one re-solve (the cost of a drag), and the whole
//! fit.
//!
//! ```text
//! cargo bench --bench fit
//! ```

use bevy::math::Vec2;
use bevy_picture_character::core::{
    Correspondence, FitRequest,
    contour::{DEFAULT_SPACING, contour_loop},
    fit,
    fit::skin::SkinSystem,
    raster::triangle_coverage,
    silhouette::silhouette_loop,
    template::{TemplateOptions, load_template},
    view::FittingView,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;

fn stages(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/templates/mannequin.glb");
    let template = load_template(&path, &TemplateOptions::default()).expect("the mannequin");
    let mesh = &template.mesh;
    let view = FittingView {
        scale: 600.0 / 1.78,
        origin: Vec2::new(400.0, 650.0),
    };
    let projected: Vec<Vec2> = mesh.positions.iter().map(|&p| view.project_xy(p)).collect();
    let triangles: Vec<[Vec2; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| projected[v as usize]))
        .collect();
    let mask = triangle_coverage(800, 700, &triangles);
    let silhouette = silhouette_loop(mesh, &view).expect("a silhouette");
    let n = silhouette.vertices.len();
    let correspondences: Vec<Correspondence> = (0..24)
        .map(|k| {
            let vertex = silhouette.vertices[k * n / 24];
            Correspondence::vertex(vertex, projected[vertex as usize])
        })
        .collect();
    let targets: Vec<Vec2> = silhouette
        .vertices
        .iter()
        .map(|&v| projected[v as usize])
        .collect();

    let mut group = c.benchmark_group(format!(
        "fit, mannequin ({} vertices)",
        mesh.positions.len()
    ));
    group.sample_size(10);
    group.bench_function("contour loop", |b| {
        b.iter(|| contour_loop(black_box(&mask), DEFAULT_SPACING))
    });
    group.bench_function("silhouette loop", |b| {
        b.iter(|| silhouette_loop(black_box(mesh), &view))
    });
    group.bench_function("skin: factor", |b| {
        b.iter(|| {
            SkinSystem::factor(
                &projected,
                &mesh.triangles,
                &mesh.bridges,
                &silhouette.vertices,
                &[],
            )
        })
    });
    let system = SkinSystem::factor(
        &projected,
        &mesh.triangles,
        &mesh.bridges,
        &silhouette.vertices,
        &[],
    )
    .expect("the skin system factors");
    group.bench_function("skin: one re-solve", |b| {
        b.iter(|| system.solve(black_box(&targets), &[]))
    });
    let request = FitRequest {
        template: template.clone(),
        mask: mask.clone(),
        correspondences,
        joints: None,
        view: Some(view),
    };
    group.bench_function("whole fit", |b| b.iter(|| fit(black_box(&request))));
    group.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
