//! The back of the head: projected from the front, it would show the face mirrored. Instead
//! it takes the colours of the head's outline as drawn (the hair round the top and the
//! sides): each vertex on the back of the head takes the texel nearest it along the drawn
//! head's part of the character's outline, a stroke's width inside it so that it is hair and
//! not outline. The head is found from the skin: the vertices
//! weighted mostly to the head joint and the joints below it.

use super::{back_vertices, faces_viewer, nearest_marked_for};
use crate::core::body::Body;
use crate::core::raster::sample_spans;
use crate::core::template::TemplateModel;
use crate::core::view::FittingView;
use bevy::math::Vec2;

/// A vertex belongs to the head when at least this much of its weight is on the head's joints.
const HEAD_WEIGHT: f32 = 0.5;

/// A crop of the picture that the texture is made of: its size, its top-left corner in the
/// picture, and which of its pixels are the character's, a stroke's width in from its
/// outline and more ([`super::inset_region`]: the first pixels past the stroke).
pub struct Crop<'a> {
    pub width: u32,
    pub height: u32,
    pub origin: Vec2,
    pub inside: &'a [bool],
}

impl Crop<'_> {
    /// The index of the crop's pixel under `p` (crop pixels), if `p` is on the crop.
    pub fn pixel_at(&self, p: Vec2) -> Option<usize> {
        let (x, y) = (p.x.floor(), p.y.floor());
        (x >= 0.0 && y >= 0.0 && x < self.width as f32 && y < self.height as f32)
            .then(|| (y as u32 * self.width + x as u32) as usize)
    }

    /// For each vertex and the crop's pixel under it, the texture coordinates of the
    /// `marked` pixel nearest that one; vertices with none marked are left out.
    pub fn nearest_uvs(&self, marked: &[bool], pixels: Vec<(u32, usize)>) -> Vec<(u32, Vec2)> {
        let wanted = pixels.iter().map(|&(_, at)| at);
        let nearest = nearest_marked_for(self.width, self.height, marked, wanted);
        pixels
            .into_iter()
            .filter_map(|(v, at)| Some((v, self.uv_of(nearest[at]?))))
            .collect()
    }

    /// The texture coordinates of the centre of the crop's pixel `index`.
    pub fn uv_of(&self, index: u32) -> Vec2 {
        let centre = Vec2::new((index % self.width) as f32, (index / self.width) as f32) + 0.5;
        centre / Vec2::new(self.width as f32, self.height as f32)
    }
}

/// New texture coordinates (over the crop) for the vertices on the back of the head, or
/// none where the model has no head joint or its head is not drawn.
pub fn back_of_head(
    model: &TemplateModel,
    body: &Body,
    view: &FittingView,
    crop: &Crop,
) -> Vec<(u32, Vec2)> {
    let neck = body.head_root();
    let (Some(skeleton), Some(skin), Some(head)) = (&model.skeleton, &model.skin, neck) else {
        return Vec::new();
    };
    // The neck joint (or the head's, where there is no neck) and every joint below it: a
    // drawn head is often larger than the template's, and the fit then lays the template's
    // neck over the drawn face.
    let below_head: Vec<bool> = (0..skeleton.joints.len())
        .map(|mut j| {
            loop {
                if j == head {
                    break true;
                }
                match skeleton.joints[j].parent {
                    Some(p) => j = p,
                    None => break false,
                }
            }
        })
        .collect();
    let is_head: Vec<bool> = skin
        .joints
        .iter()
        .zip(&skin.weights)
        .map(|(joints, weights)| {
            let on_head: f32 = (0..4)
                .filter(|&k| below_head.get(joints[k] as usize) == Some(&true))
                .map(|k| weights[k])
                .sum();
            on_head >= HEAD_WEIGHT
        })
        .collect();
    let mesh = &model.mesh;
    let place = |v: u32| view.project_xy(mesh.positions[v as usize]) - crop.origin;

    // The head as drawn: its front triangles' pixels, on the character, a stroke's width in.
    let front: Vec<[Vec2; 3]> = mesh
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&v| is_head[v as usize]) && faces_viewer(mesh, t))
        .map(|t| t.map(place))
        .collect();
    let mut drawn = vec![false; (crop.width * crop.height) as usize];
    sample_spans(crop.width, crop.height, &front, 1, |_, y, first, last| {
        for x in first..=last {
            drawn[(y * crop.width + x) as usize] = true;
        }
    });
    // Its edge along the character's outline (the hair round the top and sides), a stroke's
    // width in; the edge it shares with the neck does not count.
    let edge: Vec<bool> = region_edge(crop.inside, crop.width, crop.height)
        .into_iter()
        .zip(&drawn)
        .map(|(e, &d)| e && d)
        .collect();
    if !edge.iter().any(|&e| e) {
        return Vec::new();
    }
    let back = back_vertices(mesh);
    let on_the_back: Vec<(u32, usize)> = (0..mesh.positions.len() as u32)
        .filter(|&v| is_head[v as usize] && back[v as usize])
        .filter_map(|v| Some((v, crop.pixel_at(place(v))?)))
        .collect();
    crop.nearest_uvs(&edge, on_the_back)
}

/// The marked pixels with an unmarked (or missing) 4-neighbour.
fn region_edge(marked: &[bool], width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            marked[i as usize]
                && [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|&(dx, dy)| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx < 0 || ny < 0 || nx >= w || ny >= h || !marked[(ny * w + nx) as usize]
                })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_region_s_edge_is_its_pixels_beside_the_outside() {
        // The 3 × 3 centre of a 9 × 9 grid: all but its middle pixel are on its edge.
        let centre: Vec<bool> = (0..81)
            .map(|i| (3..6).contains(&(i % 9)) && (3..6).contains(&(i / 9)))
            .collect();
        let edge = region_edge(&centre, 9, 9);
        assert_eq!(edge.iter().filter(|&&e| e).count(), 8);
        assert!(!edge[40]);
    }
}
