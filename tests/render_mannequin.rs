//! The mannequin, loaded by Bevy's glTF loader, rendered headless on a lit stage: its pixels
//! cover what its projection predicts, and its shadow darkens the ground where the sun puts it.

use crate::common::{
    RENDER_LOCK, asset_dir, first_primitive, gpu_or_skip, is_clay, luminance, output_dir,
};
use bevy::{mesh::skinning::SkinnedMesh, prelude::*, world_serialization::WorldAssetRoot};
use bevy_picture_character::{
    defaults::paths,
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, Stage},
};

const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    target: Res<HeadlessTarget>,
    assets: Res<AssetServer>,
) {
    Stage::default().spawn(
        &mut commands,
        &mut meshes,
        &mut materials,
        Some(target.render_target()),
    );
    commands.spawn(WorldAssetRoot(
        assets.load(GltfAssetLabel::Scene(0).from_asset(paths::MANNEQUIN)),
    ));
}

/// A pixel mask, row-major.
struct Mask {
    bits: Vec<bool>,
}

impl Mask {
    fn new() -> Self {
        Mask {
            bits: vec![false; (WIDTH * HEIGHT) as usize],
        }
    }

    fn from_fn(f: impl Fn(u32, u32) -> bool) -> Self {
        let mut mask = Mask::new();
        for y in 0..HEIGHT {
            for x in 0..WIDTH {
                mask.bits[(y * WIDTH + x) as usize] = f(x, y);
            }
        }
        mask
    }

    fn get(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && x < WIDTH as i64
            && y < HEIGHT as i64
            && self.bits[(y * WIDTH as i64 + x) as usize]
    }

    fn count(&self) -> usize {
        self.bits.iter().filter(|&&b| b).count()
    }

    /// Fills the pixels whose centres lie inside the triangle (either winding).
    fn fill_triangle(&mut self, [a, b, c]: [Vec2; 3]) {
        let lo = a.min(b).min(c).floor().max(Vec2::ZERO);
        let hi = a
            .max(b)
            .max(c)
            .ceil()
            .min(Vec2::new(WIDTH as f32, HEIGHT as f32));
        let edge = |p: Vec2, q: Vec2, r: Vec2| (q - p).perp_dot(r - p);
        let area = edge(a, b, c);
        if area.abs() < 1e-9 {
            return;
        }
        for y in lo.y as u32..hi.y as u32 {
            for x in lo.x as u32..hi.x as u32 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let (w0, w1, w2) = (edge(b, c, p), edge(c, a, p), edge(a, b, p));
                if (w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0) == (area > 0.0)
                    && (w0 <= 0.0 && w1 <= 0.0 && w2 <= 0.0) == (area < 0.0)
                {
                    self.bits[(y * WIDTH + x) as usize] = true;
                }
            }
        }
    }

    /// Pixels within `r` of a set pixel (a square neighbourhood).
    fn dilated(&self, r: i64) -> Mask {
        Mask::from_fn(|x, y| {
            (-r..=r).any(|dy| (-r..=r).any(|dx| self.get(x as i64 + dx, y as i64 + dy)))
        })
    }

    /// Pixels whose whole neighbourhood of radius `r` is set.
    fn eroded(&self, r: i64) -> Mask {
        Mask::from_fn(|x, y| {
            (-r..=r).all(|dy| (-r..=r).all(|dx| self.get(x as i64 + dx, y as i64 + dy)))
        })
    }
}

/// The stage camera's world-to-clip matrix, as Bevy builds it for this frame size.
fn clip_from_world(stage: &Stage) -> Mat4 {
    let projection = stage.projection();
    let clip_from_view = Mat4::perspective_infinite_reverse_rh(
        projection.fov,
        WIDTH as f32 / HEIGHT as f32,
        projection.near,
    );
    clip_from_view * stage.camera_transform().to_matrix().inverse()
}

/// Projects world points to pixel coordinates through the stage's camera.
fn projector(stage: &Stage) -> impl Fn(Vec3) -> Vec2 {
    let clip_from_world = clip_from_world(stage);
    move |p| {
        let ndc = clip_from_world.project_point3(p);
        Vec2::new(
            (ndc.x + 1.0) * 0.5 * WIDTH as f32,
            (1.0 - ndc.y) * 0.5 * HEIGHT as f32,
        )
    }
}

