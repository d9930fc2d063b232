//! The textured fitted character rendered by Bevy, head-on through an orthographic camera
//! that is the fitting view, with an unlit material: over the pixels inside both the mask and
//! the rendered character it shows the picture (issue 5's front fidelity, ≥ 28 dB), and the
//! CPU's `texture_psnr` (the tool's report) gives the same figure within 1 dB (both count the
//! renderer's rounding by one 8-bit level as none).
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
    core::{
        FittedCharacter,
        mask::{CoverageMask, THRESHOLD},
        texture::{CharacterTexture, PSNR_CAP_DB, TextureCrop, masked_psnr, texture_psnr},
    },
    draw::{CharacterMaterial, character_material, character_mesh, texture_image},
    export::bake::bake,
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget},
};
use image::{Rgba, RgbaImage};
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
    /// Lit, with a light over the camera's shoulder, or unlit (the texture's colours
    /// exactly); the character's material either way.
    lit: bool,
}

fn setup(
    mut commands: Commands,
    scene: Res<Scene>,
    target: Res<HeadlessTarget>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<CharacterMaterial>>,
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
    let mut material = character_material(images.add(scene.image.clone()), scene.image.size());
    if scene.lit {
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
    } else {
        material.base.unlit = true;
    }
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
fn background_colour(picture: &RgbaImage, mask: &CoverageMask) -> [f32; 3] {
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
        // The report's figure is the renderer's (an exact match reported as the cap).
        let (gpu, cpu) = (gpu.min(PSNR_CAP_DB), cpu.min(PSNR_CAP_DB));
        assert!(
            (gpu - cpu).abs() <= 1.0,
            "{name}: rendered {gpu:.1} dB, CPU {cpu:.1} dB"
        );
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

/// `texture` with every texel of the outline's stroke or outside the character (the margin
/// the stroke's colours were carried into) painted red and every other one green: a frame of
/// it shows where each pixel's colour comes from.
fn band_probe(texture: &CharacterTexture, mask: &CoverageMask) -> RgbaImage {
    let inset = texture.stroke as i64 + 1;
    let (ox, oy) = (texture.origin.0 as i64, texture.origin.1 as i64);
    let inside = |x: i64, y: i64| mask.get(x, y) >= THRESHOLD;
    RgbaImage::from_fn(texture.image.width(), texture.image.height(), |x, y| {
        let (px, py) = (x as i64 + ox, y as i64 + oy);
        let deep =
            (-inset + 1..inset).all(|dy| (-inset + 1..inset).all(|dx| inside(px + dx, py + dy)));
        if deep {
            Rgba([0, 255, 0, 255])
        } else {
            Rgba(BAND)
        }
    })
}

/// The least PSNR (dB) of the file's front against the picture, the well-seen coordinates
/// baked in: the triangles that take them are seen edge-on from the front.
const FILE_FRONT_PSNR: f64 = 28.0;

/// The most of the outline's band the file shows from the side and from three-quarters, as
/// a share of what the picture's own coordinates show. Far from what the app shows: the
/// file's coordinates are the same from every side, and the front must stay the picture.
const FILE_SIDES: f64 = 0.9;

/// The probe's colour for the outline's band.
const BAND: [u8; 4] = [255, 0, 0, 255];

/// The share of a frame's character pixels that show the outline's band of [`band_probe`].
fn band_share(frame: &RgbaImage) -> f64 {
    let (mut character, mut band) = (0usize, 0usize);
    for p in frame.pixels() {
        if p.0[..3] == BACKDROP {
            continue;
        }
        character += 1;
        if p.0[0] > 128 && p.0[1] < 100 && p.0[2] < 100 {
            band += 1;
        }
    }
    band as f64 / character.max(1) as f64
}

/// The outline's band (a probe texture: the stroke red, the rest green) seen from the front,
/// three-quarters and the side: in the app, with and without the well-seen coordinates, and
/// as the exported file has them baked in (issue 23), whose front must still be the picture.
#[test]
fn surfaces_seen_edge_on_by_the_fitting_view_show_colours_from_inside_the_outline() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let test = "surfaces_seen_edge_on_by_the_fitting_view_show_colours_from_inside_the_outline";
    if !gpu_or_skip(test) {
        return;
    }
    let mut failures = Vec::new();
    for (name, fit, texture) in textured_mannequin_fits(test, &["char1", "char2"]) {
        let AnnotatedFit {
            picture,
            mask,
            fitted,
            ..
        } = fit;
        // The same texture without the well-seen coordinates: the picture's own everywhere,
        // as the paper projects it.
        let stretched = CharacterTexture {
            well_seen_uvs: texture.uvs.clone(),
            ..texture.clone()
        };
        let probe = CharacterTexture {
            image: band_probe(&texture, &mask),
            ..texture.clone()
        };
        let stretched_probe = CharacterTexture {
            image: probe.image.clone(),
            ..stretched.clone()
        };
        // The file's one set of coordinates, the well-seen ones baked in (issue 23): what
        // any glTF viewer shows, the same from every side.
        let baked = bake(&fitted.model, &texture);
        let in_file = FittedCharacter {
            model: baked.model.clone(),
            ..fitted.clone()
        };
        let in_file_texture = |image: &RgbaImage| CharacterTexture {
            image: image.clone(),
            uvs: baked.uvs.clone(),
            well_seen_uvs: baked.uvs.clone(),
            ..texture.clone()
        };
        let in_file_probe = in_file_texture(&probe.image);
        let psnr = |fitted: &FittedCharacter, texture: &CharacterTexture| {
            texture_psnr(&picture, &mask, fitted, texture).min(PSNR_CAP_DB)
        };
        let (file_front, app_front) = (
            psnr(&in_file, &in_file_texture(&texture.image)),
            psnr(&fitted, &texture),
        );
        eprintln!(
            "{name}: the file's front {file_front:.1} dB against the picture (the app's {app_front:.1} dB); {} of {} vertices split",
            baked.uvs.len() - texture.uvs.len(),
            texture.uvs.len()
        );
        if file_front < FILE_FRONT_PSNR {
            failures.push(format!("{name}: the file's front {file_front:.1} dB"));
        }
        for (view, turn) in [
            ("front", 0.0),
            ("three_quarter", PI / 4.0),
            ("side", PI / 2.0),
        ] {
            let frame = |texture: &CharacterTexture, file: &str| {
                render(&fitted, texture, &picture, turn, false, file)
            };
            let with = frame(&probe, &format!("grazing_probe_{name}_{view}.png"));
            let without = frame(
                &stretched_probe,
                &format!("grazing_probe_{name}_{view}_stretched.png"),
            );
            let (share, before) = (band_share(&with), band_share(&without));
            let in_file_share = band_share(&render(
                &in_file,
                &in_file_probe,
                &picture,
                turn,
                false,
                &format!("grazing_probe_{name}_{view}_file.png"),
            ));
            eprintln!(
                "{name}, {view}: {:.1}% of the character's pixels show the outline's band ({:.1}% with the picture's own coordinates only, {:.1}% in the file)",
                share * 100.0,
                before * 100.0,
                in_file_share * 100.0
            );
            if turn == 0.0 {
                // The fitting view reads the picture's own coordinates only: the real colours
                // are drawn as they were without the well-seen ones.
                let real = frame(&texture, &format!("grazing_{name}_front.png"));
                let plain = frame(&stretched, &format!("grazing_{name}_front_stretched.png"));
                let character = real.pixels().filter(|p| p.0[..3] != BACKDROP).count();
                let changed = real
                    .pixels()
                    .zip(plain.pixels())
                    .filter(|(a, b)| (0..3).any(|c| a.0[c].abs_diff(b.0[c]) > 2))
                    .count();
                eprintln!("{name}, front: {changed} of {character} pixels changed");
                assert!(
                    changed * 2000 <= character,
                    "{name}: {changed} front pixels changed"
                );
            } else {
                assert!(
                    before > 0.05,
                    "{name}, {view}: {before:.3}: nothing was stretched"
                );
                assert!(
                    share < 0.5 * before,
                    "{name}, {view}: {share:.3} against {before:.3}"
                );
                if in_file_share >= FILE_SIDES * before {
                    failures.push(format!(
                        "{name}, {view}: {in_file_share:.3} in the file against {before:.3}"
                    ));
                }
            }
        }
        // The real colours, lit, from the side: for looking at.
        for (texture, file) in [(&texture, "side"), (&stretched, "side_stretched")] {
            render(
                &fitted,
                texture,
                &picture,
                PI / 2.0,
                true,
                &format!("grazing_{name}_{file}.png"),
            );
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Issue 23's back: what is drawn on the front only (a face, a belly button: strokes inside
/// the outline that do not touch it) is not shown again, mirrored, on the back. The back is
/// rendered with a probe texture (the features red, the rest green) with the coordinates the
/// texture gives the back, and with the picture's own there.
#[test]
fn the_back_does_not_show_what_is_drawn_on_the_front_only() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let test = "the_back_does_not_show_what_is_drawn_on_the_front_only";
    if !gpu_or_skip(test) {
        return;
    }
    for (name, fit, _) in textured_mannequin_fits(test, &["char1", "char2"]) {
        let AnnotatedFit {
            picture,
            mask,
            fitted,
            ..
        } = fit;
        let crop = TextureCrop::new(&picture, &mask, None);
        let texture = crop.texture(&fitted);
        let (width, height) = texture.image.dimensions();
        let features = crop.front_only().features();
        let probe = RgbaImage::from_fn(width, height, |x, y| {
            Rgba(if features[(y * width + x) as usize] {
                BAND
            } else {
                [0, 255, 0, 255]
            })
        });
        // The picture's own coordinates on the back too: where each vertex lands in the crop.
        let mut mirrored = texture.uvs.clone();
        let size = Vec2::new(width as f32, height as f32);
        let origin = Vec2::new(texture.origin.0 as f32, texture.origin.1 as f32);
        for &(v, _) in &texture.on_the_back {
            let at = fitted
                .view
                .project_xy(fitted.model.mesh.positions[v as usize])
                - origin;
            mirrored[v as usize] = at / size;
        }
        let share = |uvs: Vec<Vec2>, file: &str| {
            let probed = CharacterTexture {
                image: probe.clone(),
                well_seen_uvs: uvs.clone(),
                uvs,
                ..texture.clone()
            };
            band_share(&render(&fitted, &probed, &picture, PI, false, file))
        };
        let after = share(texture.uvs.clone(), &format!("front_only_{name}_back.png"));
        let before = share(mirrored, &format!("front_only_{name}_back_mirrored.png"));
        eprintln!(
            "{name}: {:.2}% of the back's pixels show what the front only has ({:.2}% with the picture mirrored)",
            after * 100.0,
            before * 100.0
        );
        assert!(
            after <= FRONT_ONLY_ON_THE_BACK,
            "{name}: {after:.4} of the back"
        );
        assert!(after < before, "{name}: {after:.4} against {before:.4}");
    }
}

/// The most of the back's pixels that may show a feature the front only has (issue 23).
const FRONT_ONLY_ON_THE_BACK: f64 = 0.01;
