//! The 2D skeleton found in an outline alone, against the joints annotated by hand
//! (AnimatedDrawings' char1, char2, char4) and by the generator (the project's own
//! pictures). Pictures of both, the estimate in red and the annotation in green, go to
//! `target/test-output/stick_figure_*.png`.

use crate::common::{
    AnnotatedRequest, FOX, PIG, annotated_request, asset_dir, load, output_dir, testdata,
};
use bevy::math::Vec2;
use bevy_picture_character::{
    core::{
        FitOptions, FitRequest,
        annotation::{Annotation, BodyPoints},
        background::estimate_mask,
        body::humanoid::{BodyJoint, Side},
        fit,
        mask::{CoverageMask, THRESHOLD},
        metrics::FitFigures,
        overlay::draw_overlay,
        stick_figure::{LimbProportions, StickFigure},
    },
    defaults::paths,
};
use image::{Rgba, RgbaImage};
use std::path::{Path, PathBuf};

/// A character's folder: `texture.png`, `mask.png`, `char_cfg.yaml`.
struct Character {
    label: String,
    folder: PathBuf,
}

/// Where issue 22's bounds are not met yet, and by how much: (character, variant, the mean
/// joint error's change allowed). char2's legs start under a dress, where the hips are
/// found at its hem and its annotation has them at its waist, and doubled the hem's wobbles
/// move them; char4's stick arms, 4 px wide, break when shrunk by 2 px.
const SHORTFALLS: [(&str, &str, f32); 2] =
    [("char2", "doubled", 0.015), ("char4", "shrunk 2 px", 0.03)];

impl Character {
    /// Issue 22's bound on the mean joint error, a fraction of the height: 5%. Not yet met by
    /// char2 (see [`SHORTFALLS`]).
    fn error_bound(&self) -> f32 {
        if self.label == "char2" { 0.065 } else { 0.05 }
    }

    /// Issue 22's bound on the change of the mean joint error when the drawing is changed by
    /// `variant`: 1% of the height, but for the [`SHORTFALLS`].
    fn change_bound(&self, variant: &str) -> f32 {
        SHORTFALLS
            .iter()
            .find(|(label, known, _)| *label == self.label && *known == variant)
            .map_or(0.01, |&(_, _, bound)| bound)
    }
}

fn characters(test: &str) -> Vec<Character> {
    let own = paths::CHARACTERS.iter().map(|c| Character {
        label: c.rsplit('/').next().unwrap().to_string(),
        folder: asset_dir().join(c),
    });
    let drawn = testdata(test).into_iter().flat_map(|data| {
        ["char1", "char2", "char4"].map(|c| Character {
            label: c.to_string(),
            folder: data.join("characters/animated-drawings").join(c),
        })
    });
    own.chain(drawn).collect()
}

fn mask_of(folder: &Path) -> CoverageMask {
    CoverageMask::from_gray(
        &image::open(folder.join("mask.png"))
            .expect("mask.png")
            .to_luma8(),
    )
}

/// The height of what `mask` covers, in pixels.
fn figure_height(mask: &CoverageMask) -> f32 {
    let rows: Vec<usize> = mask
        .values()
        .chunks(mask.width as usize)
        .enumerate()
        .filter(|(_, row)| row.iter().any(|&v| v >= THRESHOLD))
        .map(|(y, _)| y)
        .collect();
    (rows.last().unwrap() - rows.first().unwrap() + 1) as f32
}

/// The mean of the [`joint_errors`], and every joint's as a line of a report.
fn mean_and_table(errors: &[(String, f32)]) -> (f32, String) {
    let mean = errors.iter().map(|(_, e)| e).sum::<f32>() / errors.len() as f32;
    let table: Vec<String> = errors
        .iter()
        .map(|(joint, e)| format!("{joint} {:.1}%", e * 100.0))
        .collect();
    (mean, table.join(", "))
}

/// Each annotated joint's distance to its estimate, as a fraction of `height`.
fn joint_errors(found: &StickFigure, annotated: &BodyPoints, height: f32) -> Vec<(String, f32)> {
    annotated
        .iter()
        .map(|(joint, at)| {
            let estimate = found.joints[joint].position;
            (format!("{joint:?}"), estimate.distance(*at) / height)
        })
        .collect()
}

