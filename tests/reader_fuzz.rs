//! Every reader against hostile files (issue 24): cases mutated from the real files (the
//! project's assets and, where `PICCHAR_TESTDATA` is set, the test data), the regression
//! cases kept from earlier runs, and random bytes. Each must get what it holds or an error
//! that says what is wrong; a panic, a hang, an allocation over the case's limit (which ends
//! the process, naming the case), an empty error or a buffer read from outside a `.gltf`'s
//! folder fails. `cargo run --release --example fuzz` runs the same cases by the hundred
//! thousand.

use crate::common::asset_dir;
use bevy_picture_character::fuzz::{
    self, Case, CaseLimits, Figures, Format, Outcome, ReaderContext, run_case,
};
use proptest::{prelude::*, test_runner::TestRunner};
use std::path::PathBuf;
use std::sync::Arc;

/// Cases per format in `cargo test`.
const CASES: u64 = 250;

fn context(test: &str) -> Arc<ReaderContext> {
    let scratch = std::env::temp_dir().join(format!("picchar-{test}-{}", std::process::id()));
    Arc::new(ReaderContext::new(&asset_dir(), scratch).expect("the mannequin and the walk"))
}

fn seed_folders() -> Vec<PathBuf> {
    let mut folders = vec![asset_dir()];
    folders.extend(
        std::env::var_os("PICCHAR_TESTDATA")
            .filter(|v| !v.is_empty())
            .map(PathBuf::from),
    );
    folders
}

fn report(format: Format, figures: &Figures) -> String {
    format!(
        "{:<15} {:>5} cases: {:>4} read, {:>4} refused, {} failures; slowest {} ({:.3} s); at most {:.1} MiB",
        format.name(),
        figures.cases,
        figures.read,
        figures.refused,
        figures.failures.len(),
        figures.slowest.0,
        figures.slowest.1.as_secs_f64(),
        figures.peak_bytes as f64 / (1 << 20) as f64,
    )
}

#[test]
fn every_reader_answers_mutated_real_files_cleanly() {
    let context = context("fuzz");
    let folders = seed_folders();
    let mut failures = Vec::new();
    for format in Format::ALL {
        let seeds = fuzz::seeds(format, &folders);
        assert!(
            !seeds.is_empty(),
            "{}: no seeds in {folders:?}",
            format.name()
        );
        let figures = fuzz::run(
            format,
            &seeds,
            0..CASES,
            &context,
            CaseLimits::default(),
            |_| {},
        );
        eprintln!("{}", report(format, &figures));
        assert_eq!(figures.cases, CASES);
        // Most mutations break a file, some leave it readable: both answers are exercised.
        assert!(
            figures.read > 0 && figures.refused > 0,
            "{}",
            report(format, &figures)
        );
        failures.extend(
            figures
                .failures
                .into_iter()
                .map(|(case, what)| format!("{} (from {}): {what}", case.name, case.seed)),
        );
    }
    assert!(
        failures.is_empty(),
        "failed cases (make one again with `cargo run --example fuzz -- --format F --first N --write FILE`):\n{}",
        failures.join("\n")
    );
}

#[test]
fn the_regression_cases_are_answered_cleanly() {
    let context = context("fuzz-regressions");
    let folder = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let cases = fuzz::regression_cases(&folder);
    assert!(cases.len() >= 6, "{} regression cases", cases.len());
    for case in &cases {
        match run_case(case, &context, CaseLimits::default()) {
            Outcome::Clean { answer, .. } => eprintln!("{}: {answer:?}", case.name),
            Outcome::Failed(what) => panic!("{} ({}): {what}", case.name, case.format.name()),
        }
    }
}

#[test]
fn random_bytes_get_an_answer_from_every_reader() {
    let context = context("fuzz-bytes");
    for format in Format::ALL {
        let mut runner = TestRunner::new(ProptestConfig {
            cases: 64,
            failure_persistence: None,
            ..ProptestConfig::default()
        });
        runner
            .run(&proptest::collection::vec(any::<u8>(), 0..4096), |bytes| {
                let case = Case {
                    format,
                    name: format!("{}-bytes", format.name()),
                    seed: String::new(),
                    bytes,
                    escaping: false,
                };
                match run_case(&case, &context, CaseLimits::default()) {
                    Outcome::Clean { .. } => Ok(()),
                    Outcome::Failed(what) => Err(TestCaseError::fail(what)),
                }
            })
            .unwrap_or_else(|e| panic!("{}: {e}", format.name()));
    }
}
