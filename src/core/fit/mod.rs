//! Fitting the template to the picture (§4): silhouette, skin (held inside the outline,
//! then unfolded), skeleton, thickness.

pub mod inside;
mod quadratic;
pub mod silhouette;
pub mod skeleton;
pub mod skin;
mod supernodal;
pub mod thickness;
pub mod unfold;
pub mod untangle;

/// A test mesh: a grid of vertices split into triangles.
#[cfg(test)]
pub(crate) mod test_grid {
    use bevy::math::Vec3;

    /// A grid of `n`×`n` vertices, 10 px apart, split into triangles.
    pub fn grid(n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let positions = (0..n * n)
            .map(|i| Vec3::new((i % n) as f32, (i / n) as f32, 0.0) * 10.0)
            .collect();
        let mut triangles = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let a = y * n + x;
                triangles.push([a, a + 1, a + n + 1]);
                triangles.push([a, a + n + 1, a + n]);
            }
        }
        (positions, triangles)
    }

    /// The vertices on the grid's border.
    pub fn border(n: u32) -> Vec<u32> {
        (0..n * n)
            .filter(|i| i % n == 0 || i % n == n - 1 || i / n == 0 || i / n == n - 1)
            .collect()
    }
}
