//! Pictures and masks read from files (PNG or JPEG, told by their first bytes), within limits
//! on their size: a file of a few kilobytes can claim a picture of 40000×40000 pixels, and
//! a decoder that believes it allocates gigabytes before it finds the data missing.

use image::{DynamicImage, ImageReader, Limits};
use std::io::Cursor;
use std::path::Path;
use thiserror::Error;

/// The widest or tallest picture read by default: 8192 pixels, four times a large drawing's
/// scan, and as much as a fit of it can use (the contour, the texture and the skin fit all
/// grow with it).
pub const MAX_PICTURE_SIDE: u32 = 8192;

/// The most memory a picture's decoding may take by default: an 8192² RGBA picture and a
/// decoder's buffers.
pub const MAX_PICTURE_BYTES: u64 = 512 << 20;

/// How large a picture may be. Raise them (for a poster-sized scan) knowing that a fit's
/// time and memory grow with the picture's area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PictureLimits {
    pub max_side: u32,
    pub max_bytes: u64,
}

impl Default for PictureLimits {
    fn default() -> Self {
        PictureLimits {
            max_side: MAX_PICTURE_SIDE,
            max_bytes: MAX_PICTURE_BYTES,
        }
    }
}

/// Why a picture could not be read.
#[derive(Debug, Error)]
pub enum PictureError {
    #[error("{path}: could not read it: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a picture this crate reads (PNG or JPEG): {reason}")]
    Format { path: String, reason: String },
    #[error(
        "{path}: the picture is larger than the limits ({limits}); scale it down, or raise `PictureLimits` if it must be this large"
    )]
    TooLarge { path: String, limits: String },
    #[error("{path}: the picture is broken: {reason}; save it again from your painting program")]
    Broken { path: String, reason: String },
}

/// Reads the picture at `path`.
pub fn read_picture(path: &Path, limits: &PictureLimits) -> Result<DynamicImage, PictureError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| PictureError::Io {
        path: shown.clone(),
        source,
    })?;
    decode_picture(&bytes, &shown, limits)
}

/// Decodes a picture's bytes; `name` is how errors refer to it.
pub fn decode_picture(
    bytes: &[u8],
    name: &str,
    limits: &PictureLimits,
) -> Result<DynamicImage, PictureError> {
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|source| PictureError::Io {
            path: name.into(),
            source,
        })?;
    if reader.format().is_none() {
        return Err(PictureError::Format {
            path: name.into(),
            reason: "its first bytes are neither a PNG's nor a JPEG's".into(),
        });
    }
    let mut decoder_limits = Limits::default();
    decoder_limits.max_image_width = Some(limits.max_side);
    decoder_limits.max_image_height = Some(limits.max_side);
    decoder_limits.max_alloc = Some(limits.max_bytes);
    reader.limits(decoder_limits);
    reader.decode().map_err(|error| match error {
        image::ImageError::Limits(_) => PictureError::TooLarge {
            path: name.into(),
            limits: format!(
                "{} pixels a side, {} MiB to decode",
                limits.max_side,
                limits.max_bytes >> 20
            ),
        },
        image::ImageError::Unsupported(reason) => PictureError::Format {
            path: name.into(),
            reason: reason.to_string(),
        },
        other => PictureError::Broken {
            path: name.into(),
            reason: other.to_string(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(width: u32, height: u32) -> Vec<u8> {
        let mut bytes = Vec::new();
        image::RgbaImage::new(width, height)
            .write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Png)
            .unwrap();
        bytes
    }

    #[test]
    fn pictures_over_the_limits_are_refused_with_the_limits_named() {
        let small = PictureLimits {
            max_side: 64,
            ..PictureLimits::default()
        };
        assert_eq!(
            decode_picture(&png(64, 8), "ok.png", &small)
                .unwrap()
                .width(),
            64
        );
        let refused = decode_picture(&png(65, 8), "wide.png", &small).unwrap_err();
        assert!(
            matches!(refused, PictureError::TooLarge { .. }),
            "{refused}"
        );
        assert!(
            refused.to_string().contains("64 pixels a side"),
            "{refused}"
        );
        let text = decode_picture(b"not a picture", "notes.txt", &small).unwrap_err();
        assert!(matches!(text, PictureError::Format { .. }), "{text}");
        let cut = png(16, 16);
        let truncated = decode_picture(&cut[..cut.len() / 2], "cut.png", &small).unwrap_err();
        assert!(
            matches!(truncated, PictureError::Broken { .. }),
            "{truncated}"
        );
    }
}
