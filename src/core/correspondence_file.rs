//! Correspondences in a file, so that the pairs a person placed (in the editor, or by hand)
//! can be kept, shared and given to the command-line tool. RON, one pair per entry; the
//! template side by vertex index or by landmark name, so one file serves any template:
//!
//! ```ron
//! (correspondences: [
//!     (template: Landmark("head_top"), picture: (212.0, 31.5)),
//!     (template: Vertex(4711), picture: (140.0, 388.0)),
//! ])
//! ```

use super::atomic_file::{Existing, write_atomically};
use super::landmark::Landmark;
use super::request::{Correspondence, TemplatePoint};
use bevy::math::Vec2;
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// Why a correspondence file could not be read or written.
#[derive(Debug, Error)]
pub enum CorrespondenceFileError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Syntax { path: String, message: String },
    #[error(
        "{path}: correspondence {index} names the landmark `{name}`, which is not one; known landmarks: {known}"
    )]
    UnknownLandmark {
        path: String,
        index: usize,
        name: String,
        known: String,
    },
    #[error(
        "{path}: {count} correspondences, more than the {MAX_CORRESPONDENCES} a fit takes; a character needs a few dozen (the paper's take about 20)"
    )]
    TooMany { path: String, count: usize },
}

/// The most correspondences a file (or a project) may list: a fit re-solves with each of
/// them, and a drawing needs a few dozen.
pub const MAX_CORRESPONDENCES: usize = 1000;

#[derive(Serialize, Deserialize)]
struct File {
    correspondences: Vec<CorrespondenceEntry>,
}

/// One correspondence as a file holds it: the template side by vertex index or landmark
/// name. Project files list them too ([`crate::plugin::project`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CorrespondenceEntry {
    template: Spot,
    picture: (f32, f32),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum Spot {
    Vertex(u32),
    Landmark(String),
}

impl From<&Correspondence> for CorrespondenceEntry {
    fn from(c: &Correspondence) -> Self {
        CorrespondenceEntry {
            template: match c.template {
                TemplatePoint::Vertex(v) => Spot::Vertex(v),
                TemplatePoint::Landmark(l) => Spot::Landmark(l.name().to_owned()),
            },
            picture: (c.picture.x, c.picture.y),
        }
    }
}

/// The correspondences `entries` hold; `path` names their file in errors.
pub fn read_entries(
    entries: &[CorrespondenceEntry],
    path: &str,
) -> Result<Vec<Correspondence>, CorrespondenceFileError> {
    if entries.len() > MAX_CORRESPONDENCES {
        return Err(CorrespondenceFileError::TooMany {
            path: path.to_owned(),
            count: entries.len(),
        });
    }
    entries
        .iter()
        .enumerate()
        .map(|(index, entry)| {
            let template = match &entry.template {
                Spot::Vertex(v) => TemplatePoint::Vertex(*v),
                Spot::Landmark(name) => {
                    TemplatePoint::Landmark(Landmark::from_name(name).ok_or_else(|| {
                        CorrespondenceFileError::UnknownLandmark {
                            path: path.to_owned(),
                            index,
                            name: name.clone(),
                            known: Landmark::ALL.map(Landmark::name).join(", "),
                        }
                    })?)
                }
            };
            Ok(Correspondence {
                template,
                picture: Vec2::new(entry.picture.0, entry.picture.1),
            })
        })
        .collect()
}

/// Reads the correspondences in the file at `path`.
pub fn load_correspondences(path: &Path) -> Result<Vec<Correspondence>, CorrespondenceFileError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CorrespondenceFileError::Io {
        path: shown.clone(),
        source,
    })?;
    parse_correspondences(&text, &shown)
}

/// Reads correspondences from RON `text`; `path` names it in errors.
pub fn parse_correspondences(
    text: &str,
    path: &str,
) -> Result<Vec<Correspondence>, CorrespondenceFileError> {
    let file: File = ron::from_str(text).map_err(|e| CorrespondenceFileError::Syntax {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    read_entries(&file.correspondences, path)
}

/// Writes `correspondences` to `path`, replacing what is there, atomically ([`write_atomically`]):
/// a failed save leaves the old file whole.
pub fn save_correspondences(
    path: &Path,
    correspondences: &[Correspondence],
) -> Result<(), CorrespondenceFileError> {
    let file = File {
        correspondences: correspondences.iter().map(Into::into).collect(),
    };
    let shown = path.display().to_string();
    let text =
        ron::ser::to_string_pretty(&file, ron::ser::PrettyConfig::default()).map_err(|e| {
            CorrespondenceFileError::Syntax {
                path: shown.clone(),
                message: e.to_string(),
            }
        })?;
    write_atomically(path, text.as_bytes(), Existing::Replace).map_err(|source| {
        CorrespondenceFileError::Io {
            path: shown,
            source,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::body::humanoid::Side;

    #[test]
    fn correspondences_survive_a_save_and_a_load() {
        let pairs = vec![
            Correspondence::landmark(Landmark::HeadTop, Vec2::new(212.0, 31.5)),
            Correspondence::landmark(Landmark::Hand(Side::Left), Vec2::new(30.25, 140.0)),
            Correspondence::vertex(4711, Vec2::new(140.0, 388.0)),
        ];
        let dir = std::env::temp_dir().join("picchar-correspondence-file");
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("pairs.ron");
        save_correspondences(&path, &pairs).unwrap();
        assert_eq!(load_correspondences(&path).unwrap(), pairs);
        assert!(!dir.join("pairs.ron.partial").exists());
    }

    #[test]
    fn bad_files_say_what_is_wrong() {
        let unknown = parse_correspondences(
            r#"(correspondences: [(template: Landmark("left_elbow"), picture: (1.0, 2.0))])"#,
            "pairs.ron",
        )
        .unwrap_err()
        .to_string();
        assert!(
            unknown.starts_with(
                "pairs.ron: correspondence 0 names the landmark `left_elbow`, which is not one; known landmarks: head_top,"
            ),
            "{unknown}"
        );
        let broken = parse_correspondences("(correspondences: [(template: Vertex(3)", "pairs.ron")
            .unwrap_err()
            .to_string();
        assert!(broken.starts_with("pairs.ron: "), "{broken}");
        assert!(matches!(
            load_correspondences(Path::new("/nonexistent/pairs.ron")),
            Err(CorrespondenceFileError::Io { .. })
        ));
    }
}
