//! Picture completion on pictures whose background is known: the project's room scene with
//! its character taken out (the truth is the scene drawn without the character), and the
//! real drawings' photographs with a hole the shape of another drawing's character cut where
//! there is only paper. Behind the scene's character the exemplar fill must come closer to
//! the truth than the membrane (diffusion) fill; on blank paper, where the smooth fill is the
//! best pixel-by-pixel guess, it must come within the paper grain's bound while keeping the
//! grain; and nowhere may it be a smear of one colour.

use crate::common::{asset_dir, output_dir, testdata};
use bevy_picture_character::{
    core::{
        inpaint::{Hole, complete, diffusion_fill},
        mask::CoverageMask,
    },
    defaults::{paths, room_background},
};
use image::{RgbaImage, imageops};

/// How far past the character's coverage the hole reaches (its outline strokes and halo).
const MARGIN: u32 = 2;

/// What a fill is measured by, inside the hole.
struct Figures {
    /// Mean absolute error against the truth (0–255, over the colour channels).
    error: f64,
    /// The luminance's standard deviation: a smear of one colour has almost none.
    spread: f64,
    /// The mean luminance step between horizontally adjacent pixels: grain and edges.
    detail: f64,
}

fn figures(filled: &RgbaImage, truth: &RgbaImage, hole: &Hole) -> Figures {
    let luma =
        |p: &image::Rgba<u8>| 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64;
    let (mut error, mut sum, mut squares, mut n) = (0.0, 0.0, 0.0, 0.0);
    let (mut detail, mut steps) = (0.0, 0.0);
    for (x, y, p) in filled.enumerate_pixels() {
        if !hole.contains(x, y) {
            continue;
        }
        let q = truth.get_pixel(x, y);
        error += (0..3)
            .map(|c| (p[c] as f64 - q[c] as f64).abs())
            .sum::<f64>()
            / 3.0;
        sum += luma(p);
        squares += luma(p) * luma(p);
        n += 1.0;
        if hole.contains(x + 1, y) {
            detail += (luma(p) - luma(filled.get_pixel(x + 1, y))).abs();
            steps += 1.0;
        }
    }
    let mean = sum / n;
    Figures {
        error: error / n,
        spread: (squares / n - mean * mean).max(0.0).sqrt(),
        detail: detail / steps,
    }
}

/// Fills `hole` in `picture` both ways, saves both, reports them and returns the exemplar
/// and membrane fills' figures. The exemplar fill must keep at least half the truth's spread:
/// it is not a smear of one colour.
fn compare(label: &str, picture: &RgbaImage, truth: &RgbaImage, hole: &Hole) -> (f64, f64) {
    let started = std::time::Instant::now();
    let exemplar = complete(picture, hole).unwrap();
    let took = started.elapsed();
    let membrane = diffusion_fill(picture, hole).unwrap();
    exemplar
        .save(output_dir().join(format!("inpaint_{label}_exemplar.png")))
        .unwrap();
    membrane
        .save(output_dir().join(format!("inpaint_{label}_membrane.png")))
        .unwrap();
    let [e, m, t] = [&exemplar, &membrane, truth].map(|filled| figures(filled, truth, hole));
    eprintln!(
        "{label}: hole {} px; mean error exemplar {:.2}, membrane {:.2}; spread exemplar {:.1}, membrane {:.1}, truth {:.1}; detail exemplar {:.2}, membrane {:.2}, truth {:.2}; exemplar fill {took:.2?} (test profile)",
        hole.area(),
        e.error,
        m.error,
        e.spread,
        m.spread,
        t.spread,
        e.detail,
        m.detail,
        t.detail
    );
    assert!(
        e.spread > 0.5 * t.spread,
        "{label}: the fill is a smear (spread {:.1} against the truth's {:.1})",
        e.spread,
        t.spread
    );
    (e.error, m.error)
}

#[test]
fn the_room_scene_is_completed_behind_its_character() {
    let dir = asset_dir().join(paths::ROOM_SCENE);
    let picture = picture_file(&dir.join("picture.png")).to_rgba8();
    let mask = CoverageMask::from_gray(&picture_file(&dir.join("character_mask.png")).to_luma8());
    let hole = Hole::around(&mask, MARGIN);
    let (exemplar, membrane) = compare("room_scene", &picture, &room_background(), &hole);
    // The wall's stripes, the skirting board and the floor's planks go on behind it.
    assert!(
        exemplar < membrane,
        "the exemplar fill ({exemplar:.2}) should beat the membrane fill ({membrane:.2})"
    );
}

#[test]
fn real_photographs_are_completed_under_a_character_shaped_hole() {
    let Some(data) = testdata("inpaint on photographs") else {
        return;
    };
    let drawings = data.join("characters/animated-drawings");
    // Each photograph gets the hole of the next drawing's character, as large as fits on its
    // blank paper (a third of its height, or half its width, down to a sixth of its height):
    // the truth under it is then paper, not strokes nobody could guess.
    let names = ["char1", "char2", "char4", "char6"];
    let mut tested = 0;
    for (k, name) in names.iter().enumerate() {
        let picture = picture_file(&drawings.join(name).join("texture.png")).to_rgba8();
        let own = CoverageMask::from_gray(
            &picture_file(&drawings.join(name).join("mask.png")).to_luma8(),
        );
        let drawn = Hole::around(&own, 2 * MARGIN);
        let other =
            picture_file(&drawings.join(names[(k + 1) % names.len()]).join("mask.png")).to_luma8();
        let (w, h) = picture.dimensions();
        let placed = [3.0, 4.0, 5.0, 6.0].into_iter().find_map(|part| {
            let scale = (h as f32 / part / other.height() as f32)
                .min(w as f32 / 2.0 / other.width() as f32);
            let shape = imageops::resize(
                &other,
                ((other.width() as f32 * scale) as u32).max(1),
                ((other.height() as f32 * scale) as u32).max(1),
                imageops::FilterType::Triangle,
            );
            let (sw, sh) = shape.dimensions();
            let clear = |ox: u32, oy: u32| {
                shape
                    .enumerate_pixels()
                    .all(|(x, y, p)| p[0] == 0 || !drawn.contains(ox + x, oy + y))
            };
            let step = 4;
            let (ox, oy) = (0..=(w - sw) / step)
                .flat_map(|i| (0..=(h - sh) / step).map(move |j| (i * step, j * step)))
                .find(|&(ox, oy)| clear(ox, oy))?;
            let mut placed = image::GrayImage::new(w, h);
            imageops::overlay(&mut placed, &shape, ox as i64, oy as i64);
            Some(placed)
        });
        let Some(placed) = placed else {
            eprintln!("{name}: no blank paper big enough for a hole");
            continue;
        };
        let hole = Hole::around(&CoverageMask::from_gray(&placed), MARGIN);
        let (exemplar, membrane) = compare(name, &picture, &picture, &hole);
        // Blank paper is lighting and grain: the membrane's smooth mean is the best guess
        // pixel by pixel, and a fill that keeps the grain pays for it twice over (its grain
        // and the truth's are independent, so their errors add: up to √2 times the smooth
        // fill's). The exemplar fill must come within that, keeping the grain.
        assert!(
            exemplar < std::f64::consts::SQRT_2 * membrane,
            "{name}: exemplar error {exemplar:.2} against the membrane's {membrane:.2}"
        );
        tested += 1;
    }
    assert!(tested >= 2, "only {tested} photographs had room for a hole");
}

fn picture_file(path: &std::path::Path) -> image::DynamicImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
