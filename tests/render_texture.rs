//! The textured fitted character rendered by Bevy, head-on through an orthographic camera
//! that is the fitting view, with an unlit material: over the pixels inside both the mask and
//! the rendered character it shows the picture (issue 5's front fidelity, ≥ 28 dB). The CPU's
//! `texture_psnr` is reported beside it: it is exact (infinite) by construction, each pixel
//! sampling its own texel centre, while the GPU's 8-bit sRGB filtering rounds a little.
//! Seen from behind, the back shows the picture mirrored and none of its background. And lit,
//! with its material, it is rendered turning round: front, three-quarter, side and back.

use crate::common::{
    AnnotatedFit, RENDER_LOCK, asset_dir, gpu_or_skip, luminance, output_dir,
    textured_mannequin_fits,
};
use bevy::{
    camera::ScalingMode, core_pipeline::tonemapping::Tonemapping, prelude::*, render::view::Msaa,
};
use bevy_picture_character::{
    character::{character_material, character_mesh, texture_image},
    core::{
        FittedCharacter,
        texture::{CharacterTexture, masked_psnr, texture_psnr},
    },
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget},
};
use image::RgbaImage;
use std::f32::consts::PI;

/// The clear colour, which no drawing uses.
const BACKDROP: [u8; 3] = [255, 0, 255];

#[derive(Resource)]
struct Scene {
    mesh: Mesh,
    image: Image,
    /// The orthographic camera, and the width and height (metres) it sees.
    camera: Transform,
    size: Vec2,
    /// Lit with the character's material and a light over the camera's shoulder, or unlit
    /// (the texture's colours exactly).
    lit: bool,
}

fn setup(
    mut commands: Commands,
    scene: Res<Scene>,
    target: Res<HeadlessTarget>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    commands.spawn((
        Camera3d::default(),
        Camera {
            clear_color: ClearColorConfig::Custom(Color::srgb_u8(
                BACKDROP[0],
                BACKDROP[1],
                BACKDROP[2],
            )),
            ..default()
        },
        target.render_target(),
        Projection::from(OrthographicProjection {
            scaling_mode: ScalingMode::Fixed {
                width: scene.size.x,
                height: scene.size.y,
            },
            near: -100.0,
            far: 100.0,
            ..OrthographicProjection::default_3d()
        }),
        Tonemapping::None,
        Msaa::Off,
        scene.camera,
    ));
    let texture = images.add(scene.image.clone());
    let material = if scene.lit {
        // From above, behind the camera's left shoulder, turning with it.
        commands.spawn((
            DirectionalLight {
                illuminance: 8000.0,
                ..default()
            },
            Transform::from_rotation(
                scene.camera.rotation * Quat::from_euler(EulerRot::YXZ, -0.6, -0.7, 0.0),
            ),
        ));
        commands.insert_resource(GlobalAmbientLight {
            brightness: 600.0,
            ..default()
        });
        character_material(texture)
    } else {
        StandardMaterial {
            base_color_texture: Some(texture),
            unlit: true,
            ..default()
        }
    };
    commands.spawn((
        Mesh3d(meshes.add(scene.mesh.clone())),
        MeshMaterial3d(materials.add(material)),
    ));
}

/// Renders the textured fit at the picture's size, the camera turned `turn` radians round
/// the character from the fitting view (π: from behind, the picture mirrored).
fn render(
    fitted: &FittedCharacter,
    texture: &CharacterTexture,
    picture: &RgbaImage,
    turn: f32,
    lit: bool,
    name: &str,
) -> RgbaImage {
    let (w, h) = picture.dimensions();
    let view = fitted.view;
    let centre = view.unproject(Vec3::new(w as f32 / 2.0, h as f32 / 2.0, 0.0));
    let centre = Vec3::new(centre.x, centre.y, 0.0);
    let eye = centre + Quat::from_rotation_y(turn) * Vec3::new(0.0, 0.0, 10.0);
    let scene = Scene {
        mesh: character_mesh(&fitted.model, Some(texture)),
        image: texture_image(texture),
        camera: Transform::from_translation(eye).looking_at(centre, Vec3::Y),
        size: Vec2::new(w as f32, h as f32) / view.scale,
        lit,
    };
    let settings = HeadlessSettings {
        width: w,
        height: h,
        asset_folder: asset_dir().display().to_string(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        app.insert_resource(scene).add_systems(Startup, setup);
    })
    .expect("start the headless renderer");
    for _ in 0..3 {
        renderer.update();
    }
    renderer
        .capture_png(&output_dir().join(name))
        .expect("capture the frame")
}

