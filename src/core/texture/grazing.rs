//! Surfaces the fitting view sees at a grazing angle — the sides of the arms, the legs and the
//! body, where the surface turns away towards the silhouette — take all their texture from a
//! band of the picture a few pixels wide along the outline: the outline's stroke, stretched
//! over the whole side when the character is seen from anywhere else (the paper's own stated
//! limitation, §6). Each such vertex gets a second set of texture coordinates: the nearest
//! texel that the fitting view saw squarely (under front triangles facing it at most
//! [`SQUARE`]'s angle away) and that lies a stroke's width inside the outline. The
//! character's material ([`crate::draw::CharacterMaterial`]) shows the first set where
//! the texture is not stretched on screen — the fitting view itself, exactly — and the second
//! where it is.

use super::head::Crop;
use super::nearest_marked_for;
use crate::core::raster::sample_spans;
use crate::core::template::TriMesh;
use bevy::math::Vec2;

/// A vertex is seen at a grazing angle when its unit normal's component towards the viewer
/// is at most this (53° or more from the view: its texels stretch 1.7 times or more): it
/// takes the well-seen texel's coordinates.
pub const GRAZING: f32 = 0.6;

/// A vertex whose normal's component towards the viewer is at least this (26° or less from
/// the view) keeps its own coordinates; between this and [`GRAZING`] it takes a share of the
/// way to the well-seen texel, so that the coordinates vary smoothly over the surface.
pub const SQUARE: f32 = 0.9;

/// The second texture coordinates of `mesh`'s vertices, given their first ones `uvs` over
/// `crop`: those seen at a grazing angle move to the nearest texel seen squarely inside the
/// character's stroke ([`Crop::inside`]), those seen squarely keep theirs.
pub fn well_seen_uvs(mesh: &TriMesh, uvs: &[Vec2], crop: &Crop) -> Vec<Vec2> {
    let size = Vec2::new(crop.width as f32, crop.height as f32);
    let normals = mesh.vertex_normals();
    let square: Vec<[Vec2; 3]> = mesh
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&v| normals[v as usize].z >= SQUARE))
        .map(|t| t.map(|v| uvs[v as usize] * size))
        .collect();
    let mut well_seen = crop.inside.to_vec();
    let mut seen_squarely = vec![false; well_seen.len()];
    sample_spans(crop.width, crop.height, &square, 1, |_, y, first, last| {
        let row = (y * crop.width) as usize;
        seen_squarely[row + first as usize..=row + last as usize].fill(true);
    });
    for (well, &square) in well_seen.iter_mut().zip(&seen_squarely) {
        *well &= square;
    }
    if !well_seen.iter().any(|&w| w) {
        return uvs.to_vec();
    }
    // Each vertex's share of the way to the well-seen texel, and its own texel.
    let moving: Vec<(f32, usize)> = uvs
        .iter()
        .zip(&normals)
        .map(|(&uv, normal)| {
            let share = ((SQUARE - normal.z.abs()) / (SQUARE - GRAZING)).clamp(0.0, 1.0);
            let texel = (uv * size).floor().clamp(Vec2::ZERO, size - 1.0);
            (
                share,
                (texel.y as u32 * crop.width + texel.x as u32) as usize,
            )
        })
        .collect();
    let wanted = moving
        .iter()
        .filter(|&&(share, _)| share > 0.0)
        .map(|&(_, texel)| texel);
    let nearest = nearest_marked_for(crop.width, crop.height, &well_seen, wanted);
    uvs.iter()
        .zip(moving)
        .map(|(&uv, (share, texel))| match nearest[texel] {
            Some(t) if share > 0.0 => uv.lerp(crop.uv_of(t), share),
            _ => uv,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Vec3;

    #[test]
    fn only_grazing_vertices_move_inside_the_stroke_to_what_was_seen_squarely() {
        // A 20 × 20 crop whose character is the square from 2 to 18. A triangle facing the
        // viewer from the outline at (2.5, 10.5) to the right edge, and one seen edge-on.
        let character: Vec<bool> = (0..400)
            .map(|i| (2..18).contains(&(i % 20)) && (2..18).contains(&(i / 20)))
            .collect();
        let inside = crate::core::texture::inset_region(&character, 20, 20, 3);
        let crop = Crop {
            width: 20,
            height: 20,
            origin: Vec2::ZERO,
            inside: &inside,
        };
        let positions = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(5.0, 0.0, 1.0),
            Vec3::new(5.0, 1.0, 0.0),
        ];
        let mesh = TriMesh {
            positions,
            // Vertices 0 to 2 face +z, 3 to 5 face +x.
            triangles: vec![[0, 1, 2], [3, 5, 4]],
            bridges: Vec::new(),
        };
        let on_outline = Vec2::new(2.5, 10.5);
        let uvs: Vec<Vec2> = [
            on_outline,
            Vec2::new(18.0, 2.0),
            Vec2::new(18.0, 18.0),
            on_outline,
            on_outline,
            on_outline,
        ]
        .map(|p| p / 20.0)
        .into();
        let moved = well_seen_uvs(&mesh, &uvs, &crop);
        // The facing vertices keep their coordinates; the edge-on ones move three pixels in
        // from the outside (x = 1), into the facing triangle: x = 4, two pixels away.
        assert_eq!(&moved[..3], &uvs[..3]);
        for texel in moved[3..].iter().map(|&uv| uv * 20.0) {
            assert_eq!(texel.x, 4.5);
            assert!((texel.y - 10.5).abs() <= 1.0, "{texel}");
        }

        // The inset square's pixels nearest the outline point, but outside every facing
        // triangle, do not count: with the facing triangle far off to the right, the nearest
        // well-seen texel is its tip.
        let right: Vec<Vec2> = [
            Vec2::new(12.0, 10.5),
            Vec2::new(18.0, 2.0),
            Vec2::new(18.0, 18.0),
        ]
        .map(|p| p / 20.0)
        .into();
        let uvs_right: Vec<Vec2> = right
            .iter()
            .copied()
            .chain(uvs[3..].iter().copied())
            .collect();
        let far = well_seen_uvs(&mesh, &uvs_right, &crop)[4] * 20.0;
        assert!(far.x >= 12.0, "{far}");

        // Halfway between square and edge-on, a share of the way there.
        let tilted = TriMesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(0.0, 1.0, -1.0),
                Vec3::new(9.0, 0.0, 0.0),
                Vec3::new(10.0, 0.0, 0.0),
                Vec3::new(9.0, 1.0, 0.0),
            ],
            // Vertices 0 to 2 tilted (normal (0, 1, 1)/√2), 3 to 5 facing the viewer.
            triangles: vec![[0, 1, 2], [3, 4, 5]],
            bridges: Vec::new(),
        };
        let uvs_tilted: Vec<Vec2> = [uvs[3], uvs[4], uvs[5], uvs[0], uvs[1], uvs[2]].into();
        let half = well_seen_uvs(&tilted, &uvs_tilted, &crop)[0] * 20.0;
        let share = (SQUARE - std::f32::consts::FRAC_1_SQRT_2) / (SQUARE - GRAZING);
        assert!((half.x - (2.5 + share * 2.0)).abs() < 1e-3, "{half}");
    }
}
