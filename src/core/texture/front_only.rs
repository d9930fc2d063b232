//! Features drawn on the front only — a face, buttons, a belly button — which the back,
//! textured from the front mirrored, would show again (issue 23). They are the strokes inside
//! the outline that touch neither it nor a stroke that does (the outline's own strokes, and a
//! belt, a hem or a sleeve's edge drawn from it across the body, go round the body and stay
//! on the back): ink, darker than halfway from the character's fill to its outline's stroke,
//! in pieces that stay off the outline's band and are small beside the character. A vertex
//! on the back of the trunk whose texel is such a feature (or next to one) takes the nearest
//! texel inside the outline that is not, so that the back shows the colours round it. The
//! back of the head is the head's outline colours already ([`super::head`]).

use super::head::Crop;
use super::{back_vertices, chessboard_distance};
use crate::core::body::{Body, humanoid::Limb};
use crate::core::regions::{NO_PIECE, pieces};
use crate::core::template::TemplateModel;
use crate::core::view::FittingView;
use bevy::math::Vec2;
use image::RgbaImage;

/// The least difference (8-bit luminance) between the character's fill and its outline's
/// stroke for strokes to be told from the fill at all (a cut-out with no drawn outline has
/// none).
const LEAST_CONTRAST: f32 = 40.0;

/// The largest front-only piece, as a share of the character's area: a larger dark piece off
/// the outline is a part of the body painted dark, not a feature drawn on it.
const LARGEST_FEATURE: f32 = 0.03;

/// How far (pixels) round a feature its texels count as the feature's: a stroke's soft edge.
const SOFT_EDGE: u32 = 2;

/// Which of a texture crop's pixels are front-only features.
#[derive(Clone, Debug)]
pub struct FrontOnly {
    features: Vec<bool>,
}

impl FrontOnly {
    /// The front-only features of the crop `image`, whose `known` pixels are
    /// the character's and whose `inside` ones are a stroke's width in from its outline.
    pub fn find(image: &RgbaImage, known: &[bool], inside: &[bool]) -> FrontOnly {
        let (width, height) = image.dimensions();
        let luminance: Vec<f32> = image
            .pixels()
            .map(|p| 0.299 * p.0[0] as f32 + 0.587 * p.0[1] as f32 + 0.114 * p.0[2] as f32)
            .collect();
        let median = |keep: &dyn Fn(usize) -> bool| {
            let mut values: Vec<f32> = (0..luminance.len())
                .filter(|&i| keep(i))
                .map(|i| luminance[i])
                .collect();
            let middle = values.len() / 2;
            (!values.is_empty()).then(|| *values.select_nth_unstable_by(middle, f32::total_cmp).1)
        };
        let none = FrontOnly {
            features: vec![false; luminance.len()],
        };
        let (Some(fill), Some(stroke)) =
            (median(&|i| inside[i]), median(&|i| known[i] && !inside[i]))
        else {
            return none;
        };
        if fill - stroke < LEAST_CONTRAST {
            return none;
        }
        let cut = (fill + stroke) / 2.0;
        let ink: Vec<bool> = (0..luminance.len())
            .map(|i| known[i] && luminance[i] < cut)
            .collect();
        let (labels, sizes) = pieces(&ink, width as usize, height as usize);
        let mut touches_outline = vec![false; sizes.len()];
        for (i, &label) in labels.iter().enumerate() {
            if label != NO_PIECE && !inside[i] {
                touches_outline[label as usize] = true;
            }
        }
        let area = known.iter().filter(|&&k| k).count() as f32;
        let feature: Vec<bool> = sizes
            .iter()
            .zip(&touches_outline)
            .map(|(&size, &touches)| !touches && (size as f32) <= LARGEST_FEATURE * area)
            .collect();
        let marked: Vec<bool> = labels
            .iter()
            .map(|&label| label != NO_PIECE && feature[label as usize])
            .collect();
        if !marked.iter().any(|&m| m) {
            return none;
        }
        // With the soft edge round each, by the distance to the nearest feature pixel.
        let distance = chessboard_distance(width, height, &marked);
        let features = distance.iter().map(|&d| d <= SOFT_EDGE).collect();
        FrontOnly { features }
    }

    /// Whether any feature was found.
    pub fn any(&self) -> bool {
        self.features.iter().any(|&f| f)
    }

    /// Each of the crop's pixels (row by row): whether it is a feature's.
    pub fn features(&self) -> &[bool] {
        &self.features
    }

    /// New texture coordinates (over `crop`) for the vertices on the back of `model`'s trunk
    /// whose texels are front-only features: the nearest texels inside the outline that are
    /// not.
    pub fn moved_on_the_back(
        &self,
        model: &TemplateModel,
        body: &Body,
        view: &FittingView,
        crop: &Crop,
    ) -> Vec<(u32, Vec2)> {
        let (Some(skeleton), Some(skin)) = (&model.skeleton, &model.skin) else {
            return Vec::new();
        };
        if !self.any() {
            return Vec::new();
        }
        let plain: Vec<bool> = crop
            .inside
            .iter()
            .zip(&self.features)
            .map(|(&inside, &feature)| inside && !feature)
            .collect();
        let limbs = body.humanoid().vertex_limbs(skeleton, skin);
        let back = back_vertices(&model.mesh);
        let on_features: Vec<(u32, usize)> = (0..model.mesh.positions.len())
            .filter(|&v| back[v] && limbs[v] == Limb::Torso)
            .filter_map(|v| {
                let at = crop.pixel_at(view.project_xy(model.mesh.positions[v]) - crop.origin)?;
                self.features[at].then_some((v as u32, at))
            })
            .collect();
        crop.nearest_uvs(&plain, on_features)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn a_dot_inside_is_a_feature_and_a_line_from_the_outline_is_not() {
        // A 40 × 40 white character outlined in black 3 px wide, a 3 × 3 dot in its middle
        // and a line from its outline a third of the way across.
        let (w, h) = (40u32, 40u32);
        let known: Vec<bool> = (0..w * h)
            .map(|i| (i % w) >= 5 && (i % w) < 35 && (i / w) >= 5 && (i / w) < 35)
            .collect();
        let band = |x: u32, y: u32| !(8..32).contains(&x) || !(8..32).contains(&y);
        let image = RgbaImage::from_fn(w, h, |x, y| {
            let dot = (19..22).contains(&x) && (19..22).contains(&y);
            let line = y == 12 && x < 18;
            let ink = known[(y * w + x) as usize] && (band(x, y) || dot || line);
            Rgba(if ink {
                [0, 0, 0, 255]
            } else {
                [255, 255, 255, 255]
            })
        });
        let inside: Vec<bool> = (0..w * h)
            .map(|i| known[i as usize] && !band(i % w, i / w))
            .collect();
        let found = FrontOnly::find(&image, &known, &inside);
        let at = |x: u32, y: u32| found.features[(y * w + x) as usize];
        assert!(at(20, 20), "the dot");
        assert!(at(18, 20), "the dot's soft edge");
        assert!(!at(14, 12), "the line from the outline");
        assert!(!at(27, 27), "the fill");
    }
}
