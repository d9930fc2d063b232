//! The fitting stages on the mannequin fitted back to its own silhouette, at its own density
//! (18k vertices) and subdivided to 72k, 163k, 290k and 1.16M vertices (each edge split into
//! 2, 3, 4 and 8 parts; the re-solve's target of 200k lies between the middle two): contour
//! loop, silhouette loop, the skin system's factorisation and one re-solve for each energy,
//! the whole fit, a drag of one correspondence (the silhouette fit, a re-solve, the
//! unfolding, skeleton and thickness) and the settling refit where a drag ends. Above 100k
//! vertices, where one factorisation takes most of a second or more, only the default
//! energy's factorisation and re-solve and the silhouette loop are timed.
//!
//! ```text
//! cargo bench --bench fit
//! ```

use bevy::math::{Vec2, Vec3};
use bevy_picture_character::core::{
    Correspondence, FitOptions, FitRequest, FitSession,
    contour::{DEFAULT_SPACING, contour_loop},
    deform::skin::{SkinEnergy, SkinMesh, SkinSystem},
    fit,
    mask::CoverageMask,
    raster::triangle_coverage,
    silhouette::silhouette_loop,
    subdivide::subdivide,
    template::{TemplateModel, TemplateOptions, load_template},
    view::FittingView,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;

/// The mannequin drawn 600 px tall on an 800 × 700 picture.
const VIEW: FittingView = FittingView {
    scale: 600.0 / 1.78,
    origin: Vec2::new(400.0, 650.0),
};

/// The most vertices at which every energy and the whole fit are timed.
const FULL_LIMIT: usize = 100_000;

fn stages_at(c: &mut Criterion, template: &TemplateModel) {
    let mesh = &template.mesh;
    let projected: Vec<Vec3> = mesh.positions.iter().map(|&p| VIEW.project(p)).collect();
    let triangles: Vec<[Vec2; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| projected[v as usize].truncate()))
        .collect();
    let mask: CoverageMask = triangle_coverage(800, 700, &triangles);
    let silhouette = silhouette_loop(mesh, &VIEW).expect("a silhouette");
    let n = silhouette.vertices.len();
    let targets: Vec<Vec2> = silhouette
        .vertices
        .iter()
        .map(|&v| projected[v as usize].truncate())
        .collect();

    let mut group = c.benchmark_group(format!("fit, mannequin, {} vertices", mesh.positions.len()));
    group.sample_size(10);
    group.bench_function("contour loop", |b| {
        b.iter(|| contour_loop(black_box(&mask), DEFAULT_SPACING))
    });
    group.bench_function("silhouette loop", |b| {
        b.iter(|| silhouette_loop(black_box(mesh), &VIEW))
    });
    let skin_mesh = SkinMesh {
        positions: &projected,
        triangles: &mesh.triangles,
        bridges: &mesh.bridges,
    };
    let full = mesh.positions.len() <= FULL_LIMIT;
    let energies = if full {
        SkinEnergy::ALL.to_vec()
    } else {
        vec![SkinEnergy::default()]
    };
    for energy in energies {
        let factor = || SkinSystem::factor(&skin_mesh, energy, &silhouette.vertices);
        group.bench_function(format!("skin, {}: factor", energy.name()), |b| {
            b.iter(factor)
        });
        let system = factor().expect("the skin system factors");
        group.bench_function(format!("skin, {}: one re-solve", energy.name()), |b| {
            b.iter(|| system.solve(black_box(&targets), &[]))
        });
    }
    if full {
        let correspondences: Vec<Correspondence> = (0..24)
            .map(|k| {
                let vertex = silhouette.vertices[k * n / 24];
                Correspondence::vertex(vertex, projected[vertex as usize].truncate())
            })
            .collect();
        let request = FitRequest {
            template: template.clone(),
            mask,
            correspondences,
            joints: None,
            pose: Default::default(),
            parts: Vec::new(),
            view: Some(VIEW),
            options: FitOptions::default(),
        };
        group.bench_function("whole fit", |b| b.iter(|| fit(black_box(&request))));
        // A drag: one correspondence moved 6 px along the contour and back, in turns.
        let mut session = FitSession::start(&request).expect("the fit");
        let (at, contour) = (
            session.fitted().pinned[0].1,
            session.fitted().contour.clone(),
        );
        let places = [contour.point_at(contour.arc_position(at) + 6.0), at];
        let mut turn = 0;
        group.bench_function("drag one correspondence", |b| {
            b.iter(|| {
                turn += 1;
                session
                    .drag(0, places[turn % 2])
                    .map(|_| ())
                    .expect("a drag that crosses no other correspondence")
            })
        });
        // Where a drag ends: the skin fitted afresh, its holds chosen anew, for where the
        // correspondences now are.
        group.bench_function("settle", |b| {
            b.iter(|| session.settle().map(|_| ()).expect("the settled fit"))
        });
    }
    group.finish();
}

fn stages(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/templates/mannequin.glb");
    let template = load_template(&path, &TemplateOptions::default()).expect("the mannequin");
    for parts in [1, 2, 3, 4, 8] {
        stages_at(c, &subdivide(&template, parts));
    }
}

criterion_group!(benches, stages);
criterion_main!(benches);
