//! The fuzzing harness of the crate's readers (issue 24): every format a user or a modder
//! can hand the crate ([`Format`]), mutated from the real files ([`mutate`]) and read as the
//! tool and the plugin read it, each case under guard ([`guard`]: its panics caught, its
//! time and memory bounded). A reader must answer every case with what it read or an error
//! that says what is wrong; a panic, a hang, an allocation over the limit, an empty error
//! or a file read from outside its folder is a failure.
//!
//! Case `n` of a format is made from its number alone (the seed is chosen and mutated by a
//! generator seeded with it), so a failure found in a long run is made again by its number;
//! failures are kept as regression cases, files that `cargo test` reads again.
//!
//! Behind the `fuzzing` feature, for the project's own checks: `cargo test` runs a few
//! hundred cases per format, `cargo run --release --example fuzz -- --cases 100000` many.

pub mod formats;
pub mod guard;
pub mod mutate;

pub use formats::{Answer, Format, ReaderContext, Seed, Wrong, seeds};
pub use guard::{BoundedAllocator, Guarded, run_guarded};

use crate::core::template::{TemplateOptions, load_template};
use crate::motion::bvh::{Motion, MotionOptions};
use fastrand::Rng;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// What each case may take: far more than any reader needs for the real files, far less
/// than the gigabytes a reader that believes a file's claims would ask for.
#[derive(Clone, Copy, Debug)]
pub struct CaseLimits {
    pub memory: usize,
    pub time: Duration,
}

impl Default for CaseLimits {
    fn default() -> Self {
        CaseLimits {
            memory: 1 << 30,
            time: Duration::from_secs(10),
        }
    }
}

impl ReaderContext {
    /// The context with the project's mannequin and walk (in `asset_folder`), and
    /// `scratch` for the cases that are files.
    pub fn new(asset_folder: &Path, scratch: PathBuf) -> Result<ReaderContext, String> {
        let template = load_template(
            &asset_folder.join("templates/mannequin.glb"),
            &TemplateOptions::default(),
        )
        .map_err(|e| e.to_string())?;
        let motion = Motion::load(
            &asset_folder.join("motions/walk.bvh"),
            &MotionOptions::default(),
        )
        .map_err(|e| e.to_string())?;
        std::fs::create_dir_all(&scratch).map_err(|e| e.to_string())?;
        Ok(ReaderContext {
            template: Arc::new(template),
            motion: Arc::new(motion),
            folder: scratch,
        })
    }
}

impl Drop for ReaderContext {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.folder);
    }
}

/// One case of a format: made from the number, or read from a file.
#[derive(Clone, Debug)]
pub struct Case {
    pub format: Format,
    pub name: String,
    /// The real file it was made from, where it was.
    pub seed: String,
    pub bytes: Vec<u8>,
    /// Whether its URI leaves its folder, so that it must be refused.
    pub escaping: bool,
}

impl Case {
    /// Case `number` of `format`, from `seeds` (at least one).
    pub fn made(format: Format, seeds: &[Seed], number: u64) -> Case {
        let mut rng = Rng::with_seed(number ^ ((format as u64) << 56));
        let seed = &seeds[rng.usize(..seeds.len())];
        let other = &seeds[rng.usize(..seeds.len())];
        let bytes = mutate::mutate(&seed.bytes, &other.bytes, format.layout(), &mut rng);
        let (bytes, escaping) = match format {
            Format::Gltf => formats::with_escaping_uri(bytes, &mut rng),
            _ => (bytes, false),
        };
        Case {
            format,
            name: format!("{}-{number}", format.name()),
            seed: seed.name.clone(),
            bytes,
            escaping,
        }
    }
}

/// How a case went.
#[derive(Debug)]
pub enum Outcome {
    /// A clean answer, in `time`, with at most `peak_bytes` allocated at once.
    Clean {
        answer: Answer,
        time: Duration,
        peak_bytes: usize,
    },
    /// A failure, said in words.
    Failed(String),
}

