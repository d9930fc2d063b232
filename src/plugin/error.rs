//! Why a picture character could not be fitted: each error names the input that was wrong and
//! says how to put it right.

use crate::core::job::JobError;
use thiserror::Error;

/// Why a [`super::PictureCharacter`] was not fitted. The entity keeps its last good fit.
#[derive(Debug, Error)]
pub enum PictureCharacterError {
    #[error("the {input} `{path}` could not be loaded: {reason}")]
    Asset {
        /// Which input: "picture", "mask", "template", "motion", …
        input: &'static str,
        path: String,
        reason: String,
    },
    #[error(
        "the {input} was removed before the fit could read it; keep a strong handle to it while the character is fitted"
    )]
    Removed { input: &'static str },
    #[error(
        "the {input}'s pixels could not be read ({reason}); load it as an 8-bit PNG or JPEG and keep it in the main world (RenderAssetUsages::MAIN_WORLD)"
    )]
    Pixels { input: &'static str, reason: String },
    #[error(transparent)]
    Job(#[from] JobError),
    #[error("the fitted mesh's skinned bounds could not be made: {0}")]
    SkinBounds(String),
}
