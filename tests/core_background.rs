//! The character's coverage estimated from the picture alone, against the masks drawn by
//! hand for real photographed drawings (AnimatedDrawings) and the project's own drawings on
//! paper, and against the alpha of cut-out characters laid on white.

use crate::common::{asset_dir, output_dir, png_files, testdata};
use bevy_picture_character::{
    core::{
        background::estimate_mask,
        mask::{CoverageMask, THRESHOLD},
    },
    defaults::paths,
};
use image::{GrayImage, Luma, Rgba, RgbaImage};
use std::path::Path;

fn iou(a: &CoverageMask, b: &CoverageMask) -> f64 {
    let (mut both, mut either) = (0usize, 0usize);
    for y in 0..a.height as i64 {
        for x in 0..a.width as i64 {
            let (p, q) = (a.get(x, y) >= THRESHOLD, b.get(x, y) >= THRESHOLD);
            both += usize::from(p && q);
            either += usize::from(p || q);
        }
    }
    both as f64 / either.max(1) as f64
}

fn save(mask: &CoverageMask, name: &str) {
    GrayImage::from_fn(mask.width, mask.height, |x, y| {
        Luma([(mask.get(x as i64, y as i64) * 255.0) as u8])
    })
    .save(output_dir().join(name))
    .unwrap();
}

/// The estimated coverage of `folder/texture.png` and its IoU with `folder/mask.png`.
fn against_drawn_mask(folder: &Path, name: &str) -> f64 {
    let picture = image::open(folder.join("texture.png")).unwrap().to_rgba8();
    let truth = CoverageMask::from_gray(&image::open(folder.join("mask.png")).unwrap().to_luma8());
    let estimated = estimate_mask(&picture);
    save(&estimated, &format!("estimated_mask_{name}.png"));
    let score = iou(&estimated, &truth);
    eprintln!("{name}: estimated mask IoU {score:.4} with the drawn mask");
    score
}

/// The least IoU with the drawn mask of the project's clean drawings, whose masks are exact.
const PROJECT_IOU: f64 = 0.95;

/// The least IoU with the drawn mask of each photograph of a child's drawing. Their masks
/// were drawn about 2 px outside the stroke, which costs most on thin limbs: grown by 2 px,
/// the estimates reach 0.991, 0.969, 0.930 and 0.988 (but the project's exact masks fall to
/// 0.91–0.93). char4 is faint pencil, which shading at the picture's corner joins.
const PHOTO_IOU: [(&str, f64); 4] = [
    ("char1", 0.95),
    ("char2", 0.85),
    ("char4", 0.80),
    ("char6", 0.95),
];

#[test]
fn the_estimated_mask_of_a_drawing_on_paper_is_its_drawn_mask() {
    let mut scores: Vec<(String, f64, f64)> = paths::CHARACTERS
        .iter()
        .enumerate()
        .map(|(i, folder)| {
            let score = against_drawn_mask(&asset_dir().join(folder), &format!("project_{i}"));
            (folder.to_string(), score, PROJECT_IOU)
        })
        .collect();
    if let Some(data) = testdata("the_estimated_mask_of_a_drawing_on_paper_is_its_drawn_mask") {
        for (name, least) in PHOTO_IOU {
            let folder = data.join("characters/animated-drawings").join(name);
            scores.push((name.into(), against_drawn_mask(&folder, name), least));
        }
    }
    for (name, score, least) in scores {
        assert!(score > least, "{name}: IoU {score}");
    }
}

#[test]
fn the_estimated_mask_of_a_cut_out_on_white_is_its_alpha() {
    let Some(data) = testdata("the_estimated_mask_of_a_cut_out_on_white_is_its_alpha") else {
        return;
    };
    let folder = data.join("characters/kenney-toon");
    let mut scores = Vec::new();
    for file in png_files(&folder) {
        let cutout = image::open(&file).unwrap().to_rgba8();
        let on_white = RgbaImage::from_fn(cutout.width(), cutout.height(), |x, y| {
            let [r, g, b, a] = cutout.get_pixel(x, y).0.map(f32::from);
            let over = |c: f32| (c * a / 255.0 + 255.0 * (1.0 - a / 255.0)).round() as u8;
            Rgba([over(r), over(g), over(b), 255])
        });
        let name = file.file_stem().unwrap().to_string_lossy().to_string();
        let estimated = estimate_mask(&on_white);
        save(&estimated, &format!("estimated_mask_{name}.png"));
        let score = iou(&estimated, &CoverageMask::from_alpha(&cutout));
        eprintln!("{name}: estimated mask IoU {score:.4} with its alpha");
        scores.push((name, score));
    }
    // At 96 × 128 pixels the ring of pixels round the character is some 3% of its area, and
    // an anti-aliased edge counts wherever it stands out from the white.
    for (name, score) in scores {
        assert!(score > 0.92, "{name}: IoU {score}");
    }
}