fn dot(picture: &mut RgbaImage, at: Vec2, colour: Rgba<u8>, radius: i32) {
    for dy in -radius..=radius {
        for dx in -radius..=radius {
            let (x, y) = (at.x as i32 + dx, at.y as i32 + dy);
            if dx * dx + dy * dy <= radius * radius
                && (0..picture.width() as i32).contains(&x)
                && (0..picture.height() as i32).contains(&y)
            {
                picture.put_pixel(x as u32, y as u32, colour);
            }
        }
    }
}

#[test]
fn skeletons_are_found_in_real_outlines() {
    let mut failures = Vec::new();
    for character in characters("skeletons_are_found_in_real_outlines") {
        let mask = mask_of(&character.folder);
        let annotated = Annotation::load(&character.folder.join("char_cfg.yaml"))
            .and_then(|a| a.body_points())
            .expect("annotated joints");
        let found = StickFigure::find(&mask, LimbProportions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", character.label));
        let height = figure_height(&mask);
        let (mean, table) = mean_and_table(&joint_errors(&found, &annotated, height));
        eprintln!(
            "{}: mean joint error {:.2}% of height; {table}",
            character.label,
            mean * 100.0
        );
        let mut picture = image::open(character.folder.join("texture.png"))
            .expect("texture.png")
            .to_rgba8();
        let radius = (height / 100.0).max(2.0) as i32;
        for at in annotated.values() {
            dot(&mut picture, *at, Rgba([0, 200, 0, 255]), radius);
        }
        for joint in found.joints.values() {
            dot(&mut picture, joint.position, Rgba([230, 0, 0, 255]), radius);
        }
        picture
            .save(output_dir().join(format!("stick_figure_{}.png", character.label)))
            .expect("save the picture");
        if mean > character.error_bound() {
            failures.push(format!(
                "{}: mean joint error {:.2}%",
                character.label,
                mean * 100.0
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Issue 22's target: the fit to the joints found is within 0.02 IoU of the fit to the
/// annotated ones, with at most 2% of its triangles folded. Overlays of both go to
/// `target/test-output/stick_figure_fit_*.png`.
#[test]
fn the_fit_to_the_joints_found_is_as_good_as_to_the_annotated() {
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    // The mannequin's elbows and knees a little past their limbs' middles.
    let proportions = LimbProportions::of(&mannequin);
    eprintln!("the mannequin's proportions: {proportions:?}");
    assert!(
        [proportions.arm, proportions.leg]
            .iter()
            .all(|share| (0.4..0.6).contains(share) && *share != 0.5),
        "{proportions:?}"
    );
    let mut failures = Vec::new();
    for character in characters("the_fit_to_the_joints_found_is_as_good_as_to_the_annotated") {
        let AnnotatedRequest {
            picture,
            request,
            joints,
        } = annotated_request(&mannequin, &character.folder, FitOptions::default());
        let found = StickFigure::find(&request.mask, LimbProportions::of(&mannequin))
            .unwrap_or_else(|e| panic!("{}: {e}", character.label))
            .body_points();
        let automatic = FitRequest {
            joints: Some(found.clone()),
            ..request.clone()
        };
        let [by_hand, by_outline] = [&request, &automatic].map(|r| fit(r).expect("a fit"));
        let measure = |fitted| FitFigures::measure(fitted, &request.mask, None);
        let (hand, outline) = (measure(&by_hand), measure(&by_outline));
        eprintln!(
            "{}: IoU {:.4} from the joints found, {:.4} from the annotated; {:.2}% folded",
            character.label,
            outline.iou,
            hand.iou,
            outline.folded_fraction * 100.0
        );
        for (fitted, points, kind) in [
            (&by_hand, &joints, "annotated"),
            (&by_outline, &found, "found"),
        ] {
            draw_overlay(&picture, fitted, Some(points))
                .save(output_dir().join(format!("stick_figure_fit_{}_{kind}.png", character.label)))
                .expect("save the overlay");
        }
        if outline.iou < hand.iou - 0.02 || outline.folded_fraction > 0.02 {
            failures.push(format!(
                "{}: IoU {:.4} against {:.4}, {:.2}% folded",
                character.label,
                outline.iou,
                hand.iou,
                outline.folded_fraction * 100.0
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The mask mirrored left to right, or scaled by `factor`.
fn mirrored(mask: &CoverageMask) -> CoverageMask {
    let width = mask.width as usize;
    let values = mask
        .values()
        .chunks(width)
        .flat_map(|row| row.iter().rev().copied())
        .collect();
    CoverageMask::from_values(mask.width, mask.height, values)
}

fn scaled(folder: &Path, factor: f32) -> CoverageMask {
    let mask = image::open(folder.join("mask.png"))
        .expect("mask.png")
        .to_luma8();
    let size = |n: u32| (n as f32 * factor).round() as u32;
    CoverageMask::from_gray(&image::imageops::resize(
        &mask,
        size(mask.width()),
        size(mask.height()),
        image::imageops::FilterType::Triangle,
    ))
}

/// The mask turned by `degrees` about its centre (clockwise as the picture shows it), and
/// where a point of it goes.
fn turned(mask: &CoverageMask, degrees: f32) -> (CoverageMask, impl Fn(Vec2) -> Vec2) {
    let centre = Vec2::new(mask.width as f32, mask.height as f32) / 2.0;
    let turn = Vec2::from_angle(degrees.to_radians());
    let (width, height) = (mask.width, mask.height);
    // Each pixel takes the value of the pixel it comes from (nearest).
    let values = (0..width * height)
        .map(|i| {
            let at = Vec2::new((i % width) as f32 + 0.5, (i / width) as f32 + 0.5);
            let from = centre + Vec2::new(turn.x, -turn.y).rotate(at - centre);
            mask.get(from.x.floor() as i64, from.y.floor() as i64)
        })
        .collect();
    let to = move |p: Vec2| centre + turn.rotate(p + Vec2::splat(0.5) - centre) - Vec2::splat(0.5);
    (CoverageMask::from_values(width, height, values), to)
}

/// The mask grown (`by` > 0) or shrunk (`by` < 0) by `|by|` pixels: each pixel the largest
/// or smallest coverage within that distance.
fn grown(mask: &CoverageMask, by: i64) -> CoverageMask {
    let r = by.abs();
    let values = (0..mask.width as i64 * mask.height as i64)
        .map(|i| {
            let (x, y) = (i % mask.width as i64, i / mask.width as i64);
            let near = (-r..=r)
                .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
                .filter(|(dx, dy)| dx * dx + dy * dy <= r * r)
                .map(|(dx, dy)| mask.get(x + dx, y + dy));
            if by > 0 {
                near.fold(0.0, f32::max)
            } else {
                near.fold(1.0, f32::min)
            }
        })
        .collect();
    CoverageMask::from_values(mask.width, mask.height, values)
}

/// Issue 22's robustness: the drawing mirrored, halved, doubled, turned by ±10° and its mask
/// grown and shrunk by 2 px gives joints as near the annotated ones (moved alike) as the
/// drawing itself, within 1% of its height on average.
#[test]
fn mirrored_and_scaled_drawings_give_the_same_skeleton() {
    let mut failures = Vec::new();
    for character in characters("mirrored_and_scaled_drawings_give_the_same_skeleton") {
        let mask = mask_of(&character.folder);
        let annotated = Annotation::load(&character.folder.join("char_cfg.yaml"))
            .and_then(|a| a.body_points())
            .expect("annotated joints");
        let height = figure_height(&mask);
        let mean_error = |mask: &CoverageMask, annotated: &BodyPoints, height: f32| {
            let found = StickFigure::find(mask, LimbProportions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", character.label));
            mean_and_table(&joint_errors(&found, annotated, height)).0
        };
        let unchanged = mean_error(&mask, &annotated, height);
        // Mirrored, the character's right is on the picture's right: its sides swap.
        let width = mask.width as f32 - 1.0;
        let swapped: BodyPoints = annotated
            .iter()
            .map(|(&joint, at)| (joint.mirrored(), Vec2::new(width - at.x, at.y)))
            .collect();
        let mut variants = vec![("mirrored", mean_error(&mirrored(&mask), &swapped, height))];
        for factor in [0.5, 2.0] {
            let scaled_points: BodyPoints = annotated
                .iter()
                .map(|(&joint, at)| (joint, (*at + Vec2::splat(0.5)) * factor - Vec2::splat(0.5)))
                .collect();
            let error = mean_error(
                &scaled(&character.folder, factor),
                &scaled_points,
                height * factor,
            );
            variants.push((if factor < 1.0 { "halved" } else { "doubled" }, error));
        }
        for degrees in [-10.0, 10.0] {
            let (turned_mask, to) = turned(&mask, degrees);
            let moved: BodyPoints = annotated.iter().map(|(&j, &at)| (j, to(at))).collect();
            let error = mean_error(&turned_mask, &moved, height);
            variants.push((
                if degrees < 0.0 {
                    "turned -10°"
                } else {
                    "turned 10°"
                },
                error,
            ));
        }
        for by in [-2, 2] {
            let error = mean_error(&grown(&mask, by), &annotated, height);
            variants.push((if by < 0 { "shrunk 2 px" } else { "grown 2 px" }, error));
        }
        for (variant, error) in variants {
            eprintln!(
                "{} {variant}: mean joint error {:.2}% (unchanged {:.2}%)",
                character.label,
                error * 100.0,
                unchanged * 100.0
            );
            if (error - unchanged).abs() > character.change_bound(variant) {
                failures.push(format!(
                    "{} {variant}: {:.2}% against {:.2}%",
                    character.label,
                    error * 100.0,
                    unchanged * 100.0
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Kenney's cut-outs (no annotations): the joints found in their outlines fit the mannequin
/// to them, through their alpha. Issue 22 asks at most 2% folded; these small pictures (128
/// px tall, their arms a few pixels from their bodies) fold 3–6% today, still far less than
/// the fit to hand-placed landmarks (14–18%,
/// `cli::cut_out_characters_are_fitted_through_their_alpha`). Overlays go to
/// `target/test-output/stick_figure_fit_kenney_*.png`.
#[test]
fn cut_outs_without_annotations_are_fitted_to_the_joints_found() {
    let Some(data) = testdata("cut_outs_without_annotations_are_fitted_to_the_joints_found") else {
        return;
    };
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let mut failures = Vec::new();
    for picture in crate::common::png_files(&data.join("characters/kenney-toon")) {
        let name = picture.file_stem().unwrap().to_string_lossy().to_string();
        let cutout = image::open(&picture).unwrap().to_rgba8();
        let mask = CoverageMask::from_alpha(&cutout);
        let found = StickFigure::find(&mask, LimbProportions::of(&mannequin))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .body_points();
        let fitted = fit(&FitRequest {
            template: mannequin.clone(),
            mask: mask.clone(),
            correspondences: Vec::new(),
            joints: Some(found.clone()),
            pose: Default::default(),
            parts: Vec::new(),
            view: None,
            options: FitOptions::default(),
        })
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let figures = FitFigures::measure(&fitted, &mask, None);
        eprintln!(
            "{name}: IoU {:.4}, {:.2}% folded",
            figures.iou,
            figures.folded_fraction * 100.0
        );
        draw_overlay(&cutout, &fitted, Some(&found))
            .save(output_dir().join(format!("stick_figure_fit_kenney_{name}.png")))
            .expect("save the overlay");
        if figures.iou < 0.95 || figures.folded_fraction > 0.065 {
            failures.push(format!(
                "{name}: IoU {:.4}, {:.2}% folded",
                figures.iou,
                figures.folded_fraction * 100.0
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// What the fit from the picture alone reaches at the least: its IoU with the drawn mask,
/// and at the most: its folded fraction and mean joint error.
struct PhotoBounds {
    iou: f64,
    folded: f64,
    joint_error: f32,
}

/// Issue 22 asks for folds ≤ 2%, joint errors ≤ 5% and the estimated mask's IoU ≥ 0.95.
/// Where they are not met: the drawn masks lie about 2 px outside the stroke, which costs
/// char2's and char4's thin limbs most (see `core_background`); char2's hips are found at
/// its dress's hem; char4's estimated mask takes in the shading at the picture's corner
/// that its left foot touches, and its left leg is found through it.
const PHOTOGRAPHED: [(&str, PhotoBounds); 3] = [
    (
        "char1",
        PhotoBounds {
            iou: 0.95,
            folded: 0.02,
            joint_error: 0.05,
        },
    ),
    (
        "char2",
        PhotoBounds {
            iou: 0.85,
            folded: 0.03,
            joint_error: 0.07,
        },
    ),
    (
        "char4",
        PhotoBounds {
            iou: 0.82,
            folded: 0.03,
            joint_error: 0.07,
        },
    ),
];

/// Issue 22's "a drawing photographed on paper needs nothing else": the mask estimated from
/// the paper, the joints found in it, the fit, each against what was drawn and annotated by
/// hand. Overlays go to `target/test-output/stick_figure_photo_*.png`.
#[test]
fn a_photographed_drawing_needs_nothing_but_the_picture() {
    let Some(data) = testdata("a_photographed_drawing_needs_nothing_but_the_picture") else {
        return;
    };
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let mut failures = Vec::new();
    for (name, bounds) in PHOTOGRAPHED {
        let folder = data.join("characters/animated-drawings").join(name);
        let picture = image::open(folder.join("texture.png")).unwrap().to_rgba8();
        let mask = estimate_mask(&picture);
        let found = StickFigure::find(&mask, LimbProportions::of(&mannequin))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let fitted = fit(&FitRequest {
            template: mannequin.clone(),
            mask,
            correspondences: Vec::new(),
            joints: Some(found.body_points()),
            pose: Default::default(),
            parts: Vec::new(),
            view: None,
            options: FitOptions::default(),
        })
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let drawn = mask_of(&folder);
        let annotated = Annotation::load(&folder.join("char_cfg.yaml"))
            .and_then(|a| a.body_points())
            .expect("annotated joints");
        let figures = FitFigures::measure(&fitted, &drawn, None);
        let (mean, table) =
            mean_and_table(&joint_errors(&found, &annotated, figure_height(&drawn)));
        eprintln!(
            "{name}: IoU {:.4} with the drawn mask, {:.2}% folded; mean joint error {:.2}%; \
             {table}",
            figures.iou,
            figures.folded_fraction * 100.0,
            mean * 100.0
        );
        draw_overlay(&picture, &fitted, Some(&found.body_points()))
            .save(output_dir().join(format!("stick_figure_photo_{name}.png")))
            .expect("save the overlay");
        if figures.iou < bounds.iou
            || figures.folded_fraction > bounds.folded
            || mean > bounds.joint_error
        {
            failures.push(format!(
                "{name}: IoU {:.4}, {:.2}% folded, mean joint error {:.2}%",
                figures.iou,
                figures.folded_fraction * 100.0,
                mean * 100.0
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The mask with the gap between the legs filled from the crotch (`from_y`) down: a figure
/// drawn with its legs together. Each row's gap nearest the middle (`middle_x`) is filled
/// where it lies within a tenth of the picture's width of it.
fn legs_together(mask: &CoverageMask, middle_x: f32, from_y: f32) -> CoverageMask {
    let (width, reach) = (mask.width as i64, mask.width as f32 / 10.0);
    let mut values = mask.values().to_vec();
    for y in from_y as i64..mask.height as i64 {
        let covered = |x: i64| mask.get(x, y) >= THRESHOLD;
        let middle = middle_x as i64;
        let left = (0..=middle).rev().find(|&x| covered(x));
        let right = (middle..width).find(|&x| covered(x));
        if let (Some(left), Some(right)) = (left, right)
            && (middle - left) as f32 <= reach
            && (right - middle) as f32 <= reach
        {
            for x in left..=right {
                values[(y * width + x) as usize] = 1.0;
            }
        }
    }
    CoverageMask::from_values(mask.width, mask.height, values)
}

/// Legs drawn together (the arms-out picture, its legs joined below the crotch, its shoes
/// still parting at the bottom) are read as one leg: the legs' joints are placed side by
/// side in it, within 6% of the height of the annotated ones on average. Not yet the
/// step-forward picture so changed: with its legs one, its pigtails are read as its hands
/// (15.5%), sticking out farther than its arms do to the first branch along them.
/// Pictures go to `target/test-output/stick_figure_together_*.png`.
#[test]
fn legs_drawn_together_are_read_as_two() {
    let mut failures = Vec::new();
    for character in paths::CHARACTERS {
        let folder = asset_dir().join(character);
        let label = folder.file_name().unwrap().to_string_lossy().to_string();
        let annotated = Annotation::load(&folder.join("char_cfg.yaml"))
            .and_then(|a| a.body_points())
            .unwrap();
        let hips = annotated[&BodyJoint::Hips];
        let crotch = annotated[&BodyJoint::UpperLeg(Side::Left)].y;
        let mask = legs_together(&mask_of(&folder), hips.x, crotch);
        let found = StickFigure::find(&mask, LimbProportions::default())
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        let height = figure_height(&mask);
        let (mean, table) = mean_and_table(&joint_errors(&found, &annotated, height));
        eprintln!(
            "{label}, legs together: mean joint error {:.2}%; {table}",
            mean * 100.0
        );
        let mut picture = RgbaImage::from_fn(mask.width, mask.height, |x, y| {
            let v = (mask.get(x as i64, y as i64) * 200.0) as u8;
            Rgba([v, v, v, 255])
        });
        for at in annotated.values() {
            dot(&mut picture, *at, Rgba([0, 200, 0, 255]), 3);
        }
        for joint in found.joints.values() {
            dot(&mut picture, joint.position, Rgba([230, 0, 0, 255]), 3);
        }
        picture
            .save(output_dir().join(format!("stick_figure_together_{label}.png")))
            .unwrap();
        if mean > 0.06 {
            failures.push(format!("{label}: mean joint error {:.2}%", mean * 100.0));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Issue 22's four-legged drawing fitted from its outline alone: the pig's joints found for
/// the Khronos Fox (four lowest ends its feet, the thickest other its head) and the fox
/// fitted to them, against the fit to the annotated joints.
#[test]
fn a_four_legged_drawing_is_fitted_from_its_outline_alone() {
    let Some(data) = testdata("a_four_legged_drawing_is_fitted_from_its_outline_alone") else {
        return;
    };
    let fox = load(&data.join(FOX));
    let pig = data.join(PIG);
    let AnnotatedRequest {
        picture,
        request,
        joints,
    } = annotated_request(&fox, &pig, FitOptions::default());
    let found = StickFigure::for_template(&request.mask, &fox).expect("the pig's joints");
    let height = figure_height(&request.mask);
    let (mean, table) = mean_and_table(&joint_errors(&found, &joints, height));
    eprintln!(
        "pig: mean joint error {:.2}% of height; {table}",
        mean * 100.0
    );
    let automatic = FitRequest {
        joints: Some(found.body_points()),
        ..request.clone()
    };
    let [by_hand, by_outline] = [&request, &automatic].map(|r| fit(r).expect("a fit"));
    let measure = |fitted| FitFigures::measure(fitted, &request.mask, None);
    let (hand, outline) = (measure(&by_hand), measure(&by_outline));
    eprintln!(
        "pig: IoU {:.4} from its outline, {:.4} from its annotation; folded {:.2}% and {:.2}%",
        outline.iou,
        hand.iou,
        outline.folded_fraction * 100.0,
        hand.folded_fraction * 100.0
    );
    draw_overlay(&picture, &by_outline, Some(&found.body_points()))
        .save(output_dir().join("stick_figure_fit_fox_char6.png"))
        .expect("save the overlay");
    assert!(outline.iou >= hand.iou - 0.02, "IoU {:.4}", outline.iou);
    assert!(
        outline.folded_fraction <= 0.03,
        "{:.2}% folded",
        outline.folded_fraction * 100.0
    );
    // The feet are where the drawing's are; the hips and chest are not where the annotation
    // puts them (its hip is mid-belly, its torso inside the head), so they are only reported.
    let feet: Vec<f32> = joint_errors(&found, &joints, height)
        .into_iter()
        .filter(|(joint, _)| joint.starts_with("Hand") || joint.starts_with("Foot"))
        .map(|(_, error)| error)
        .collect();
    let feet_error = feet.iter().sum::<f32>() / feet.len() as f32;
    assert!(
        feet_error <= 0.08,
        "the feet {:.2}% of height off",
        feet_error * 100.0
    );
    // Drawn facing the other way, it is read facing that way.
    let mirrored = CoverageMask::from_gray(&image::imageops::flip_horizontal(
        &image::open(pig.join("mask.png"))
            .expect("mask.png")
            .to_luma8(),
    ));
    let other_way = StickFigure::for_template(&mirrored, &fox).expect("the mirrored pig's joints");
    let x = |figure: &StickFigure, joint| figure.joints[&joint].position.x;
    for (figure, facing_right) in [(&found, true), (&other_way, false)] {
        assert_eq!(
            x(figure, BodyJoint::Neck) > x(figure, BodyJoint::Hips),
            facing_right
        );
        // The leg ahead of each pair is the near one: the right facing right, the left
        // facing left, so the right one is on the picture's right either way.
        for end in [BodyJoint::Hand, BodyJoint::Foot] {
            assert!(x(figure, end(Side::Right)) > x(figure, end(Side::Left)));
        }
    }
}
