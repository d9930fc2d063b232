//! The body behind a part drawn in front of it (§3). Where an arm crosses the chest the
//! picture shows the arm, not the chest, so the body's vertices there (on the front and,
//! mirrored, on the back) would wear the arm, and show it again wherever a motion moves the
//! arm away. They take the colours of the nearest of the body's own pixels just past the
//! part's edge instead. Their coordinates move, not the crop's texels: the part keeps its
//! own colours in the same image, and no triangle where the part meets the body spans two
//! copies of the picture (which would smear the whole crop across it).

use super::{chessboard_distance, nearest_marked};
use crate::core::body::Region;
use crate::core::fitted::FittedCharacter;
use crate::core::mask::THRESHOLD;
use crate::core::part::OccludingPart;
use bevy::math::Vec2;

/// How far (pixels, chessboard) past a part's mask the body is taken to be hidden.
const MARGIN: u32 = 3;

/// Which of a crop's pixels the parts drawn in front cover, and for each, where the body
/// hidden there takes its colour.
#[derive(Clone, Debug)]
pub struct BehindParts {
    parts: Vec<OccludingPart>,
    width: u32,
    /// Each crop pixel a part covers, or within [`MARGIN`] of one (row by row): the nearest
    /// pixel of the body's own, inside its outline and beyond every part's margin.
    nearest_body: Vec<Option<u32>>,
}

impl BehindParts {
    /// For a crop of `size` pixels whose top-left corner lies at `origin` in the picture,
    /// where the character's own pixels beyond its outline stroke are `inside`: nothing
    /// where no part is given.
    pub fn new(
        parts: &[OccludingPart],
        (width, height): (u32, u32),
        origin: (u32, u32),
        inside: &[bool],
    ) -> Option<BehindParts> {
        if parts.is_empty() {
            return None;
        }
        let covered: Vec<bool> = (0..width * height)
            .map(|i| {
                let (x, y) = (i % width + origin.0, i / width + origin.1);
                parts
                    .iter()
                    .any(|part| part.mask.get(x as i64, y as i64) >= THRESHOLD)
            })
            .collect();
        // The parts grown by a margin, for the anti-aliased edge of their outline (whose
        // ink a mask painted over the part holds). Not by the character's measured stroke:
        // that is the widest band along the outline, which on a drawing with bands of
        // colour at its edge (a sleeve's) is far wider than a line of ink.
        let hidden: Vec<bool> = chessboard_distance(width, height, &covered)
            .into_iter()
            .map(|d| d <= MARGIN)
            .collect();
        let body: Vec<bool> = inside.iter().zip(&hidden).map(|(&i, &h)| i && !h).collect();
        let nearest = nearest_marked(width, height, &body);
        let nearest_body = nearest
            .into_iter()
            .zip(&hidden)
            .map(|(j, &h)| j.filter(|_| h))
            .collect();
        Some(BehindParts {
            parts: parts.to_vec(),
            width,
            nearest_body,
        })
    }

    /// Moves the coordinates `uvs` (over a crop of `size` pixels at `origin`) of the
    /// vertices of `fitted` that are not of a part and lie where a part covers the crop to
    /// the body's nearest own pixel.
    pub fn move_hidden(&self, fitted: &FittedCharacter, uvs: &mut [Vec2], size: Vec2) {
        let (Some(body), Some(skeleton), Some(skin)) =
            (&fitted.body, &fitted.posed.skeleton, &fitted.posed.skin)
        else {
            return;
        };
        let of_parts: Vec<Region> = self
            .parts
            .iter()
            .map(|part| body.limb_region(part.limb))
            .collect();
        let regions = body.vertex_regions(skeleton, skin);
        let height = self.nearest_body.len() as u32 / self.width.max(1);
        for (uv, region) in uvs.iter_mut().zip(regions) {
            if of_parts.contains(&region) {
                continue;
            }
            let pixel = (*uv * size).floor();
            if pixel.x < 0.0 || pixel.y < 0.0 {
                continue;
            }
            let (x, y) = (pixel.x as u32, pixel.y as u32);
            if x >= self.width || y >= height {
                continue;
            }
            if let Some(j) = self.nearest_body[(y * self.width + x) as usize] {
                let centre = Vec2::new((j % self.width) as f32, (j / self.width) as f32) + 0.5;
                *uv = centre / size;
            }
        }
    }
}
