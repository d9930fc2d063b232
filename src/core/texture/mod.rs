//! Texture transfer (§4.5): the picture becomes the fitted character's texture.
//!
//! The fit is orthographic, so every vertex — front or back — takes its texture coordinates
//! from where it lands in the picture: the front shows the picture as drawn, and the back,
//! seen from behind, shows it mirrored, as the paper does. The texture is the picture cropped
//! to the character with a margin, and the character's colours are carried past its outline
//! into that margin (each background ring takes the mean of its neighbours already
//! coloured), so that no texel near the silhouette — where the back meets the front, or
//! where filtering reaches across the edge — reads the background. The back of the head,
//! which would show the face mirrored, takes the colours of the drawn head's edge instead
//! ([`head`]), and the back of the trunk the colours round the features drawn on the front
//! only, such as buttons ([`front_only`]). The surfaces the fitting view saw at a grazing
//! angle get a second set of coordinates inside the outline, for the views that see them
//! squarely ([`grazing`]).
//! Strokes painted by hand go over the crop ([`paint`]). The body hidden behind a part drawn
//! in front of it (§3) takes the colours of the body's own pixels round the part ([`behind`]).

pub mod behind;
pub mod front_only;
pub mod grazing;
pub mod head;
mod nearest;
pub mod paint;
pub mod stroke;

use super::body::Body;
use super::fitted::FittedCharacter;
use super::geometry::barycentric;
use super::inpaint::{Hole, complete};
use super::mask::{CoverageMask, THRESHOLD};
use super::raster::sample_spans;
use super::template::TriMesh;
use crate::core::part::OccludingPart;
use behind::BehindParts;
use bevy::math::{Vec2, Vec3};
use front_only::FrontOnly;
use image::{Rgba, RgbaImage};
use nearest::{chessboard_distance, nearest_marked, nearest_marked_for};
use paint::TexturePaint;

/// How far (pixels) the character's colours are carried past its outline, and the crop's
/// margin around it.
pub const PADDING: u32 = 12;

/// A fitted character's texture.
#[derive(Clone, Debug)]
pub struct CharacterTexture {
    /// The picture cropped to the character and padded.
    pub image: RgbaImage,
    /// Each vertex's texture coordinates (u right, v down, 0 to 1 over the image).
    pub uvs: Vec<Vec2>,
    /// Where each vertex seen at a grazing angle by the fitting view takes its colour when
    /// its texture would be stretched on screen ([`grazing`]); the others' `uvs`.
    pub well_seen_uvs: Vec<Vec2>,
    /// The vertices on the back that do not show the picture mirrored — the back of the head
    /// ([`head`]), and the back of the trunk where the front has features drawn on it only
    /// ([`front_only`]) — and their coordinates, as in `uvs`.
    pub on_the_back: Vec<(u32, Vec2)>,
    /// The crop's top-left corner in the picture (pixels).
    pub origin: (u32, u32),
    /// The outline's stroke width (pixels), measured from the picture ([`stroke`]).
    pub stroke: u32,
}

/// The texture of `fitted` from `picture`, whose character covers `mask`.
pub fn transfer_texture(
    picture: &RgbaImage,
    mask: &CoverageMask,
    fitted: &FittedCharacter,
) -> CharacterTexture {
    transfer_texture_behind(picture, mask, None, fitted)
}

/// As [`transfer_texture`], for an object that something drawn in front of it covers where
/// `in_front` does (a prop the character stands on): the pixels it hides are not the
/// object's, and are completed from the rest of the crop, the object's own pixels round
/// them first of all.
pub fn transfer_texture_behind(
    picture: &RgbaImage,
    mask: &CoverageMask,
    in_front: Option<&CoverageMask>,
    fitted: &FittedCharacter,
) -> CharacterTexture {
    TextureCrop::new(picture, mask, in_front).texture(fitted)
}

