//! Real drawings: children's drawings with hand-placed joints (AnimatedDrawings' char1, char2,
//! char4), fitted with the correspondences their annotations give, by the project's
//! mannequin and by artist-made humanoids. Overlays go to `target/test-output/`.

use crate::common::{AnnotatedFit, asset_dir, fit_annotated, load, output_dir, testdata};
use bevy_picture_character::{
    core::{
        FitOptions, FittedCharacter, StageTimings, annotation::BodyPoints,
        deform::skin::SkinEnergy, mask::CoverageMask, metrics::FitFigures, overlay::draw_overlay,
        template::TemplateModel,
    },
    defaults::paths,
};
use std::path::Path;

/// One fit's figures.
#[derive(Debug)]
struct Figures {
    iou: f64,
    bound_iou: f64,
    folded: f64,
    inside: f64,
    joint_error: f64,
    timings: StageTimings,
}

/// Fits `template` to one AnimatedDrawings character and measures the fit.
fn fit_drawing(
    template: &TemplateModel,
    character: &Path,
    label: &str,
    options: FitOptions,
) -> Figures {
    let AnnotatedFit {
        picture,
        mask,
        joints,
        fitted,
    } = fit_annotated(template, character, options).unwrap_or_else(|e| panic!("{label}: {e}"));
    draw_overlay(&picture, &fitted, Some(&joints))
        .save(output_dir().join(format!("fit_{label}.png")))
        .expect("save the overlay");
    measure(&fitted, &mask, &joints)
}

fn measure(fitted: &FittedCharacter, mask: &CoverageMask, joints: &BodyPoints) -> Figures {
    let figures = FitFigures::measure(fitted, mask, Some(joints));
    Figures {
        iou: figures.iou,
        bound_iou: figures.bound_iou,
        folded: figures.folded_fraction,
        inside: figures.joints_inside.expect("a humanoid"),
        joint_error: figures.joint_error.expect("annotated joints"),
        timings: fitted.timings,
    }
}

fn report(label: &str, f: &Figures) {
    eprintln!(
        "{label}: IoU {:.4} (bound {:.4}), folded {:.2}%, joints inside {:.0}%, joint error {:.2}% of height; {:.0} ms, of which skin {:.0} ms (dev profile)",
        f.iou,
        f.bound_iou,
        f.folded * 100.0,
        f.inside * 100.0,
        f.joint_error * 100.0,
        f.timings.total,
        f.timings.factor
    );
}

/// Issue 3's targets: IoU at least `iou` (0.95 on char1, 0.90 on the thin-limbed char2
/// and char4) and within 0.03 of the bound IoU, at most 2% folded, every joint inside the
/// mask and at most 6% joint error.
fn check(label: &str, f: &Figures, iou: f64, failures: &mut Vec<String>) {
    let mut fail = |ok: bool, what: String| {
        if !ok {
            failures.push(format!("{label}: {what}"));
        }
    };
    fail(f.iou >= iou, format!("IoU {:.4} < {iou}", f.iou));
    fail(
        f.iou >= f.bound_iou - 0.03,
        format!(
            "IoU {:.4} more than 0.03 below the bound {:.4}",
            f.iou, f.bound_iou
        ),
    );
    fail(f.folded <= 0.02, format!("{:.2}% folded", f.folded * 100.0));
    fail(
        f.inside == 1.0,
        format!("{:.0}% of joints inside", f.inside * 100.0),
    );
    fail(
        f.joint_error <= 0.06,
        format!("joint error {:.2}%", f.joint_error * 100.0),
    );
}

#[test]
fn templates_fit_real_drawings_from_their_annotations() {
    let Some(data) = testdata("templates_fit_real_drawings_from_their_annotations") else {
        return;
    };
    let drawings = data.join("characters/animated-drawings");
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let quaternius = load(&data.join("gltf/cc0-humanoids/quaternius_ual2_mannequin_female.glb"));
    // The project's mannequin and the artist-made one in 59 separate pieces.
    let cases = [
        ("mannequin", &mannequin, "char1", 0.95),
        ("mannequin", &mannequin, "char2", 0.90),
        ("mannequin", &mannequin, "char4", 0.90),
        ("quaternius", &quaternius, "char1", 0.95),
        ("quaternius", &quaternius, "char2", 0.90),
        ("quaternius", &quaternius, "char4", 0.90),
    ];
    let mut failures = Vec::new();
    for (name, template, character, iou) in cases {
        let label = format!("{name}_{character}");
        let figures = fit_drawing(
            template,
            &drawings.join(character),
            &label,
            FitOptions::default(),
        );
        report(&label, &figures);
        check(&label, &figures, iou, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_mannequin_fits_the_projects_own_drawings() {
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let mut failures = Vec::new();
    for character in paths::CHARACTERS {
        let label = format!("mannequin_{}", character.rsplit('/').next().unwrap());
        let figures = fit_drawing(
            &mannequin,
            &asset_dir().join(character),
            &label,
            FitOptions::default(),
        );
        report(&label, &figures);
        check(&label, &figures, 0.95, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn other_humanoid_templates_fit_a_real_drawing() {
    let Some(data) = testdata("other_humanoid_templates_fit_a_real_drawing") else {
        return;
    };
    let character = data.join("characters/animated-drawings/char1");
    for file in [
        "khronos/RiggedFigure.glb",
        "khronos/CesiumMan.glb",
        "cc0-humanoids/quaternius_ubc_superhero_male.glb",
        "cc0-humanoids/kaykit_adventurers_rogue_body.glb",
    ] {
        let template = load(&data.join("gltf").join(file));
        let name = file.rsplit('/').next().unwrap().trim_end_matches(".glb");
        let figures = fit_drawing(
            &template,
            &character,
            &format!("{name}_char1"),
            FitOptions::default(),
        );
        report(&format!("{name}_char1"), &figures);
        // Reported in issue 3's note; here only what any humanoid must manage.
        assert!(figures.iou > 0.85, "{name}: IoU {}", figures.iou);
        assert!(
            figures.joint_error < 0.1,
            "{name}: joint error {}",
            figures.joint_error
        );
    }
}

/// The skin fit's energies side by side on the real drawings (issue 3 asks which fits them
/// best): every one must give a whole fit; the figures go to the note.
#[test]
fn skin_energies_compared_on_real_drawings() {
    let Some(data) = testdata("skin_energies_compared_on_real_drawings") else {
        return;
    };
    let drawings = data.join("characters/animated-drawings");
    let templates = [
        ("mannequin", load(&asset_dir().join(paths::MANNEQUIN))),
        (
            "quaternius",
            load(&data.join("gltf/cc0-humanoids/quaternius_ual2_mannequin_female.glb")),
        ),
    ];
    for energy in SkinEnergy::ALL {
        let mut total = (0.0, 0.0);
        for (name, template) in &templates {
            for character in ["char1", "char2", "char4"] {
                let label = format!("{name}_{character}_{}", energy.name());
                let figures = fit_drawing(
                    template,
                    &drawings.join(character),
                    &label,
                    FitOptions {
                        energy,
                        ..FitOptions::default()
                    },
                );
                report(&label, &figures);
                assert!(figures.iou > 0.8, "{label}: IoU {}", figures.iou);
                total.0 += figures.iou / 6.0;
                total.1 += figures.folded / 6.0;
            }
        }
        eprintln!(
            "{}: mean IoU {:.4}, mean folded {:.2}%",
            energy.name(),
            total.0,
            total.1 * 100.0
        );
    }
}
