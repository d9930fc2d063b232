//! The contour loop C from masks: synthetic shapes whose outline is known exactly, and the
//! real pictures.

use crate::common::{asset_dir, testdata};
use bevy::math::Vec2;
use bevy_picture_character::{
    core::{
        contour::{ContourError, ContourLoop, contour_loop, part_contours},
        mask::CoverageMask,
    },
    defaults::paths,
};
use image::{GrayImage, Luma};

/// An anti-aliased mask: coverage of each pixel by the shape (`inside` tested on a 8×8
/// sub-pixel grid).
fn mask_of(width: u32, height: u32, inside: impl Fn(Vec2) -> bool) -> CoverageMask {
    let mask = GrayImage::from_fn(width, height, |x, y| {
        let mut hits = 0;
        for sy in 0..8 {
            for sx in 0..8 {
                let p = Vec2::new(
                    x as f32 + (sx as f32 + 0.5) / 8.0,
                    y as f32 + (sy as f32 + 0.5) / 8.0,
                );
                hits += inside(p) as u32;
            }
        }
        Luma([(hits * 255 / 64) as u8])
    });
    CoverageMask::from_gray(&mask)
}

fn centroid(c: &ContourLoop) -> Vec2 {
    c.points.iter().copied().sum::<Vec2>() / c.points.len() as f32
}

#[test]
fn a_disc_gives_a_counter_clockwise_circle_to_a_fraction_of_a_pixel() {
    let centre = Vec2::new(40.3, 35.7);
    let radius = 20.0;
    let mask = mask_of(80, 72, |p| p.distance(centre) < radius);
    let contour = contour_loop(&mask, 2.0).unwrap();
    assert!(
        contour.signed_area() < 0.0,
        "counter-clockwise on screen has negative area here"
    );
    let area = -contour.signed_area();
    let expected = std::f32::consts::PI * radius * radius;
    assert!(
        (area - expected).abs() / expected < 0.01,
        "area {area} vs {expected}"
    );
    for p in &contour.points {
        let error = (p.distance(centre) - radius).abs();
        assert!(error < 0.15, "{p} is {error} px off the circle");
    }
    assert!(centroid(&contour).distance(centre) < 0.05);
    // Evenly spaced.
    let n = contour.points.len();
    for i in 0..n {
        let gap = contour.points[i].distance(contour.points[(i + 1) % n]);
        assert!((gap - 2.0).abs() < 0.1, "gap {gap}");
    }
}

#[test]
fn holes_are_ignored_and_the_largest_region_wins() {
    let centre = Vec2::new(50.0, 50.0);
    let ring = |p: Vec2| (15.0..30.0).contains(&p.distance(centre));
    let dot = |p: Vec2| p.distance(Vec2::new(90.0, 90.0)) < 6.0;
    let mask = mask_of(110, 110, |p| ring(p) || dot(p));
    let contour = contour_loop(&mask, 1.5).unwrap();
    let area = -contour.signed_area();
    let outer = std::f32::consts::PI * 30.0 * 30.0;
    assert!(
        (area - outer).abs() / outer < 0.01,
        "the hole was not filled: {area}"
    );
    let parts = part_contours(&mask, 1.5, 50).unwrap();
    assert_eq!(parts.len(), 2, "the ring and the dot are separate parts");
    assert!(centroid(&parts[1]).distance(Vec2::new(90.0, 90.0)) < 0.1);
}

#[test]
fn empty_and_full_masks_are_errors_that_say_so() {
    let empty = mask_of(20, 20, |_| false);
    assert_eq!(contour_loop(&empty, 2.0), Err(ContourError::Empty));
    let full = mask_of(20, 20, |_| true);
    assert_eq!(contour_loop(&full, 2.0), Err(ContourError::Full));
    assert!(ContourError::Full.to_string().contains("whole picture"));
}

/// The outline encloses the character's pixels and keeps to the picture.
fn assert_outlines(name: &str, mask: &CoverageMask, contour: &ContourLoop) {
    let covered = (0..mask.height as i64)
        .flat_map(|y| (0..mask.width as i64).map(move |x| (x, y)))
        .filter(|&(x, y)| mask.get(x, y) >= 0.5)
        .count() as f32;
    let area = -contour.signed_area();
    eprintln!(
        "{name}: {} points, area {area:.0} px, {covered} covered px",
        contour.points.len()
    );
    assert!(
        area > 0.9 * covered && area < 1.25 * covered,
        "{name}: area {area} vs {covered}"
    );
    let (lo, hi) = contour.bounds();
    assert!(lo.x >= -0.5 && lo.y >= -0.5, "{name}: {lo}");
    assert!(
        hi.x <= mask.width as f32 + 0.5 && hi.y <= mask.height as f32 + 0.5,
        "{name}: {hi}"
    );
}

#[test]
fn the_generated_pictures_give_their_characters_outlines() {
    for dir in paths::CHARACTERS {
        let cutout = image::open(asset_dir().join(dir).join("cutout.png"))
            .unwrap()
            .to_rgba8();
        let from_alpha = CoverageMask::from_alpha(&cutout);
        let a = contour_loop(&from_alpha, 2.0).unwrap();
        assert_outlines(dir, &from_alpha, &a);
        let mask = image::open(asset_dir().join(dir).join("mask.png"))
            .unwrap()
            .to_luma8();
        let b = contour_loop(&CoverageMask::from_gray(&mask), 2.0).unwrap();
        // The alpha channel and the separate mask describe the same outline.
        assert!((a.signed_area() - b.signed_area()).abs() < 1.0, "{dir}");
    }
}

#[test]
fn real_drawings_and_cartoons_give_outlines() {
    let Some(data) = testdata("real_drawings_and_cartoons_give_outlines") else {
        return;
    };
    for name in ["char1", "char2", "char4", "char6"] {
        let path = data
            .join("characters/animated-drawings")
            .join(name)
            .join("mask.png");
        let mask = CoverageMask::from_gray(&image::open(&path).unwrap().to_luma8());
        let contour = contour_loop(&mask, 2.0).unwrap();
        assert_outlines(name, &mask, &contour);
    }
    for name in [
        "femaleAdventurer_idle",
        "femalePerson_idle",
        "malePerson_idle",
        "zombie_idle",
    ] {
        let path = data
            .join("characters/kenney-toon")
            .join(format!("{name}.png"));
        // Palette PNGs with a tRNS chunk: the alpha comes through `to_rgba8`.
        let mask = CoverageMask::from_alpha(&image::open(&path).unwrap().to_rgba8());
        let contour = contour_loop(&mask, 1.0).unwrap();
        assert_outlines(name, &mask, &contour);
    }
}