/// The picture's part of a character's texture, the same for every fit of it: the crop,
/// its colours carried past the outline, which of its pixels are the character's, the
/// outline's stroke, and the strokes painted on it by hand. Made once, it textures each
/// refit in the time its texture coordinates take.
#[derive(Clone, Debug)]
pub struct TextureCrop {
    /// The picture cropped to the character and padded, its colours carried out.
    image: RgbaImage,
    /// The strokes painted by hand, and the crop with them painted over it.
    paint: TexturePaint,
    painted: RgbaImage,
    /// Which of the crop's pixels are the character's, the first past its stroke and in.
    inside: Vec<bool>,
    /// The crop's top-left corner in the picture (pixels).
    origin: (u32, u32),
    stroke: u32,
    /// Where the body hidden behind the parts drawn in front takes its colours, if any.
    behind: Option<BehindParts>,
    /// The features drawn on the front only, which the back does not show.
    front_only: FrontOnly,
}

impl TextureCrop {
    /// The crop of `picture` around the character (covering `mask`), without what stands
    /// `in_front` of it.
    pub fn new(
        picture: &RgbaImage,
        mask: &CoverageMask,
        in_front: Option<&CoverageMask>,
    ) -> TextureCrop {
        let (width, height) = picture.dimensions();
        let inside = |x: u32, y: u32| mask.get(x as i64, y as i64) >= THRESHOLD;
        // The crop: the character's pixels and a margin.
        let (mut lo, mut hi) = ((width, height), (0, 0));
        for y in 0..height {
            for x in 0..width {
                if inside(x, y) {
                    lo = (lo.0.min(x), lo.1.min(y));
                    hi = (hi.0.max(x + 1), hi.1.max(y + 1));
                }
            }
        }
        if lo.0 >= hi.0 {
            lo = (0, 0);
            hi = (width, height);
        }
        let origin = (lo.0.saturating_sub(PADDING), lo.1.saturating_sub(PADDING));
        let end = ((hi.0 + PADDING).min(width), (hi.1 + PADDING).min(height));
        let size = (end.0 - origin.0, end.1 - origin.1);
        let mut image = RgbaImage::from_fn(size.0, size.1, |x, y| {
            let mut p = *picture.get_pixel(x + origin.0, y + origin.1);
            p.0[3] = 255;
            p
        });
        let known: Vec<bool> = (0..size.0 * size.1)
            .map(|i| inside(i % size.0 + origin.0, i / size.0 + origin.1))
            .collect();
        if let Some(in_front) = in_front {
            // What stands in front is cut out of the crop and completed from the rest of it
            // (exemplar inpainting): the object's own colours and strokes carry on under it.
            // Were none of the object to be seen, there would be nothing of it to complete
            // from; were none of it hidden, nothing to complete.
            let hidden: Vec<bool> = (0..size.0 * size.1)
                .map(|i| {
                    let (x, y) = (i % size.0 + origin.0, i / size.0 + origin.1);
                    in_front.get(x as i64, y as i64) > 0.0
                })
                .collect();
            let seen = known.iter().zip(&hidden).any(|(&k, &h)| k && !h);
            let covered = known.iter().zip(&hidden).any(|(&k, &h)| k && h);
            if seen
                && covered
                && let Ok(done) = complete(&image, &Hole::from_pixels(size.0, size.1, hidden))
            {
                image = done;
            }
        }
        let stroke = stroke::stroke_width(&image, &known, hi.1 - lo.1);
        let inside = inset_region(&known, size.0, size.1, stroke + 1);
        let front_only = FrontOnly::find(&image, &known, &inside);
        carry_colours_out(&mut image, known, PADDING);
        TextureCrop {
            painted: image.clone(),
            image,
            paint: TexturePaint::default(),
            inside,
            origin,
            stroke,
            behind: None,
            front_only,
        }
    }

    /// Gives the body hidden behind `parts` (drawn in front of it, §3) the colours of the
    /// body round them, in every texture made from now on.
    pub fn hide_behind(&mut self, parts: &[OccludingPart]) {
        let size = self.image.dimensions();
        self.behind = BehindParts::new(parts, size, self.origin, &self.inside);
    }

