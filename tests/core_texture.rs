//! Texture transfer (§4.5) on real drawings and the project's own: the fitted character drawn
//! in the fitting view with its texture matches the picture, and the texture carries the
//! character's colours past its outline so nothing samples the background.

use crate::common::{
    AnnotatedFit, asset_dir, fit_annotated, load, output_dir, testdata, textured_mannequin_fits,
};
use bevy::math::Vec2;
use bevy_picture_character::{
    core::{
        FitOptions,
        mask::{CoverageMask, THRESHOLD},
        prop::fit_prop,
        template::TemplateModel,
        texture::{
            PADDING, draw_textured, head, inset_region, texture_psnr, transfer_texture,
            transfer_texture_behind,
        },
        view::FittingView,
    },
    defaults::paths,
};
use std::path::{Path, PathBuf};

/// The front's PSNR, and the fraction of vertices whose texel lies on the character or in
/// its carried-over margin.
fn texture_figures(template: &TemplateModel, character: &Path, label: &str) -> (f64, f64) {
    let AnnotatedFit {
        picture,
        mask,
        fitted,
        ..
    } = fit_annotated(template, character, FitOptions::default()).unwrap();
    let texture = transfer_texture(&picture, &mask, &fitted);
    texture
        .image
        .save(output_dir().join(format!("texture_{label}.png")))
        .unwrap();
    let (w, h) = picture.dimensions();
    draw_textured(w, h, &fitted, &texture)
        .save(output_dir().join(format!("textured_{label}.png")))
        .unwrap();
    let psnr = texture_psnr(&picture, &mask, &fitted, &texture);
    // A texel is safe if the character is within PADDING pixels of it in the picture.
    let near = near_mask(&mask, PADDING as i64);
    let (tw, th) = texture.image.dimensions();
    let safe = texture
        .uvs
        .iter()
        .filter(|uv| {
            let x = (uv.x * tw as f32).floor() as i64 + texture.origin.0 as i64;
            let y = (uv.y * th as f32).floor() as i64 + texture.origin.1 as i64;
            near.get(x, y) >= THRESHOLD
        })
        .count();
    (psnr, safe as f64 / texture.uvs.len() as f64)
}

/// The mask grown by `r` pixels (a square neighbourhood).
fn near_mask(mask: &CoverageMask, r: i64) -> CoverageMask {
    let (w, h) = (mask.width as i64, mask.height as i64);
    let values = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let hit = (-r..=r).any(|dy| (-r..=r).any(|dx| mask.get(x + dx, y + dy) >= THRESHOLD));
            if hit { 1.0 } else { 0.0 }
        })
        .collect();
    CoverageMask::from_values(mask.width, mask.height, values)
}

#[test]
fn the_texture_shows_the_picture_and_never_its_background() {
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let mut characters: Vec<(String, PathBuf)> = paths::CHARACTERS
        .iter()
        .map(|c| {
            (
                c.rsplit('/').next().unwrap().to_owned(),
                asset_dir().join(c),
            )
        })
        .collect();
    if let Some(data) = testdata("the_texture_shows_the_picture_and_never_its_background") {
        for c in ["char1", "char2", "char4"] {
            characters.push((c.into(), data.join("characters/animated-drawings").join(c)));
        }
    }
    for (name, dir) in &characters {
        let (psnr, safe) = texture_figures(&mannequin, dir, &format!("mannequin_{name}"));
        eprintln!(
            "{name}: front PSNR {psnr:.1} dB; {:.2}% of vertices sample the character or its margin",
            safe * 100.0
        );
        assert!(psnr >= 28.0, "{name}: PSNR {psnr:.1} dB");
        assert!(
            safe >= 0.999,
            "{name}: {:.3}% of vertices sample the background",
            (1.0 - safe) * 100.0
        );
    }
}

