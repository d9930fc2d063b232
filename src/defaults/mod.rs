//! The project's default assets and the generator that makes them.
//!
//! Everything under `assets/` is made here, deterministically (the same bytes on every run):
//! the mannequin and box templates, the pictures and the motions. `cargo run --example
//! make_default_assets` writes them; a test checks that the committed files are what this
//! code makes.

pub mod mannequin;
mod motions;
mod pictures;
mod rigid_box;

use crate::export::glb::{GlbExportError, write_glb};
pub use pictures::room_background;
use std::path::Path;

/// Paths of the default assets, relative to the asset folder.
pub mod paths {
    pub const MANNEQUIN: &str = "templates/mannequin.glb";
    pub const BOX: &str = "templates/box.glb";
    pub const WALK: &str = "motions/walk.bvh";
    pub const WAVE: &str = "motions/wave.bvh";
    /// Folders of the character pictures, each with `cutout.png` (alpha), `texture.png`
    /// (opaque), `mask.png` and `char_cfg.yaml` (AnimatedDrawings-style joints).
    pub const CHARACTERS: [&str; 2] = ["pictures/arms_out", "pictures/step_forward"];
    /// Folder of the scene: `picture.png`, `character_mask.png`, `books_mask.png` and the
    /// character's `char_cfg.yaml`.
    pub const ROOM_SCENE: &str = "pictures/room_scene";
    /// Project files (`.picchar.ron`) for the plugin: the arms-out cut-out walking (and
    /// waving), and the room scene composed (character, books, completed picture).
    pub const ARMS_OUT_PROJECT: &str = "pictures/arms_out/arms_out.picchar.ron";
    pub const ROOM_SCENE_PROJECT: &str = "pictures/room_scene/scene.picchar.ron";
}

/// One generated file: its path under the asset folder and its contents.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GeneratedFile {
    pub path: String,
    pub bytes: Vec<u8>,
}

impl GeneratedFile {
    fn new(path: String, bytes: Vec<u8>) -> Self {
        GeneratedFile { path, bytes }
    }
}

/// Makes every default asset in memory.
pub fn generate() -> Result<Vec<GeneratedFile>, GlbExportError> {
    let mut files = vec![
        GeneratedFile::new(paths::MANNEQUIN.into(), write_glb(&mannequin::mannequin())?),
        GeneratedFile::new(paths::BOX.into(), write_glb(&rigid_box::rigid_box())?),
    ];
    files.extend(pictures::pictures());
    files.extend(motions::motions());
    Ok(files)
}

/// Writes `files` under `asset_dir`, creating folders as needed.
pub fn write_files(asset_dir: &Path, files: &[GeneratedFile]) -> std::io::Result<()> {
    for file in files {
        let path = asset_dir.join(&file.path);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(path, &file.bytes)?;
    }
    Ok(())
}
