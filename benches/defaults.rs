//! How long the default assets take to make: the mannequin's polygonisation and skinning,
//! its GLB encoding, and the pictures and motions.
//!
//! ```text
//! cargo bench --bench defaults
//! ```

use bevy_picture_character::{defaults, export::glb::write_glb};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn mannequin(c: &mut Criterion) {
    let mut group = c.benchmark_group("defaults");
    group.sample_size(10);
    group.bench_function("mannequin (polygonise, relax, skin)", |b| {
        b.iter(|| black_box(defaults::mannequin::mannequin()))
    });
    let model = defaults::mannequin::mannequin();
    group.bench_function("mannequin GLB encoding", |b| {
        b.iter(|| write_glb(black_box(&model)))
    });
    group.bench_function("every default asset", |b| {
        b.iter(|| black_box(defaults::generate()))
    });
    group.finish();
}

criterion_group!(benches, mannequin);
criterion_main!(benches);