#[test]
fn the_back_of_the_head_wears_the_head_outline_not_the_face() {
    for (name, fit, texture) in textured_mannequin_fits(
        "the_back_of_the_head_wears_the_head_outline",
        &["char1", "char2", "char4"],
    ) {
        let AnnotatedFit { mask, fitted, .. } = fit;
        let (w, h) = texture.image.dimensions();
        let (ox, oy) = texture.origin;
        let character: Vec<bool> = (0..w * h)
            .map(|i| mask.get((i % w + ox) as i64, (i / w + oy) as i64) >= THRESHOLD)
            .collect();
        let inset = texture.stroke as i64 + 1;
        let inside = inset_region(&character, w, h, inset as u32);
        let crop = head::Crop {
            width: w,
            height: h,
            origin: Vec2::new(ox as f32, oy as f32),
            inside: &inside,
        };
        let body = fitted.body.as_ref().expect("a humanoid fit");
        let back = head::back_of_head(&fitted.model, body, &fitted.view, &crop);
        eprintln!(
            "{name}: {} vertices on the back of the head, inset {inset} px",
            back.len()
        );
        assert!(
            back.len() > 100,
            "{name}: only {} back-of-head vertices",
            back.len()
        );
        for &(v, uv) in &back {
            // The texture uses these coordinates.
            assert_eq!(texture.uvs[v as usize], uv, "{name}: vertex {v}");
            // Each samples the character a stroke's width inside its outline.
            let (x, y) = (
                (uv.x * w as f32) as i64 + ox as i64,
                (uv.y * h as f32) as i64 + oy as i64,
            );
            let outside_within =
                |r: i64| (-r..=r).any(|dy| (-r..=r).any(|dx| mask.get(x + dx, y + dy) < THRESHOLD));
            assert!(
                mask.get(x, y) >= THRESHOLD,
                "{name}: vertex {v} samples the background"
            );
            assert!(
                outside_within(inset) && !outside_within(inset - 1),
                "{name}: vertex {v} samples ({x}, {y}), not a stroke's width inside the outline"
            );
        }
    }
}

#[test]
fn a_prop_is_textured_without_the_character_standing_on_it() {
    let dir = asset_dir().join(paths::ROOM_SCENE);
    let picture = image::open(dir.join("picture.png")).unwrap().to_rgba8();
    let mask =
        |file: &str| CoverageMask::from_gray(&image::open(dir.join(file)).unwrap().to_luma8());
    let (books, character) = (mask("books_mask.png"), mask("character_mask.png"));
    let view = FittingView {
        scale: 200.0,
        origin: Vec2::new(480.0, 700.0),
    };
    let prop = fit_prop(&load(&asset_dir().join(paths::BOX)), &books, &view).unwrap();
    let plain = transfer_texture(&picture, &books, &prop.fitted);
    let behind = transfer_texture_behind(&picture, &books, Some(&character), &prop.fitted);
    assert_eq!(plain.origin, behind.origin);
    let (ox, oy) = behind.origin;
    // The colours (in 16-level bins) of the books where they are seen, and of the character.
    let (mut books_palette, mut character_palette) = (Palette::default(), Palette::default());
    let mut completed = Vec::new();
    for (x, y, texel) in behind.image.enumerate_pixels() {
        let (px, py) = ((x + ox) as i64, (y + oy) as i64);
        let drawn = picture.get_pixel(px as u32, py as u32).0;
        if character.get(px, py) >= THRESHOLD {
            character_palette.add(drawn);
        }
        if books.get(px, py) < THRESHOLD {
            continue;
        }
        if character.get(px, py) > 0.0 {
            completed.push((texel.0, drawn));
        } else {
            books_palette.add(drawn);
            // What the books show of themselves is theirs, as drawn.
            assert_eq!(texel, plain.image.get_pixel(x, y), "({px}, {py})");
        }
    }
    let like_books = completed
        .iter()
        .filter(|(texel, _)| books_palette.distance(*texel) < character_palette.distance(*texel))
        .count();
    let changed = completed
        .iter()
        .map(|(texel, drawn)| {
            (0..3)
                .map(|c| (texel[c] as f64 - drawn[c] as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum::<f64>()
        / completed.len().max(1) as f64;
    eprintln!(
        "{} texels of the books hidden by the character's feet, completed: mean change {changed:.0}, {like_books} nearer the books' colours than the character's",
        completed.len()
    );
    assert!(completed.len() > 300, "{}", completed.len());
    assert!(
        changed > 40.0,
        "the feet are still on the books' texture ({changed:.0})"
    );
    assert!(
        like_books * 10 >= completed.len() * 9,
        "{like_books} of {}",
        completed.len()
    );
    behind
        .image
        .save(output_dir().join("prop_texture_behind.png"))
        .unwrap();
}

/// The colours seen somewhere, in bins of 16 levels a channel.
#[derive(Default)]
struct Palette(std::collections::HashSet<[u8; 3]>);

impl Palette {
    fn add(&mut self, colour: [u8; 4]) {
        self.0
            .insert([colour[0] / 16, colour[1] / 16, colour[2] / 16]);
    }

    /// How far `colour` is from the nearest bin's centre.
    fn distance(&self, colour: [u8; 4]) -> f32 {
        self.0
            .iter()
            .map(|bin| {
                (0..3)
                    .map(|c| (colour[c] as f32 - (bin[c] as f32 * 16.0 + 8.0)).powi(2))
                    .sum::<f32>()
                    .sqrt()
            })
            .fold(f32::INFINITY, f32::min)
    }
}