/// The mean colour of the picture outside the mask.
fn background_colour(
    picture: &RgbaImage,
    mask: &bevy_picture_character::core::contour::CoverageMask,
) -> [f32; 3] {
    let (mut sum, mut count) = ([0.0f32; 3], 0.0f32);
    for (x, y, p) in picture.enumerate_pixels() {
        if mask.get(x as i64, y as i64) == 0.0 {
            for (s, &c) in sum.iter_mut().zip(&p.0) {
                *s += c as f32;
            }
            count += 1.0;
        }
    }
    sum.map(|s| s / count.max(1.0))
}

#[test]
fn the_textured_character_rendered_head_on_shows_the_picture() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !gpu_or_skip("the_textured_character_rendered_head_on_shows_the_picture") {
        return;
    }
    for (name, fit, texture) in textured_mannequin_fits(
        "the_textured_character_rendered_head_on_shows_the_picture",
        &["char1", "char2", "char4"],
    ) {
        let AnnotatedFit {
            picture,
            mask,
            fitted,
            ..
        } = fit;
        let rendered = render(
            &fitted,
            &texture,
            &picture,
            0.0,
            false,
            &format!("front_{name}.png"),
        );
        let back = render(
            &fitted,
            &texture,
            &picture,
            PI,
            false,
            &format!("back_{name}.png"),
        );
        let background = background_colour(&picture, &mask);
        let (mut character, mut like_background) = (0usize, 0usize);
        for p in back.pixels() {
            if p.0[..3] == BACKDROP {
                continue;
            }
            character += 1;
            let d: f32 = (0..3)
                .map(|c| (p.0[c] as f32 - background[c]).powi(2))
                .sum::<f32>()
                .sqrt();
            if d < 10.0 {
                like_background += 1;
            }
        }
        let background_share = like_background as f64 / character.max(1) as f64;
        eprintln!(
            "{name}: from behind, {:.2}% of the character's pixels are the picture's background colour",
            background_share * 100.0
        );
        let (gpu, pixels) = masked_psnr(&rendered, &picture, &mask, |p| p.0[..3] != BACKDROP);
        let cpu = texture_psnr(&picture, &mask, &fitted, &texture);
        eprintln!(
            "{name}: front PSNR {gpu:.1} dB rendered over {pixels} pixels; {cpu:.1} dB drawn on the CPU"
        );
        assert!(pixels > 1000, "{name}: only {pixels} pixels rendered");
        assert!(gpu >= 28.0, "{name}: rendered PSNR {gpu:.1} dB");
    }
}

#[test]
fn the_lit_character_turns_round() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !gpu_or_skip("the_lit_character_turns_round") {
        return;
    }
    for (name, fit, texture) in textured_mannequin_fits("the_lit_character_turns_round", &["char1"])
    {
        let AnnotatedFit {
            picture, fitted, ..
        } = fit;
        let mut widths = Vec::new();
        for (view, turn) in [
            ("front", 0.0),
            ("three_quarter", PI / 4.0),
            ("side", PI / 2.0),
            ("back", PI),
        ] {
            let frame = render(
                &fitted,
                &texture,
                &picture,
                turn,
                true,
                &format!("turntable_{name}_{view}.png"),
            );
            let drawn: Vec<(u32, u32)> = frame
                .enumerate_pixels()
                .filter(|(_, _, p)| p.0[..3] != BACKDROP)
                .map(|(x, y, _)| (x, y))
                .collect();
            let (left, right) = drawn
                .iter()
                .fold((u32::MAX, 0), |(l, r), &(x, _)| (l.min(x), r.max(x)));
            let lit = drawn
                .iter()
                .map(|&(x, y)| luminance(&frame, x, y))
                .sum::<f64>()
                / drawn.len().max(1) as f64;
            eprintln!(
                "{name}, {view}: {} pixels, {} wide, mean luminance {lit:.0}",
                drawn.len(),
                right.saturating_sub(left)
            );
            assert!(
                drawn.len() > 1000,
                "{name}, {view}: only {} pixels",
                drawn.len()
            );
            assert!(lit > 40.0, "{name}, {view}: too dark ({lit:.0})");
            widths.push(right.saturating_sub(left));
        }
        // Seen from the side the character has the thickness §4.4 gave it: less than its
        // width from the front, but not a sheet.
        let (front, side) = (widths[0] as f32, widths[2] as f32);
        assert!(
            side < front && side > 0.1 * front,
            "{name}: side {side}, front {front}"
        );
    }
}
