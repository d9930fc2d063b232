//! What a picture costs beside the fit (issue 27): the texture made from AnimatedDrawings'
//! drawings as the tool fits them (at most 20 ms each: the crop, its stroke, the
//! well-seen coordinates, the back of the head, the padding), the completion of the picture
//! behind a character 1000 px tall (char1's drawing and mask scaled up: a backdrop's), and
//! the tool from process start to an animated `.glb` written (at most 300 ms for char1 with
//! one motion). Needs `PICCHAR_TESTDATA`.
//!
//! ```text
//! PICCHAR_TESTDATA=../shared/testdata cargo bench --bench picture
//! ```

use bevy_picture_character::core::{
    FitRequest,
    annotation::Annotation,
    fit,
    inpaint::{Hole, complete},
    mask::CoverageMask,
    template::{TemplateOptions, load_template},
    texture::TextureCrop,
};
use criterion::{Criterion, criterion_group, criterion_main};
use image::imageops::{FilterType, resize};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;

/// How far round the character the backdrop's hole reaches (pixels), as the job's.
const HOLE_MARGIN: u32 = 2;

fn drawing(name: &str) -> Option<PathBuf> {
    let data = std::env::var_os("PICCHAR_TESTDATA")?;
    Some(
        PathBuf::from(data)
            .join("characters/animated-drawings")
            .join(name),
    )
}

fn picture(c: &mut Criterion) {
    let Some(char1) = drawing("char1") else {
        eprintln!("PICCHAR_TESTDATA unset: nothing to time");
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mannequin = root.join("assets/templates/mannequin.glb");
    let template = load_template(&mannequin, &TemplateOptions::default()).expect("the mannequin");
    let mut group = c.benchmark_group("picture");
    group.sample_size(10);
    for name in ["char1", "char2", "char4"] {
        let folder = drawing(name).expect("PICCHAR_TESTDATA is set");
        let texture = image::open(folder.join("texture.png"))
            .expect("texture.png")
            .to_rgba8();
        let mask_image = image::open(folder.join("mask.png"))
            .expect("mask.png")
            .to_luma8();
        let mask = CoverageMask::from_gray(&mask_image);
        let joints = Annotation::load(&folder.join("char_cfg.yaml"))
            .and_then(|a| a.body_points())
            .expect("the annotation");
        let fitted = fit(&FitRequest {
            template: template.clone(),
            mask: mask.clone(),
            correspondences: Vec::new(),
            joints: Some(joints),
            pose: Default::default(),
            parts: Vec::new(),
            view: None,
            options: Default::default(),
        })
        .expect("the fit");
        group.bench_function(format!("texture, {name}"), |b| {
            b.iter(|| TextureCrop::new(black_box(&texture), &mask, None).texture(&fitted))
        });
    }

    let scaled = |image: &image::RgbaImage| {
        let height = 1000;
        resize(
            image,
            image.width() * height / image.height(),
            height,
            FilterType::Triangle,
        )
    };
    let picture = scaled(
        &image::open(char1.join("texture.png"))
            .expect("texture")
            .to_rgba8(),
    );
    let mask = image::open(char1.join("mask.png"))
        .expect("mask")
        .to_luma8();
    let mask = CoverageMask::from_gray(&image::imageops::resize(
        &mask,
        picture.width(),
        picture.height(),
        FilterType::Triangle,
    ));
    let hole = Hole::around(&mask, HOLE_MARGIN);
    group.bench_function("backdrop, char1 1000 px tall", |b| {
        b.iter(|| complete(black_box(&picture), &hole).expect("the completion"))
    });

    let out = std::env::temp_dir().join("picture-bench-char1.glb");
    group.bench_function("tool, char1 with one motion to .glb", |b| {
        b.iter(|| {
            let status = Command::new(env!("CARGO_BIN_EXE_picture-character"))
                .arg("fit")
                .arg("--picture")
                .arg(char1.join("texture.png"))
                .arg("--mask")
                .arg(char1.join("mask.png"))
                .arg("--joints")
                .arg(char1.join("char_cfg.yaml"))
                .arg("--template")
                .arg(&mannequin)
                .arg("--motion")
                .arg(root.join("assets/motions/walk.bvh"))
                .arg("--out")
                .arg(&out)
                .arg("--force")
                .stdout(std::process::Stdio::null())
                .status()
                .expect("the tool runs");
            assert!(status.success(), "the tool failed: {status}");
        })
    });
    group.finish();
}

criterion_group!(benches, picture);
criterion_main!(benches);