    /// The strokes painted on the crop by hand.
    pub fn paint(&self) -> &TexturePaint {
        &self.paint
    }

    /// Paints `paint` on the crop in place of the strokes it had.
    pub fn set_paint(&mut self, paint: &TexturePaint) {
        if *paint != self.paint {
            self.painted = self.image.clone();
            paint.paint(&mut self.painted, self.origin);
            self.paint = paint.clone();
        }
    }

    /// The features drawn on the front only, which the back does not show.
    pub fn front_only(&self) -> &FrontOnly {
        &self.front_only
    }

    /// The crop with its strokes painted: the texture's image.
    pub fn painted(&self) -> &RgbaImage {
        &self.painted
    }

    /// The texture of `fitted`: every vertex's coordinates where it lands in the crop, the
    /// back of the head's and the grazing surfaces' their own.
    pub fn texture(&self, fitted: &FittedCharacter) -> CharacterTexture {
        let size = self.image.dimensions();
        let view = fitted.view;
        let offset = Vec2::new(self.origin.0 as f32, self.origin.1 as f32);
        let mut uvs = self.uvs(fitted);
        let body = fitted.body.clone().or_else(|| {
            let skeleton = fitted.model.skeleton.as_ref()?;
            Body::recognise(skeleton, fitted.model.skin.as_ref()).ok()
        });
        let crop = head::Crop {
            width: size.0,
            height: size.1,
            origin: offset,
            inside: &self.inside,
        };
        let on_the_back: Vec<(u32, Vec2)> = body.map_or_else(Vec::new, |body| {
            let mut moved = head::back_of_head(&fitted.model, &body, &view, &crop);
            moved.extend(
                self.front_only
                    .moved_on_the_back(&fitted.model, &body, &view, &crop),
            );
            moved
        });
        for &(v, uv) in &on_the_back {
            uvs[v as usize] = uv;
        }
        // A rigid object's flat faces seen at a grazing angle are the bands of the picture
        // that show them (a box's top, drawn from a little above): they keep the picture's
        // colours.
        let well_seen_uvs = match fitted.model.skeleton {
            Some(_) => grazing::well_seen_uvs(&fitted.model.mesh, &uvs, &crop),
            None => uvs.clone(),
        };
        CharacterTexture {
            image: self.painted.clone(),
            uvs,
            well_seen_uvs,
            on_the_back,
            origin: self.origin,
            stroke: self.stroke,
        }
    }

    /// The texture of `fitted` as a drag's step has it, in a fraction of the time: every
    /// vertex's coordinates where it lands in the crop, but the back of the head's and the
    /// grazing surfaces' those of `last` (finding them again takes longer than the step's
    /// re-solve; where the drag ends they are found anew).
    pub fn texture_following(
        &self,
        fitted: &FittedCharacter,
        last: &CharacterTexture,
    ) -> CharacterTexture {
        let mut uvs = self.uvs(fitted);
        for &(v, uv) in &last.on_the_back {
            uvs[v as usize] = uv;
        }
        let well_seen_uvs = uvs
            .iter()
            .zip(last.uvs.iter().zip(&last.well_seen_uvs))
            .map(
                |(&uv, (last_uv, &well_seen))| {
                    if well_seen != *last_uv { well_seen } else { uv }
                },
            )
            .collect();
        CharacterTexture {
            image: self.painted.clone(),
            uvs,
            well_seen_uvs,
            on_the_back: last.on_the_back.clone(),
            origin: self.origin,
            stroke: self.stroke,
        }
    }

