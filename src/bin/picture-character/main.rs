//! `picture-character`: the fitting pipeline from the command line, for any engine that reads
//! glTF. `fit` turns a picture and a template into a rigged, textured `.glb` (with retargeted
//! motions, a JSON report of the fit's figures and timings); `retarget` adds a motion to such
//! a file (or any skinned `.glb`); `compose` writes a project's whole scene (character,
//! props, the room and its camera) as one `.glb`; `render` draws a character file on a
//! lit stage to PNG frames; `inspect` shows a template's or a BVH file's skeleton and the joint
//! map between the two.
//!
//! Exit codes: 0 success, 1 a failed input (the error on stderr names the file), 2 a usage
//! error. Outputs are written atomically, and an existing one is replaced only with `--force`.

use bevy_picture_character::{
    core::{
        CorrespondenceSource, FitOptions, MaskSource,
        atomic_file::{Existing, write_atomically},
        body::humanoid::Humanoid,
        deform::depth::DepthRule,
        subdivide::subdivide,
        template::{Skeleton, TemplateModel, TemplateOptions, load_template},
    },
    export::model::add_motion,
    motion::{
        bvh::{Motion, MotionOptions},
        mapping::{JointMapOverrides, map_joints},
    },
};
use clap::{Arg, ArgAction, ArgGroup, ArgMatches, Command, value_parser};
use fit::{Drawing, Outputs, Shared, fit_batch, fit_drawing, summary_table};
use render::{RenderJob, render};
use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod compose;
mod fit;
mod render;

/// Why the tool stopped.
enum Failure {
    /// An input could not be used: a file missing or malformed, a fit that failed.
    Input(String),
    /// The command line asks for something the tool cannot do.
    Usage(String),
}

/// A failed input, named by its file.
fn failed(path: &Path, error: impl Display) -> Failure {
    Failure::Input(format!("{}: {error}", path.display()))
}

