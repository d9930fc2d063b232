//! The project's default assets: a humanoid mannequin and a box template, drawn characters
//! with their masks and joints, a room scene, and motions, all under `assets/` ([`paths`]).
//!
//! They are made by the project's own generator, deterministically (the same bytes on every
//! run): `cargo run --example make_default_assets` writes them, and a test checks that the
//! committed files are what it makes. The generator is behind the `asset-generator` feature,
//! which the project's own tests, examples and benchmarks turn on; it is not part of the
//! library's API.

#[cfg(feature = "asset-generator")]
pub mod mannequin;
#[cfg(feature = "asset-generator")]
mod motions;
#[cfg(feature = "asset-generator")]
mod pictures;
#[cfg(feature = "asset-generator")]
mod rigid_box;

#[cfg(feature = "asset-generator")]
use crate::export::glb::{GlbExportError, write_glb};
#[cfg(feature = "asset-generator")]
pub use pictures::room_background;
#[cfg(feature = "asset-generator")]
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
    /// A character with its right arm drawn across its body (the files of `CHARACTERS`,
    /// and `right_arm_mask.png`, the arm's own), and its project: the arm fitted as a part
    /// drawn in front (§3).
    pub const ARM_ACROSS: &str = "pictures/arm_across";
    pub const ARM_ACROSS_PROJECT: &str = "pictures/arm_across/arm_across.picchar.ron";
    /// The same character, its arm marked by two strokes of the editor's brush.
    pub const ARM_BRUSHED_PROJECT: &str = "pictures/arm_across/arm_brushed.picchar.ron";
    pub const ROOM_SCENE_PROJECT: &str = "pictures/room_scene/scene.picchar.ron";
    /// The room scene with a second character on the floor in front of the books (the
    /// files of `ROOM_SCENE`, and `friend_mask.png` and `friend_cfg.yaml`: its mask and
    /// joints), and its project: both characters fitted, each to its own mask.
    pub const ROOM_PAIR: &str = "pictures/room_pair";
    pub const ROOM_PAIR_PROJECT: &str = "pictures/room_pair/pair.picchar.ron";
}

/// One generated file: its path under the asset folder and its contents.
#[cfg(feature = "asset-generator")]
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GeneratedFile {
    pub path: String,
    pub bytes: Vec<u8>,
}

#[cfg(feature = "asset-generator")]
impl GeneratedFile {
    fn new(path: String, bytes: Vec<u8>) -> Self {
        GeneratedFile { path, bytes }
    }
}

/// Makes every default asset in memory.
#[cfg(feature = "asset-generator")]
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
#[cfg(feature = "asset-generator")]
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