    /// Each vertex of `fitted` where it lands in the crop, as texture coordinates (the body
    /// behind a part drawn in front where its colours are).
    fn uvs(&self, fitted: &FittedCharacter) -> Vec<Vec2> {
        let (width, height) = self.image.dimensions();
        let scale = Vec2::new(width as f32, height as f32);
        let offset = Vec2::new(self.origin.0 as f32, self.origin.1 as f32);
        let view = fitted.view;
        let mut uvs: Vec<Vec2> = fitted
            .model
            .mesh
            .positions
            .iter()
            .map(|&p| (view.project_xy(p) - offset) / scale)
            .collect();
        if let Some(behind) = &self.behind {
            behind.move_hidden(fitted, &mut uvs, scale);
        }
        uvs
    }
}

/// Gives `rings` rings of pixels around the `known` ones the mean colour of their known
/// 8-neighbours, ring by ring. Each ring is the unknown pixels next to the last one's (the
/// first's, next to the known ones), so that only the rings are visited, not the whole crop
/// for each.
fn carry_colours_out(image: &mut RgbaImage, mut known: Vec<bool>, rings: u32) {
    let (w, h) = (image.width() as i64, image.height() as i64);
    let neighbours = move |i: usize| {
        let (x, y) = (i as i64 % w, i as i64 / w);
        NEIGHBOURS.iter().filter_map(move |&(dx, dy)| {
            let (nx, ny) = (x + dx, y + dy);
            (nx >= 0 && ny >= 0 && nx < w && ny < h).then_some((ny * w + nx) as usize)
        })
    };
    let mut ring: Vec<usize> = (0..known.len())
        .filter(|&i| !known[i] && neighbours(i).any(|n| known[n]))
        .collect();
    let mut queued = vec![false; known.len()];
    for _ in 0..rings {
        if ring.is_empty() {
            break;
        }
        let colours: Vec<Rgba<u8>> = ring
            .iter()
            .map(|&i| {
                let (mut sum, mut count) = ([0u32; 3], 0u32);
                for n in neighbours(i).filter(|&n| known[n]) {
                    let p = image.as_raw()[4 * n..4 * n + 3].iter();
                    for (total, &c) in sum.iter_mut().zip(p) {
                        *total += c as u32;
                    }
                    count += 1;
                }
                let mean = sum.map(|s| (s / count) as u8);
                Rgba([mean[0], mean[1], mean[2], 255])
            })
            .collect();
        for (&i, colour) in ring.iter().zip(colours) {
            image.put_pixel((i as i64 % w) as u32, (i as i64 / w) as u32, colour);
            known[i] = true;
        }
        let mut next = Vec::new();
        for &i in &ring {
            for n in neighbours(i) {
                if !known[n] && !queued[n] {
                    queued[n] = true;
                    next.push(n);
                }
            }
        }
        ring = next;
    }
}

/// A vertex is on the back when its normal points this far away from the viewer (the z of
/// its unit normal is below minus this) and none of its triangles faces the viewer: a seam
/// between the back's colours and the front's stays off the silhouette, and every triangle
/// the fitting view sees keeps the picture's colours.
const FACING_AWAY: f32 = 0.2;

/// Which of `mesh`'s vertices are on its back (see [`FACING_AWAY`]).
fn back_vertices(mesh: &TriMesh) -> Vec<bool> {
    let normals = mesh.vertex_normals();
    let mut on_front = vec![false; mesh.positions.len()];
    for t in mesh.triangles.iter().filter(|t| faces_viewer(mesh, t)) {
        for &v in t {
            on_front[v as usize] = true;
        }
    }
    normals
        .iter()
        .zip(on_front)
        .map(|(n, front)| n.z < -FACING_AWAY && !front)
        .collect()
}

/// Whether `triangle` of `mesh` faces the fitting view's viewer (counter-clockwise seen from
/// +z): a renderer culling back faces draws it.
fn faces_viewer(mesh: &TriMesh, triangle: &[u32; 3]) -> bool {
    let [a, b, c] = triangle.map(|v| mesh.positions[v as usize]);
    (b - a).cross(c - a).z > 0.0
}