/// Runs `case` under guard.
pub fn run_case(case: &Case, context: &Arc<ReaderContext>, limits: CaseLimits) -> Outcome {
    let (format, bytes, escaping) = (case.format, case.bytes.clone(), case.escaping);
    let context = Arc::clone(context);
    let guarded = run_guarded(&case.name, limits.memory, limits.time, move || {
        formats::read(format, &bytes, escaping, &context)
    });
    match guarded {
        Guarded::Returned {
            value: Ok(answer),
            time,
            peak_bytes,
        } => Outcome::Clean {
            answer,
            time,
            peak_bytes,
        },
        Guarded::Returned {
            value: Err(Wrong(what)),
            ..
        } => Outcome::Failed(what),
        Guarded::Panicked(message) => Outcome::Failed(format!("panicked: {message}")),
        Guarded::PanickedInside(message) => {
            Outcome::Failed(format!("panicked inside, and was caught there: {message}"))
        }
        Guarded::TimedOut => Outcome::Failed(format!("still running after {:?}", limits.time)),
        Guarded::NotStarted(error) => Outcome::Failed(format!("could not start: {error}")),
    }
}

/// A run's figures for one format.
#[derive(Debug, Default)]
pub struct Figures {
    pub cases: u64,
    pub read: u64,
    pub refused: u64,
    /// The failed cases, each with what went wrong.
    pub failures: Vec<(Case, String)>,
    /// The slowest case and its time.
    pub slowest: (String, Duration),
    /// The most a case allocated at once.
    pub peak_bytes: usize,
}

impl Figures {
    pub fn add(&mut self, case: &Case, outcome: Outcome) {
        self.cases += 1;
        match outcome {
            Outcome::Clean {
                answer,
                time,
                peak_bytes,
            } => {
                match answer {
                    Answer::Read(_) => self.read += 1,
                    Answer::Refused(_) => self.refused += 1,
                }
                if time > self.slowest.1 {
                    self.slowest = (case.name.clone(), time);
                }
                self.peak_bytes = self.peak_bytes.max(peak_bytes);
            }
            Outcome::Failed(what) => self.failures.push((case.clone(), what)),
        }
    }
}

/// Runs cases `numbers` of `format` from `seeds`, calling `progress` after each.
pub fn run(
    format: Format,
    seeds: &[Seed],
    numbers: std::ops::Range<u64>,
    context: &Arc<ReaderContext>,
    limits: CaseLimits,
    mut progress: impl FnMut(&Figures),
) -> Figures {
    let mut figures = Figures::default();
    for number in numbers {
        let case = Case::made(format, seeds, number);
        let outcome = run_case(&case, context, limits);
        figures.add(&case, outcome);
        progress(&figures);
    }
    figures
}

/// The regression cases kept in `folder`: `folder/<format>/<name>`, each a case's input.
pub fn regression_cases(folder: &Path) -> Vec<Case> {
    let mut cases = Vec::new();
    for format in Format::ALL {
        let Ok(entries) = std::fs::read_dir(folder.join(format.name())) else {
            continue;
        };
        let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
        paths.sort();
        for path in paths {
            if let Ok(bytes) = std::fs::read(&path) {
                let name = path.file_name().unwrap().to_string_lossy().into_owned();
                cases.push(Case {
                    format,
                    escaping: name.contains("escaping"),
                    seed: path.display().to_string(),
                    name,
                    bytes,
                });
            }
        }
    }
    cases
}

/// Keeps a failed case in `folder` as a regression case (named `escaping` where its URI
/// leaves its folder, so it is read again as one that must be refused).
pub fn keep_regression(folder: &Path, case: &Case) -> std::io::Result<PathBuf> {
    let dir = folder.join(case.format.name());
    std::fs::create_dir_all(&dir)?;
    let suffix = if case.escaping { "-escaping" } else { "" };
    let path = dir.join(format!("{}{suffix}", case.name));
    std::fs::write(&path, &case.bytes)?;
    Ok(path)
}
