//! Motion throughput: a BVH file read (frames per millisecond), then mapped and retargeted
//! onto the mannequin. The file is CMU's 01_01 (2752 frames, 31 joints) from the real test
//! data where `PICCHAR_TESTDATA` is set, else the project's walk.
//!
//! ```text
//! PICCHAR_TESTDATA=../shared/testdata cargo bench --bench motion
//! ```

use bevy_picture_character::{
    core::template::{TemplateOptions, load_template},
    motion::{
        bvh::{Motion, MotionOptions},
        mapping::map_joints,
        retarget::retarget,
    },
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::{Path, PathBuf};

fn motion_file() -> PathBuf {
    match std::env::var_os("PICCHAR_TESTDATA").filter(|v| !v.is_empty()) {
        Some(data) => Path::new(&data).join("bvh/cmu/01_01.bvh"),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/motions/walk.bvh"),
    }
}

fn throughput(c: &mut Criterion) {
    let path = motion_file();
    let bytes = std::fs::read(&path).expect("the BVH file");
    let motion = Motion::parse(&bytes, &MotionOptions::default()).expect("a motion");
    let template_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/templates/mannequin.glb");
    let template = load_template(&template_path, &TemplateOptions::default()).expect("mannequin");
    let skeleton = template.skeleton.as_ref().expect("a skeleton");

    let name = path.file_name().unwrap().to_string_lossy().to_string();
    let mut group = c.benchmark_group(format!("motion, {name}"));
    group.sample_size(10);
    // Elements are frames: criterion reports frames per second.
    group.throughput(Throughput::Elements(motion.frame_count() as u64));
    group.bench_function("read", |b| {
        b.iter(|| Motion::parse(black_box(&bytes), &MotionOptions::default()))
    });
    group.bench_function("map and retarget onto the mannequin", |b| {
        b.iter(|| {
            let map = map_joints(
                &motion.skeleton(),
                skeleton,
                template.skin.as_ref(),
                &Default::default(),
            )
            .expect("a map");
            retarget(black_box(&motion), skeleton, &map)
        })
    });
    group.finish();
}

criterion_group!(benches, throughput);
criterion_main!(benches);