fn main() -> ExitCode {
    let matches = match command().try_get_matches() {
        Ok(matches) => matches,
        Err(error) => {
            // `--help` and `--version` print to stdout and succeed; the rest are usage errors.
            let _ = error.print();
            return if error.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result = match matches.subcommand() {
        Some(("fit", arguments)) => fit_command(arguments),
        Some(("retarget", arguments)) => retarget_command(arguments),
        Some(("inspect", arguments)) => inspect_command(arguments),
        Some(("render", arguments)) => render_command(arguments),
        Some(("compose", arguments)) => compose_command(arguments),
        _ => unreachable!("clap requires a subcommand"),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
        Err(Failure::Usage(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
    }
}

/// The `--force` switch: replace outputs that exist.
fn force(help: &'static str) -> Arg {
    Arg::new("force")
        .long("force")
        .action(ArgAction::SetTrue)
        .help(help)
}

fn command() -> Command {
    let path = |name: &'static str, help: &'static str| {
        Arg::new(name)
            .long(name)
            .value_name("PATH")
            .value_parser(value_parser!(PathBuf))
            .help(help)
    };
    Command::new("picture-character")
        .about("Turn a character in a picture into a rigged, textured 3D character (.glb)")
        .version(env!("CARGO_PKG_VERSION"))
        .subcommand_required(true)
        .subcommand(
            Command::new("fit")
                .about("Fit a template to the character in a picture and write it as .glb")
                .arg(path("picture", "The picture (PNG or JPEG)"))
                .arg(path(
                    "drawings",
                    "Instead of one picture, a folder of drawing folders (each with texture.png, \
                     char_cfg.yaml and mask.png, as AnimatedDrawings lays them out), fitted in \
                     parallel to OUT/<name>.glb and OUT/<name>.json",
                ))
                .group(
                    ArgGroup::new("input")
                        .args(["picture", "drawings"])
                        .required(true),
                )
                .arg(path(
                    "mask",
                    "A grey mask of the character (white inside), or `auto` to find the character \
                     from the picture's background; without it, the picture's alpha",
                ))
                .arg(path("template", "The template character (.glb or .gltf)").required(true))
                .arg(path(
                    "joints",
                    "The character's joints in AnimatedDrawings' char_cfg.yaml: the template is \
                     posed to them and the correspondences come from them",
                ))
                .arg(path(
                    "correspondences",
                    "Correspondences in RON (template vertex or landmark to picture point); with \
                     --joints, in place of those found from them, on the template posed to them",
                ))
                .arg(
                    Arg::new("auto")
                        .long("auto")
                        .action(ArgAction::SetTrue)
                        .conflicts_with("joints")
                        .help(
                            "Find the character's joints in its outline and fit to them (the \
                             default without --joints or --correspondences); with \
                             --correspondences, those on the template posed to them",
                        ),
                )
                .group(
                    ArgGroup::new("correspond")
                        .args(["joints", "correspondences", "auto"])
                        .multiple(true)
                        .conflicts_with("drawings"),
                )
                .arg(
                    Arg::new("depth")
                        .long("depth")
                        .value_parser(DepthRule::ALL.map(DepthRule::name))
                        .default_value(DepthRule::default().name())
                        .help(
                            "How deep each part is made: by what it is (limbs round, feet in \
                             the template's proportions, hands with their arms, head and trunk \
                             bounded), or by its width ratio as the paper's §4.4",
                        ),
                )
                .arg(
                    Arg::new("subdivide")
                        .long("subdivide")
                        .value_name("PARTS")
                        .value_parser(value_parser!(u32).range(1..=8))
                        .default_value("1")
                        .help(
                            "Split each of the template's edges into PARTS before fitting (about \
                             PARTS² times the vertices): a coarse template's skin then follows \
                             the outline more finely",
                        ),
                )
                .arg(
                    path(
                        "motion",
                        "A BVH motion to retarget onto the character (repeatable)",
                    )
                    .action(ArgAction::Append),
                )
                .arg(
                    path(
                        "out",
                        "Where to write the character (.glb), or with --drawings the folder",
                    )
                    .required(true),
                )
                .arg(path(
                    "report",
                    "Where to write the fit's figures and timings (JSON)",
                ))
                .arg(path(
                    "dump-problem",
                    "A folder for the skin fit's problem, for other solvers: the projected mesh \
                     (mesh.obj, pixels) and the pinned vertices with their targets \
                     (constraints.json)",
                ))
                .arg(force("Replace output files that exist")),
        )
        .subcommand(
            Command::new("retarget")
                .about("Add a motion to a character file (.glb) as a glTF animation")
                .arg(path("motion", "The BVH motion").required(true))
                .arg(
                    path(
                        "character",
                        "The character (a skinned .glb, as `fit` writes it or any other)",
                    )
                    .required(true),
                )
                .arg(
                    path("out", "Where to write the character with the motion (.glb)")
                        .required(true),
                )
                .arg(force("Replace the output file if it exists")),
        )
        .subcommand(
            Command::new("render")
                .about("Render a character file (.glb) on a lit stage to PNG frames")
                .arg(path("character", "The character (.glb), as `fit` writes it").required(true))
                .arg(path(
                    "motion",
                    "A BVH motion to play (without it, frames play the file's first animation)",
                ))
                .arg(path("out", "The folder for the frames").required(true))
                .arg(
                    Arg::new("frames")
                        .long("frames")
                        .value_name("N")
                        .default_value("1")
                        .value_parser(value_parser!(u32).range(1..=100_000))
                        .help("How many frames, 30 a second"),
                )
                .arg(
                    Arg::new("turntable")
                        .long("turntable")
                        .action(ArgAction::SetTrue)
                        .conflicts_with("frames")
                        .help("Four views instead: front, three-quarter, side and back"),
                )
                .arg(
                    Arg::new("size")
                        .long("size")
                        .value_name("WIDTHxHEIGHT")
                        .default_value("640x800")
                        .help("The frames' size in pixels"),
                )
                .arg(force("Replace frames that exist")),
        )
        .subcommand(
            Command::new("compose")
                .about(
                    "Fit a project's character and props and write its whole scene as one .glb: \
                     with the project's backdrop, the room and the camera that sees it as drawn",
                )
                .arg(
                    Arg::new("project")
                        .value_name("PROJECT")
                        .required(true)
                        .value_parser(value_parser!(PathBuf))
                        .help("The project (.picchar.ron), as the plugin and the editor read it"),
                )
                .arg(path(
                    "assets",
                    "The asset folder the project's paths stay inside (default: the nearest \
                     folder above the project named `assets`, or the project's own)",
                ))
                .arg(path("out", "Where to write the scene (.glb)").required(true))
                .arg(force("Replace the output file if it exists")),
        )
        .subcommand(
            Command::new("inspect")
                .about("Show a template's or a BVH file's skeleton, or the joint map between two")
                .arg(
                    Arg::new("file")
                        .value_name("FILE")
                        .required(true)
                        .value_parser(value_parser!(PathBuf))
                        .help("A template (.glb, .gltf) or a motion (.bvh)"),
                )
                .arg(path(
                    "against",
                    "A second file: show how the motion's joints map onto the template's",
                )),
        )
}

/// `compose`: the project's scene as one `.glb`.
fn compose_command(arguments: &ArgMatches) -> Result<(), Failure> {
    let path = |name: &str| arguments.get_one::<PathBuf>(name).cloned();
    compose::compose(
        &path("project").expect("required"),
        path("assets"),
        &path("out").expect("required"),
        arguments.get_flag("force"),
    )
}

/// `retarget`: the character file with the motion added, named after the motion's file.
fn retarget_command(arguments: &ArgMatches) -> Result<(), Failure> {
    let path = |name: &str| {
        arguments
            .get_one::<PathBuf>(name)
            .cloned()
            .expect("a required argument")
    };
    let (motion_path, character, out) = (path("motion"), path("character"), path("out"));
    if out.exists() && !arguments.get_flag("force") {
        return Err(failed(&out, "exists; pass --force to replace it"));
    }
    let motion = Motion::load(&motion_path, &MotionOptions::default())
        .map_err(|e| failed(&motion_path, e))?;
    let bytes = std::fs::read(&character).map_err(|e| failed(&character, e))?;
    let shown = character.display().to_string();
    let extended = add_motion(&bytes, &shown, &file_stem(&motion_path), &motion)
        .map_err(|e| failed(&character, e))?;
    write_output(&out, &extended, arguments.get_flag("force"))?;
    println!(
        "{}: {} with the motion `{}` ({:.1} s)",
        out.display(),
        shown,
        file_stem(&motion_path),
        motion.duration()
    );
    Ok(())
}

fn fit_command(arguments: &ArgMatches) -> Result<(), Failure> {
    let path = |name: &str| arguments.get_one::<PathBuf>(name).cloned();
    let out = path("out").expect("required");
    let force = arguments.get_flag("force");
    let drawing = match path("picture") {
        Some(picture) => {
            let correspondences = match (path("joints"), path("correspondences")) {
                (Some(joints), Some(pairs)) => CorrespondenceSource::Posed { joints, pairs },
                (Some(joints), None) => CorrespondenceSource::Joints(joints),
                (None, Some(pairs)) if arguments.get_flag("auto") => {
                    CorrespondenceSource::AutomaticPosed { pairs }
                }
                (None, Some(pairs)) => CorrespondenceSource::Pairs(pairs),
                // `--auto`, or nothing said: the joints found in the outline.
                (None, None) => CorrespondenceSource::Automatic,
            };
            let mask = match path("mask") {
                // `--mask auto`: estimated from the picture's background.
                Some(mask) if mask.as_os_str() == "auto" => MaskSource::Automatic,
                Some(mask) => MaskSource::Image(mask),
                None => MaskSource::Alpha,
            };
            Some(Drawing {
                picture,
                mask,
                correspondences,
            })
        }
        None => None,
    };
    let outputs = Outputs {
        glb: out.clone(),
        report: path("report"),
        problem: path("dump-problem"),
        force,
    };
    if drawing.is_some() {
        // Refuse to overwrite before loading anything.
        outputs.check()?;
    }
    let template_path = path("template").expect("required");
    let template = load_template(&template_path, &TemplateOptions::default())
        .map_err(|e| failed(&template_path, e))?;
    let template = match *arguments.get_one::<u32>("subdivide").expect("defaulted") {
        1 => template,
        parts => subdivide(&template, parts),
    };
    let motions = arguments
        .get_many::<PathBuf>("motion")
        .into_iter()
        .flatten()
        .map(|m| {
            Motion::load(m, &MotionOptions::default())
                .map(|motion| (m.clone(), motion))
                .map_err(|e| failed(m, e))
        })
        .collect::<Result<_, _>>()?;
    let depth = arguments.get_one::<String>("depth").expect("defaulted");
    let options = FitOptions {
        depth: DepthRule::ALL
            .into_iter()
            .find(|rule| rule.name() == depth)
            .expect("one of the rules' names"),
        ..FitOptions::default()
    };
    let shared = Shared {
        template,
        motions,
        options,
    };
    let Some(drawing) = drawing else {
        let folder = path("drawings").expect("a picture or drawings");
        let results = fit_batch(&folder, &shared, &out, force)?;
        print!("{}", summary_table(&results));
        let failures = results.iter().filter(|(_, r)| r.is_err()).count();
        return if failures == 0 {
            Ok(())
        } else {
            Err(Failure::Input(format!(
                "{failures} of {} drawings failed",
                results.len()
            )))
        };
    };
    let summary = fit_drawing(&drawing, &shared, &outputs)?;
    println!(
        "{}: IoU {:.4}, {:.2}% folded, {} vertices, {} motions, fitted in {:.0} ms",
        out.display(),
        summary.iou,
        summary.folded_fraction * 100.0,
        summary.vertices,
        shared.motions.len(),
        summary.milliseconds
    );
    Ok(())
}

fn render_command(arguments: &ArgMatches) -> Result<(), Failure> {
    let size = arguments.get_one::<String>("size").expect("defaulted");
    let size = size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .filter(|&(w, h)| (16..=8192).contains(&w) && (16..=8192).contains(&h))
        .ok_or_else(|| {
            Failure::Usage(format!(
                "--size {size}: give WIDTHxHEIGHT, each 16 to 8192 pixels"
            ))
        })?;
    let job = RenderJob {
        character: arguments
            .get_one::<PathBuf>("character")
            .expect("required")
            .clone(),
        motion: arguments.get_one::<PathBuf>("motion").cloned(),
        out: arguments
            .get_one::<PathBuf>("out")
            .expect("required")
            .clone(),
        frames: *arguments.get_one::<u32>("frames").expect("defaulted"),
        turntable: arguments.get_flag("turntable"),
        size,
        force: arguments.get_flag("force"),
    };
    let written = render(&job)?;
    println!("{} frames in {}", written.len(), job.out.display());
    Ok(())
}

fn inspect_command(arguments: &ArgMatches) -> Result<(), Failure> {
    let file = arguments.get_one::<PathBuf>("file").expect("required");
    let first = Skeletal::load(file)?;
    let Some(other) = arguments.get_one::<PathBuf>("against") else {
        print!("{}", first.describe());
        return Ok(());
    };
    let second = Skeletal::load(other)?;
    let (motion, template, template_path) = match (&first, &second) {
        (Skeletal::Motion(m), Skeletal::Template(t)) => (m, t, other),
        (Skeletal::Template(t), Skeletal::Motion(m)) => (m, t, file),
        _ => {
            return Err(Failure::Usage(
                "--against maps a motion (.bvh) onto a template (.glb): give one of each".into(),
            ));
        }
    };
    let skeleton = template
        .skeleton
        .as_ref()
        .ok_or_else(|| failed(template_path, "the template has no skeleton"))?;
    let map = map_joints(
        &motion.skeleton(),
        skeleton,
        template.skin.as_ref(),
        &JointMapOverrides::default(),
    )
    .map_err(|e| failed(template_path, e))?;
    print!("{}", map.table(&motion.skeleton(), skeleton));
    Ok(())
}

/// A file with a skeleton: a template or a motion.
enum Skeletal {
    Template(TemplateModel),
    Motion(Motion),
}

impl Skeletal {
    fn load(path: &Path) -> Result<Skeletal, Failure> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("bvh") => Motion::load(path, &MotionOptions::default())
                .map(Skeletal::Motion)
                .map_err(|e| failed(path, e)),
            Some("glb" | "gltf") => load_template(path, &TemplateOptions::default())
                .map(Skeletal::Template)
                .map_err(|e| failed(path, e)),
            _ => Err(Failure::Usage(format!(
                "{}: not a template (.glb, .gltf) or a motion (.bvh)",
                path.display()
            ))),
        }
    }

    fn describe(&self) -> String {
        match self {
            Skeletal::Template(template) => {
                let mut text = format!(
                    "template: {} vertices, {} triangles\n",
                    template.mesh.positions.len(),
                    template.mesh.triangles.len()
                );
                match &template.skeleton {
                    Some(skeleton) => {
                        let humanoid = Humanoid::classify(skeleton, template.skin.as_ref()).ok();
                        text += &joint_tree(skeleton, humanoid.as_ref());
                    }
                    None => text += "no skeleton: a rigid template\n",
                }
                text
            }
            Skeletal::Motion(motion) => {
                let skeleton = motion.skeleton();
                let humanoid = Humanoid::classify(&skeleton, None).ok();
                format!(
                    "motion: {} frames at {:.1} fps, {:.2} s\n{}",
                    motion.frame_count(),
                    1.0 / motion.frame_time,
                    motion.duration(),
                    joint_tree(&skeleton, humanoid.as_ref())
                )
            }
        }
    }
}

/// The joints indented by depth, each with the body part it was recognised as.
fn joint_tree(skeleton: &Skeleton, humanoid: Option<&Humanoid>) -> String {
    let parts = humanoid.map(|h| h.parts()).unwrap_or_default();
    let mut text = format!("{} joints:\n", skeleton.joints.len());
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let part = parts
            .iter()
            .find(|&&(_, pj)| pj == j)
            .map(|(part, _)| format!("  ({part:?})"))
            .unwrap_or_default();
        text += &format!(
            "{}{}{part}\n",
            "  ".repeat(skeleton.depth(j) + 1),
            joint.name
        );
    }
    text
}

fn file_stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "character".into())
}

/// Writes an output whole or not at all; an existing file is replaced only where the
/// user said `--force` (checked before any work, and again here: a file made meanwhile is
/// not replaced either).
fn write_output(path: &Path, bytes: &[u8], force: bool) -> Result<(), Failure> {
    let existing = if force {
        Existing::Replace
    } else {
        Existing::Keep
    };
    write_atomically(path, bytes, existing).map_err(|e| match e.kind() {
        std::io::ErrorKind::AlreadyExists => failed(path, "exists; pass --force to replace it"),
        _ => failed(path, e),
    })
}
