//! The 2D skeleton found in an outline (issue 22: at most 20 ms for a mask 1000 px tall),
//! and the whole automatic fit of a drawing: the skeleton found, the template posed to it
//! and fitted (at most 250 ms for char1). The masks are the project's arms-out character
//! scaled to 1000 px tall, and, with `PICCHAR_TESTDATA`, AnimatedDrawings' char1.
//!
//! ```text
//! cargo bench --bench stick_figure
//! ```

use bevy_picture_character::core::{
    FitRequest, fit,
    mask::CoverageMask,
    stick_figure::{LimbProportions, StickFigure},
    template::{TemplateOptions, load_template},
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::{Path, PathBuf};

fn mask_of(folder: &Path, height: Option<u32>) -> CoverageMask {
    let mask = image::open(folder.join("mask.png"))
        .expect("mask.png")
        .to_luma8();
    let mask = match height {
        Some(height) => image::imageops::resize(
            &mask,
            mask.width() * height / mask.height(),
            height,
            image::imageops::FilterType::Triangle,
        ),
        None => mask,
    };
    CoverageMask::from_gray(&mask)
}

fn stick_figure(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut group = c.benchmark_group("stick figure");
    let arms_out = mask_of(&root.join("assets/pictures/arms_out"), Some(1000));
    group.bench_function("arms out, 1000 px tall", |b| {
        b.iter(|| StickFigure::find(black_box(&arms_out), LimbProportions::default()))
    });
    let Some(char1) = std::env::var_os("PICCHAR_TESTDATA")
        .map(|data| PathBuf::from(data).join("characters/animated-drawings/char1"))
    else {
        eprintln!("PICCHAR_TESTDATA unset: char1 left out");
        return;
    };
    let mask = mask_of(&char1, None);
    group.bench_function("char1", |b| {
        b.iter(|| StickFigure::find(black_box(&mask), LimbProportions::default()))
    });
    let template = load_template(
        &root.join("assets/templates/mannequin.glb"),
        &TemplateOptions::default(),
    )
    .expect("the mannequin");
    group.sample_size(10);
    group.bench_function("char1, the whole automatic fit", |b| {
        b.iter(|| {
            let found = StickFigure::find(&mask, LimbProportions::default()).expect("a skeleton");
            fit(&FitRequest {
                template: template.clone(),
                mask: mask.clone(),
                correspondences: Vec::new(),
                joints: Some(found.body_points()),
                pose: Default::default(),
                parts: Vec::new(),
                view: None,
                options: Default::default(),
            })
            .expect("a fit")
        })
    });
    group.finish();
}

criterion_group!(benches, stick_figure);
criterion_main!(benches);
