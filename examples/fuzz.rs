//! Fuzzes the crate's readers: `cargo run --release --example fuzz -- --cases 100000`.
//!
//! Options: `--cases N` per format (1000), `--first N` (the first case's number, 0),
//! `--format NAME` (one of bvh, glb, gltf, picture, annotation, correspondences, project,
//! retarget; all by default), `--keep` (failures saved as regression cases under
//! `tests/fuzz-regressions/`), `--seconds S` (each case's time limit, 5), `--write FILE`
//! (case `--first` of `--format` written to FILE, not run: for a case that ended the
//! process). Seeds are the
//! files under `assets/` and, where `PICCHAR_TESTDATA` names it, the test data. Prints each
//! format's figures: cases, clean answers (read, refused), failures, the slowest case and
//! the most a case allocated.

use bevy_picture_character::fuzz::{
    self, BoundedAllocator, Case, CaseLimits, Format, ReaderContext,
};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

#[global_allocator]
static ALLOCATOR: BoundedAllocator = BoundedAllocator;

struct Options {
    cases: u64,
    first: u64,
    formats: Vec<Format>,
    keep: bool,
    write: Option<PathBuf>,
    limits: CaseLimits,
}

fn options() -> Result<Options, String> {
    let mut options = Options {
        cases: 1000,
        first: 0,
        formats: Format::ALL.to_vec(),
        keep: false,
        write: None,
        limits: CaseLimits {
            time: Duration::from_secs(5),
            ..CaseLimits::default()
        },
    };
    let mut arguments = std::env::args().skip(1);
    while let Some(argument) = arguments.next() {
        let mut value = || arguments.next().ok_or(format!("{argument} needs a value"));
        let number = |text: String| text.parse::<u64>().map_err(|e| format!("{text}: {e}"));
        match argument.as_str() {
            "--cases" => options.cases = number(value()?)?,
            "--first" => options.first = number(value()?)?,
            "--seconds" => options.limits.time = Duration::from_secs(number(value()?)?),
            "--format" => {
                let name = value()?;
                options.formats =
                    vec![Format::from_name(&name).ok_or(format!("no format `{name}`"))?];
            }
            "--keep" => options.keep = true,
            "--write" => options.write = Some(PathBuf::from(value()?)),
            other => return Err(format!("unknown option `{other}`; see the example's docs")),
        }
    }
    Ok(options)
}

/// `format`'s seeds in `folders`; an error where there are none to mutate.
fn seeds(format: Format, folders: &[PathBuf]) -> Result<Vec<fuzz::Seed>, String> {
    let seeds = fuzz::seeds(format, folders);
    if seeds.is_empty() {
        return Err(format!("{}: no seeds found in {folders:?}", format.name()));
    }
    Ok(seeds)
}

fn main() -> ExitCode {
    let options = match options() {
        Ok(options) => options,
        Err(message) => {
            eprintln!("fuzz: {message}");
            return ExitCode::from(2);
        }
    };
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut folders = vec![root.join("assets")];
    folders.extend(std::env::var_os("PICCHAR_TESTDATA").map(PathBuf::from));
    let regressions = root.join("tests/fuzz-regressions");
    if let Some(file) = &options.write {
        let [format] = options.formats[..] else {
            eprintln!("fuzz: --write makes one format's case: give --format");
            return ExitCode::from(2);
        };
        let seeds = match seeds(format, &folders) {
            Ok(seeds) => seeds,
            Err(message) => {
                eprintln!("fuzz: {message}");
                return ExitCode::FAILURE;
            }
        };
        let case = Case::made(format, &seeds, options.first);
        return match std::fs::write(file, &case.bytes) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("fuzz: {}: {e}", file.display());
                ExitCode::FAILURE
            }
        };
    }
    let mut failed = false;
    // Each format on a thread of its own (its cases one after another, each under guard).
    let runs: Vec<_> = options
        .formats
        .iter()
        .map(|&format| {
            let (folders, limits) = (folders.clone(), options.limits);
            let numbers = options.first..options.first + options.cases;
            std::thread::spawn(move || {
                let scratch = std::env::temp_dir().join(format!(
                    "picchar-fuzz-{}-{}",
                    format.name(),
                    std::process::id()
                ));
                let context = Arc::new(ReaderContext::new(&folders[0], scratch)?);
                let seeds = seeds(format, &folders)?;
                let start = Instant::now();
                let mut told = 0;
                let figures = fuzz::run(format, &seeds, numbers, &context, limits, |figures| {
                    // A failure is told as it is found, so a long run can be watched.
                    if let Some((case, what)) = figures.failures.last()
                        && figures.failures.len() > told
                    {
                        told = figures.failures.len();
                        eprintln!("{} (from {}): {what}", case.name, case.seed);
                    }
                    if figures.cases % 10_000 == 0 {
                        eprintln!(
                            "{}: {} cases, {} failures, {:.0} s",
                            format.name(),
                            figures.cases,
                            figures.failures.len(),
                            start.elapsed().as_secs_f64()
                        );
                    }
                });
                Ok::<_, String>((format, figures, start.elapsed()))
            })
        })
        .collect();
    println!(
        "format           cases     read  refused  failures  slowest (case)          peak MiB  seconds"
    );
    for run in runs {
        let (format, figures, elapsed) = match run.join() {
            Ok(Ok(done)) => done,
            Ok(Err(message)) => {
                eprintln!("fuzz: {message}");
                failed = true;
                continue;
            }
            Err(_) => {
                eprintln!("fuzz: a format's run panicked outside its cases");
                failed = true;
                continue;
            }
        };
        println!(
            "{:<15} {:>6} {:>8} {:>8} {:>9}  {:>7.3} s ({:<14}) {:>8.1} {:>8.1}",
            format.name(),
            figures.cases,
            figures.read,
            figures.refused,
            figures.failures.len(),
            figures.slowest.1.as_secs_f64(),
            figures.slowest.0,
            figures.peak_bytes as f64 / (1 << 20) as f64,
            elapsed.as_secs_f64(),
        );
        for (case, what) in &figures.failures {
            failed = true;
            println!("  {} (from {}): {what}", case.name, case.seed);
            if options.keep {
                match fuzz::keep_regression(&regressions, case) {
                    Ok(path) => println!("    kept as {}", path.display()),
                    Err(e) => println!("    could not keep it: {e}"),
                }
            }
        }
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
