//! A limb drawn in front of the body, marked with the editor's brush (§3): the generated
//! character with its right arm across its belly, opened from its picture and joints alone,
//! has its arm marked by two strokes along its bones, each as wide as the arm there. The
//! frame a stroke ends in does not wait for the fit; the fit that lands gives the arm the
//! drawn arm's shape; undo and redo take the marks away and back, each to the same fit bit
//! for bit; the project saved with the marks opens to the same fit.

use crate::common::{asset_dir, output_dir};
use crate::core_parts::{combined, limb_iou};
use crate::editor::{act, act_in_background, assert_same_fit, editor, fitted, mesh_positions};
use crate::editor_files::{done, editing_project, folder_with_project, open};
use bevy::prelude::*;
use bevy_picture_character::{
    core::{
        annotation::Annotation,
        body::humanoid::{Limb, Side},
        mask::CoverageMask,
        overlay::draw_overlay,
    },
    defaults::paths,
    editor::{Brush, EditorAction, Tool},
    plugin::PictureCharacter,
};
use std::path::Path;
use std::time::Duration;

const ARM: Limb = Limb::Arm(Side::Right);
/// The character's project without its part, as a person would first open it.
const UNMARKED: &str = "pictures/arm_across/unmarked.picchar.ron";

/// How wide `mask` is across the bone from `a` to `b`, half way along it (pixels): from
/// where the bone is out to the mask's edge on either side.
fn width_across(mask: &CoverageMask, a: Vec2, b: Vec2) -> f32 {
    let (middle, across) = (a.lerp(b, 0.5), (b - a).normalize().perp());
    let reach = |side: f32| {
        (0..)
            .map(|i| middle + across * side * i as f32 * 0.25)
            .take_while(|p| mask.get(p.x as i64, p.y as i64) >= 0.5)
            .count() as f32
            * 0.25
    };
    reach(1.0) + reach(-1.0)
}

/// The pointer's positions along `path`, a few pixels apart.
fn pointer_along(path: &[Vec2]) -> Vec<Vec2> {
    let mut points = Vec::new();
    for pair in path.windows(2) {
        let steps = (pair[0].distance(pair[1]) / 6.0).ceil() as usize;
        points.extend((0..steps).map(|i| pair[0].lerp(pair[1], i as f32 / steps as f32)));
    }
    points.extend(path.last());
    points
}

/// The drawn arm's coverage (its mask, inside the character's), and the strokes a person
/// paints over it, each a brush's radius and the pointer's positions: one down the upper arm
/// (the sleeve), as wide as it, and one from the elbow on past the wrist over the fist, as
/// wide as the forearm.
fn arm_and_strokes(folder: &Path) -> (CoverageMask, [(f32, Vec<Vec2>); 2]) {
    let grey = |name: &str| {
        let picture = image::open(folder.join(name)).unwrap().to_luma8();
        CoverageMask::from_gray(&picture)
    };
    let arm = combined(&grey("right_arm_mask.png"), &grey("mask.png"), f32::min);
    let joints = Annotation::load(&folder.join("char_cfg.yaml")).unwrap();
    let [shoulder, elbow, wrist] =
        ["right_shoulder", "right_elbow", "right_hand"].map(|name| joints.position(name).unwrap());
    let upper = width_across(&arm, shoulder, elbow) / 2.0;
    let lower = width_across(&arm, elbow, wrist) / 2.0;
    let fist = wrist + (wrist - elbow).normalize() * lower;
    let strokes = [
        (upper, pointer_along(&[shoulder, elbow])),
        (lower, pointer_along(&[elbow, wrist, fist])),
    ];
    (arm, strokes)
}

