//! Writes the project's default assets (templates, pictures, motions) under `assets/`.
//!
//! ```text
//! cargo run --example make_default_assets [-- OUTPUT_DIR]
//! ```
//!
//! The output is deterministic: running it twice gives the same bytes, and a test checks that
//! the committed assets are exactly what it makes.

use bevy_picture_character::defaults;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let out = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets"));
    let files = match defaults::generate() {
        Ok(files) => files,
        Err(error) => {
            eprintln!("error: could not make the default assets: {error}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(error) = defaults::write_files(&out, &files) {
        eprintln!("error: could not write under {}: {error}", out.display());
        return ExitCode::FAILURE;
    }
    for file in &files {
        println!(
            "{:>9} bytes  {}",
            file.bytes.len(),
            out.join(&file.path).display()
        );
    }
    ExitCode::SUCCESS
}