/// Whether the pixel's centre sees the ground plane (away from its edges).
fn ground_finder(stage: &Stage) -> impl Fn(u32, u32) -> bool {
    let world_from_clip = clip_from_world(stage).inverse();
    let eye = stage.camera_position;
    let limit = stage.ground_half_size - 0.5;
    move |x, y| {
        let ndc = Vec2::new(
            (x as f32 + 0.5) / WIDTH as f32 * 2.0 - 1.0,
            1.0 - (y as f32 + 0.5) / HEIGHT as f32 * 2.0,
        );
        let towards = world_from_clip.project_point3(ndc.extend(0.5)) - eye;
        if towards.y >= 0.0 {
            return false;
        }
        let hit = eye + towards * (-eye.y / towards.y);
        hit.x.abs() < limit && hit.z.abs() < limit
    }
}

/// The mannequin's triangles in its rest pose, from the file.
fn mannequin_triangles() -> Vec<[Vec3; 3]> {
    let (positions, indices) = first_primitive(&asset_dir().join(paths::MANNEQUIN));
    indices
        .chunks_exact(3)
        .map(|t| [0, 1, 2].map(|k| positions[t[k] as usize]))
        .collect()
}

#[test]
fn mannequin_renders_lit_and_shadowed_where_predicted() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !gpu_or_skip("mannequin_renders_lit_and_shadowed_where_predicted") {
        return;
    }
    let settings = HeadlessSettings {
        width: WIDTH,
        height: HEIGHT,
        asset_folder: asset_dir().display().to_string(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        app.add_systems(Startup, setup);
    })
    .expect("start the headless renderer");
    let spawned = renderer.update_until(600, |world| {
        world.query::<&SkinnedMesh>().iter(world).next().is_some()
    });
    assert!(spawned, "Bevy never spawned the mannequin's skinned mesh");
    // A few frames for the render world to prepare the mesh, the skin and the shadow map.
    for _ in 0..4 {
        renderer.update();
    }
    let picture = renderer
        .capture_png(&output_dir().join("mannequin.png"))
        .expect("capture the frame");

    let stage = Stage::default();
    let project = projector(&stage);
    let triangles = mannequin_triangles();

    // Coverage: the rendered clay pixels against the rasterised projection.
    let mut predicted = Mask::new();
    for t in &triangles {
        predicted.fill_triangle(t.map(&project));
    }
    let rendered = Mask::from_fn(|x, y| is_clay(&picture, x, y));
    let (p, r) = (predicted.count(), rendered.count());
    let both = predicted
        .bits
        .iter()
        .zip(&rendered.bits)
        .filter(|(a, b)| **a && **b)
        .count();
    let iou = both as f64 / (p + r - both) as f64;
    eprintln!("coverage: predicted {p} px, rendered {r} px, IoU {iou:.3}");
    assert!(
        p > 5_000,
        "the mannequin should fill a good part of the frame ({p} px)"
    );
    assert!(
        (r as f64 - p as f64).abs() / (p as f64) < 0.04,
        "rendered {r} px vs predicted {p} px"
    );
    assert!(
        iou > 0.93,
        "rendered and predicted silhouettes overlap only {iou:.3}"
    );

    // Shadow: the mannequin cast along the sun onto y = 0, then seen by the camera.
    let sun = stage.sun_direction.normalize();
    let mut shadow = Mask::new();
    for t in &triangles {
        shadow.fill_triangle(t.map(|p| project(p + sun * (-p.y / sun.y))));
    }
    let near_character = predicted.dilated(3);
    let in_shadow = shadow.eroded(3);
    let far_from_shadow = shadow.dilated(8);
    let on_ground = ground_finder(&stage);
    let (mut shadowed, mut lit) = (Vec::new(), Vec::new());
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            let (xi, yi) = (x as i64, y as i64);
            if near_character.get(xi, yi) || !on_ground(x, y) {
                continue;
            }
            if in_shadow.get(xi, yi) {
                shadowed.push(luminance(&picture, x, y));
            } else if !far_from_shadow.get(xi, yi) {
                lit.push(luminance(&picture, x, y));
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (shadow_mean, lit_mean) = (mean(&shadowed), mean(&lit));
    eprintln!(
        "ground: shadow {:.1} over {} px, lit {:.1} over {} px",
        shadow_mean,
        shadowed.len(),
        lit_mean,
        lit.len()
    );
    assert!(
        shadowed.len() > 500,
        "the shadow should be in view ({} px)",
        shadowed.len()
    );
    assert!(
        shadow_mean < 0.75 * lit_mean,
        "shadowed ground ({shadow_mean:.1}) should be much darker than lit ground ({lit_mean:.1})"
    );
}