#[test]
fn an_arm_marked_with_the_brush_is_fitted_to_the_mark_in_the_background() {
    let folder = folder_with_project("marked", paths::ARM_ACROSS_PROJECT);
    let project = std::fs::read_to_string(folder.join(paths::ARM_ACROSS_PROJECT)).unwrap();
    let unmarked: String = project
        .lines()
        .filter(|line| !line.trim_start().starts_with("parts:"))
        .map(|line| format!("{line}\n"))
        .collect();
    std::fs::write(folder.join(UNMARKED), unmarked).unwrap();
    let (arm, strokes) = arm_and_strokes(&asset_dir().join(paths::ARM_ACROSS));
    let (mut app, entity) = editing_project(&folder, UNMARKED, Duration::from_secs(600));
    let unmarked = fitted(&app, entity);
    assert!(unmarked.fit.parts.is_empty());
    let positions_unmarked = mesh_positions(&app, entity);
    let outline_unmarked = editor(&app).view().unwrap().figures.iou;
    let alone = limb_iou(&unmarked.fit, ARM, &arm);

    // The brush on the right arm: a stroke down the sleeve, and one down the forearm.
    act(&mut app, EditorAction::SetTool(Tool::MarkPart(ARM)));
    for (i, (radius, points)) in strokes.iter().enumerate() {
        let brush = Brush {
            radius: *radius,
            ..editor(&app).brush
        };
        act(&mut app, EditorAction::SetBrush(brush));
        act(&mut app, EditorAction::BeginStroke { at: points[0] });
        for &at in &points[1..] {
            act(&mut app, EditorAction::StrokeTo { at });
        }
        // While it is painted, the mark is the editor's alone: nothing is fitted for it yet.
        let part = &editor(&app).parts()[0];
        assert_eq!((part.limb, part.strokes.0.len()), (ARM, i + 1));
        assert_eq!(part.strokes.0[i].points, *points);
        let spec = app.world().get::<PictureCharacter>(entity).unwrap();
        assert_eq!(spec.parts.len(), i);
        let before = fitted(&app, entity);
        act_in_background(&mut app, entity, EditorAction::EndStroke);
        assert_eq!(editor(&app).message, None);
        assert_ne!(
            fitted(&app, entity).fit.model.mesh.positions,
            before.fit.model.mesh.positions
        );
    }

    // The arm is fitted to what is marked, the body to its outline as well as before.
    let marked = fitted(&app, entity);
    let limbs: Vec<Limb> = marked.fit.parts.iter().map(|p| p.limb).collect();
    assert_eq!(limbs, [ARM]);
    let as_part = limb_iou(&marked.fit, ARM, &arm);
    let picture = image::open(asset_dir().join(paths::ARM_ACROSS).join("cutout.png"))
        .unwrap()
        .to_rgba8();
    let dir = output_dir().join("editor_parts");
    std::fs::create_dir_all(&dir).unwrap();
    draw_overlay(&picture, &marked.fit, None)
        .save(dir.join("arm_marked.png"))
        .unwrap();
    let radii = strokes.each_ref().map(|(radius, _)| *radius);
    println!(
        "right arm IoU with the drawn arm: {alone:.3} unmarked, {as_part:.3} marked (brush \
         radii {radii:.1?} px)"
    );
    assert!(
        as_part > alone + 0.15 && as_part > 0.85,
        "{alone} → {as_part}"
    );
    let outline = editor(&app).view().unwrap().figures.iou;
    assert!(
        outline > outline_unmarked - 0.01,
        "{outline_unmarked} → {outline}"
    );
    let positions_marked = mesh_positions(&app, entity);

    // Undo takes the marks away and the fit back, bit for bit; redo marks them again.
    act_in_background(&mut app, entity, EditorAction::Undo);
    assert_eq!(editor(&app).parts()[0].strokes.0.len(), 1);
    act_in_background(&mut app, entity, EditorAction::Undo);
    assert!(editor(&app).parts().is_empty());
    assert_same_fit(&fitted(&app, entity), &unmarked);
    assert_eq!(mesh_positions(&app, entity), positions_unmarked);
    for _ in 0..2 {
        act_in_background(&mut app, entity, EditorAction::Redo);
    }
    assert_same_fit(&fitted(&app, entity), &marked);
    assert_eq!(mesh_positions(&app, entity), positions_marked);

    // Saved, the mark is the part's strokes in the project, which opens to the same fit.
    let saved = "pictures/arm_across/marked.picchar.ron";
    act(&mut app, EditorAction::SaveAs(saved.into()));
    assert_eq!(done(&app), format!("saved {saved}"));
    let text = std::fs::read_to_string(folder.join(saved)).unwrap();
    assert!(
        text.contains("limb: Arm(Right)") && text.contains("strokes: ["),
        "{text}"
    );
    assert!(!text.contains("right_arm_mask"), "{text}");
    let parts = editor(&app).parts().to_vec();
    open(&mut app, saved);
    let reopened = editor(&app).edited().unwrap();
    assert_eq!(editor(&app).parts(), parts);
    assert_same_fit(&fitted(&app, reopened), &marked);

    // Taken away by hand, the part goes, and the fit is the unmarked one again.
    act_in_background(&mut app, reopened, EditorAction::RemovePart(ARM));
    assert!(fitted(&app, reopened).fit.parts.is_empty());
    assert_same_fit(&fitted(&app, reopened), &unmarked);
}