/// The `known` pixels at least `inset` pixels (chessboard) from any unknown one.
pub fn inset_region(known: &[bool], width: u32, height: u32, inset: u32) -> Vec<bool> {
    let unknown: Vec<bool> = known.iter().map(|&k| !k).collect();
    let distance = chessboard_distance(width, height, &unknown);
    known
        .iter()
        .zip(&distance)
        .map(|(&k, &d)| k && d >= inset)
        .collect()
}

/// A pixel's eight neighbours' offsets.
const NEIGHBOURS: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// The textured fit drawn in the fitting view on a `width` × `height` picture, as a renderer
/// draws it: at each pixel centre the nearest covering triangle that faces the viewer (back
/// faces culled, depth-tested), its texture coordinates interpolated there and the texture
/// sampled bilinearly; pixels no triangle covers stay transparent.
pub fn draw_textured(
    width: u32,
    height: u32,
    fitted: &FittedCharacter,
    texture: &CharacterTexture,
) -> RgbaImage {
    let view = fitted.view;
    let mesh = &fitted.model.mesh;
    let projected: Vec<Vec3> = mesh.positions.iter().map(|&p| view.project(p)).collect();
    let facing: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .filter(|t| faces_viewer(mesh, t))
        .copied()
        .collect();
    let triangles: Vec<[Vec2; 3]> = facing
        .iter()
        .map(|t| t.map(|v| projected[v as usize].truncate()))
        .collect();
    let mut drawn = RgbaImage::new(width, height);
    let mut nearest = vec![f32::NEG_INFINITY; (width * height) as usize];
    sample_spans(width, height, &triangles, 1, |t, y, first, last| {
        let corners = facing[t];
        let uv = corners.map(|v| texture.uvs[v as usize]);
        let depth = corners.map(|v| projected[v as usize].z);
        for x in first..=last {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let Some(w) = barycentric(triangles[t], p) else {
                continue;
            };
            let z = w.dot(Vec3::from(depth));
            let closest = &mut nearest[(y * width + x) as usize];
            if z <= *closest {
                continue;
            }
            *closest = z;
            let colour = bilinear(&texture.image, uv[0] * w.x + uv[1] * w.y + uv[2] * w.z);
            let [r, g, b] = colour.map(|c| c.round().clamp(0.0, 255.0) as u8);
            drawn.put_pixel(x, y, Rgba([r, g, b, 255]));
        }
    });
    drawn
}

/// The front's fidelity to the picture: [`draw_textured`] against the picture over the
/// pixels inside both the mask and the drawn character; PSNR in dB over RGB
/// (`f64::INFINITY` where they agree within [`ROUNDING`]).
pub fn texture_psnr(
    picture: &RgbaImage,
    mask: &CoverageMask,
    fitted: &FittedCharacter,
    texture: &CharacterTexture,
) -> f64 {
    let (width, height) = picture.dimensions();
    let drawn = draw_textured(width, height, fitted, texture);
    masked_psnr(&drawn, picture, mask, |p| p.0[3] != 0).0
}

/// The PSNR (dB) reported for a front that matches the picture within [`ROUNDING`]
/// everywhere (JSON has no infinity).
pub const PSNR_CAP_DB: f64 = 100.0;

/// A renderer's rounding, in 8-bit levels per channel: a GPU decodes the sRGB texture,
/// filters and encodes again, and may round either way (lavapipe, a software renderer, does
/// on many pixels; see docs/findings.md). A difference this small counts as none in
/// [`masked_psnr`], so that a rendered frame and [`draw_textured`] are measured alike.
pub const ROUNDING: u8 = 1;

