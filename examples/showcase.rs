//! Renders the default template and a default picture on a lit stage, without a window:
//! the mannequin beside the "arms out" drawing, standing as a cut-out board, both casting
//! shadows.
//!
//! ```text
//! cargo run --example showcase [-- --out showcase.png]
//! ```

use bevy::{mesh::skinning::SkinnedMesh, prelude::*, world_serialization::WorldAssetRoot};
use bevy_picture_character::{
    defaults::paths,
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, Stage},
};
use std::path::PathBuf;
use std::process::ExitCode;

fn stage() -> Stage {
    Stage {
        camera_position: Vec3::new(0.9, 1.45, 3.7),
        camera_target: Vec3::new(-0.25, 0.9, 0.0),
        sun_direction: Vec3::new(0.75, -1.0, -0.7),
        ambient_brightness: 900.0,
        ..default()
    }
}

/// The picture's mask, read before the app starts, to size the board.
#[derive(Resource)]
struct PictureMask(image::GrayImage);

/// The picture on the board, to wait for.
#[derive(Resource)]
struct Picture(Handle<Image>);

/// How tall the drawn character stands on its board (metres): the mannequin's height.
const CHARACTER_HEIGHT: f32 = 1.76;

/// The board's size and height above the ground, so that the drawn character is as tall as
/// the mannequin and its soles touch the ground: read from the opaque rows of the cut-out.
fn board_placement(cutout: &image::GrayImage) -> (Vec2, f32) {
    let opaque_rows: Vec<u32> = (0..cutout.height())
        .filter(|&y| (0..cutout.width()).any(|x| cutout.get_pixel(x, y).0[0] > 127))
        .collect();
    let (top, bottom) = (opaque_rows[0], *opaque_rows.last().unwrap() + 1);
    let metres_per_pixel = CHARACTER_HEIGHT / (bottom - top) as f32;
    let size = Vec2::new(cutout.width() as f32, cutout.height() as f32) * metres_per_pixel;
    let centre_height = size.y / 2.0 - (cutout.height() - bottom) as f32 * metres_per_pixel;
    (size, centre_height)
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    target: Res<HeadlessTarget>,
    assets: Res<AssetServer>,
    mask: Res<PictureMask>,
) {
    stage().spawn(
        &mut commands,
        &mut meshes,
        &mut materials,
        Some(target.render_target()),
    );
    let mannequin = assets.load(GltfAssetLabel::Scene(0).from_asset(paths::MANNEQUIN));
    commands.spawn((
        WorldAssetRoot(mannequin),
        Transform::from_xyz(0.45, 0.0, 0.0),
    ));
    let picture: Handle<Image> = assets.load(format!("{}/cutout.png", paths::CHARACTERS[0]));
    commands.insert_resource(Picture(picture.clone()));
    let (size, centre_height) = board_placement(&mask.0);
    commands.spawn((
        Mesh3d(meshes.add(Rectangle::new(size.x, size.y))),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color_texture: Some(picture),
            alpha_mode: AlphaMode::Mask(0.5),
            double_sided: true,
            cull_mode: None,
            perceptual_roughness: 0.8,
            ..default()
        })),
        Transform::from_xyz(-1.05, centre_height, 0.0),
    ));
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let mut out = PathBuf::from("target/showcase.png");
    while let Some(arg) = args.next() {
        match (arg.as_str(), args.next()) {
            ("--out", Some(path)) => out = PathBuf::from(path),
            _ => {
                eprintln!("usage: showcase [--out PICTURE.png]");
                return ExitCode::from(2);
            }
        }
    }
    let settings = HeadlessSettings {
        width: 960,
        height: 600,
        asset_folder: concat!(env!("CARGO_MANIFEST_DIR"), "/assets").into(),
    };
    let mask_path = format!(
        "{}/{}/mask.png",
        settings.asset_folder,
        paths::CHARACTERS[0]
    );
    let mask = match image::open(&mask_path) {
        Ok(mask) => mask.to_luma8(),
        Err(error) => {
            eprintln!("error: could not read {mask_path}: {error}");
            return ExitCode::FAILURE;
        }
    };
    let mut renderer = match HeadlessRenderer::new(&settings, |app| {
        app.insert_resource(PictureMask(mask))
            .add_systems(Startup, setup);
    }) {
        Ok(renderer) => renderer,
        Err(error) => {
            eprintln!("error: {error}");
            return ExitCode::FAILURE;
        }
    };
    let loaded = renderer.update_until(600, |world| {
        let picture = world.resource::<Picture>().0.id();
        let mannequin_spawned = world.query::<&SkinnedMesh>().iter(world).next().is_some();
        mannequin_spawned && world.resource::<AssetServer>().is_loaded(picture)
    });
    if !loaded {
        eprintln!("error: the scene's assets did not load");
        return ExitCode::FAILURE;
    }
    for _ in 0..4 {
        renderer.update();
    }
    match renderer.capture_png(&out) {
        Ok(_) => {
            println!("wrote {}", out.display());
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("error: {error}");
            ExitCode::FAILURE
        }
    }
}