/// PSNR (dB, over RGB) of `drawn` against `picture` over the pixels inside `mask` that
/// `is_character` says are the character's in `drawn`, and how many pixels that was;
/// differences of [`ROUNDING`] or less count as none. Zero when there are no pixels;
/// `f64::INFINITY` where they agree within that.
pub fn masked_psnr(
    drawn: &RgbaImage,
    picture: &RgbaImage,
    mask: &CoverageMask,
    is_character: impl Fn(&Rgba<u8>) -> bool,
) -> (f64, usize) {
    let (mut error, mut pixels) = (0.0f64, 0usize);
    for (x, y, pixel) in drawn.enumerate_pixels() {
        if !is_character(pixel) || mask.get(x as i64, y as i64) < THRESHOLD {
            continue;
        }
        let original = picture.get_pixel(x, y).0;
        for (drawn, given) in pixel.0.iter().zip(&original).take(3) {
            let d = drawn.abs_diff(*given);
            if d > ROUNDING {
                error += (d as f64).powi(2);
            }
        }
        pixels += 1;
    }
    let psnr = match (pixels, error) {
        (0, _) => 0.0,
        (_, 0.0) => f64::INFINITY,
        _ => 10.0 * (255.0f64 * 255.0 / (error / (3 * pixels) as f64)).log10(),
    };
    (psnr, pixels)
}

/// The image's colour at texture coordinates `uv`, bilinear between texel centres, clamped
/// at the edges.
fn bilinear(image: &RgbaImage, uv: Vec2) -> [f32; 3] {
    let (w, h) = (image.width() as f32, image.height() as f32);
    let p = Vec2::new(uv.x * w - 0.5, uv.y * h - 0.5);
    let base = p.floor();
    let f = p - base;
    let texel = |dx: f32, dy: f32| {
        let x = (base.x + dx).clamp(0.0, w - 1.0) as u32;
        let y = (base.y + dy).clamp(0.0, h - 1.0) as u32;
        image.get_pixel(x, y).0
    };
    let (a, b, c, d) = (
        texel(0.0, 0.0),
        texel(1.0, 0.0),
        texel(0.0, 1.0),
        texel(1.0, 1.0),
    );
    std::array::from_fn(|k| {
        let top = a[k] as f32 * (1.0 - f.x) + b[k] as f32 * f.x;
        let bottom = c[k] as f32 * (1.0 - f.x) + d[k] as f32 * f.x;
        top * (1.0 - f.y) + bottom * f.y
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_carried_past_the_outline() {
        // A red square on blue; only the square is known.
        let mut image = RgbaImage::from_pixel(9, 9, Rgba([0, 0, 255, 255]));
        let mut known = vec![false; 81];
        for y in 3..6 {
            for x in 3..6 {
                image.put_pixel(x, y, Rgba([200, 10, 10, 255]));
                known[(y * 9 + x) as usize] = true;
            }
        }
        carry_colours_out(&mut image, known, 2);
        // Two rings out are red too; the corner, three rings out, keeps its blue.
        assert_eq!(image.get_pixel(1, 4).0, [200, 10, 10, 255]);
        assert_eq!(image.get_pixel(1, 1).0, [200, 10, 10, 255]);
        assert_eq!(image.get_pixel(0, 0).0, [0, 0, 255, 255]);
    }

    #[test]
    fn the_inset_region_keeps_pixels_far_from_the_outside() {
        // A 7 × 7 square of known pixels with a ring of unknown around it (9 × 9).
        let known: Vec<bool> = (0..81)
            .map(|i| (1..8).contains(&(i % 9)) && (1..8).contains(&(i / 9)))
            .collect();
        let inner = inset_region(&known, 9, 9, 3);
        let kept: Vec<u32> = (0..81).filter(|&i| inner[i as usize]).collect();
        // Three pixels in from the unknown ring: the 3 × 3 centre.
        assert_eq!(kept, vec![30, 31, 32, 39, 40, 41, 48, 49, 50]);
    }

    #[test]
    fn bilinear_sampling_hits_texel_centres() {
        let image = RgbaImage::from_fn(2, 1, |x, _| Rgba([x as u8 * 100, 0, 0, 255]));
        assert_eq!(bilinear(&image, Vec2::new(0.25, 0.5))[0], 0.0);
        assert_eq!(bilinear(&image, Vec2::new(0.75, 0.5))[0], 100.0);
        assert_eq!(bilinear(&image, Vec2::new(0.5, 0.5))[0], 50.0);
    }
}
