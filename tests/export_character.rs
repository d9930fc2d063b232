//! The fitted, textured character written as `.glb` with the project's walk: the file reads
//! back, in the `gltf` crate and through the project's own template loader, with the same
//! vertices (within 1e-5 m; in the file, those where the well-seen coordinates are baked in
//! split in two, which the loader welds again), skin weights, joints, texture and animation;
//! and Bevy loads it with the walk as a clip of the same length.

use crate::common::{
    asset_app, asset_dir, first_bevy_mesh, load_gltfs, output_dir, textured_mannequin_fits,
};
use bevy_picture_character::{
    core::{
        template::{TemplateOptions, load_template},
        texture::CharacterTexture,
    },
    defaults::paths,
    export::{
        bake::bake,
        glb::write_glb,
        model::{character_model, motion_animation},
    },
    motion::{
        bvh::{Motion, MotionOptions},
        clip::retarget_onto,
        mapping::JointMapOverrides,
    },
};

#[test]
fn a_fitted_character_round_trips_through_glb() {
    for (name, fit, texture) in
        textured_mannequin_fits("a_fitted_character_round_trips_through_glb", &["char1"])
    {
        let fitted = fit.fitted;
        let mut model = character_model(&name, &fitted.model, Some(&texture)).unwrap();
        let skeleton = fitted.model.skeleton.as_ref().unwrap();
        let walk = Motion::load(&asset_dir().join(paths::WALK), &MotionOptions::default()).unwrap();
        let moved = retarget_onto(&walk, &fitted.model, &JointMapOverrides::default()).unwrap();
        let animation = motion_animation("walk", &moved, skeleton);
        let duration = animation.times.last().copied().unwrap();
        let channels = animation.rotations.len() + animation.translations.len();
        model.animations.push(animation);
        let bytes = write_glb(&model).unwrap();
        let path = output_dir().join(format!("character_{name}.glb"));
        std::fs::write(&path, &bytes).unwrap();

        // The gltf crate: one skinned, textured primitive with every vertex and joint, and
        // the vertices where the well-seen coordinates are baked in split in two.
        let (document, buffers, images) = gltf::import_slice(&bytes).unwrap();
        let mesh = document.meshes().next().expect("a mesh");
        let primitive = mesh.primitives().next().expect("a primitive");
        let reader = primitive.reader(|b| Some(&buffers[b.index()]));
        let vertices = fitted.model.mesh.positions.len();
        let written = bake(&fitted.model, &texture).uvs;
        assert!(written.len() > vertices, "{name}: no vertex split");
        assert_eq!(reader.read_positions().unwrap().count(), written.len());
        let uvs: Vec<[f32; 2]> = reader.read_tex_coords(0).unwrap().into_f32().collect();
        assert_eq!(
            uvs,
            written.iter().map(|uv| uv.to_array()).collect::<Vec<_>>()
        );
        let skin = document.skins().next().expect("a skin");
        let walk = document.animations().next().expect("an animation");
        assert_eq!(walk.name(), Some("walk"));
        assert_eq!(walk.channels().count(), channels);
        let joint_nodes: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        for channel in walk.channels() {
            assert!(joint_nodes.contains(&channel.target().node().index()));
            let times: Vec<f32> = channel
                .reader(|b| Some(&buffers[b.index()]))
                .read_inputs()
                .unwrap()
                .collect();
            assert!((times.last().unwrap() - duration).abs() < 1e-6);
        }
        assert_eq!(skin.joints().count(), skeleton.joints.len());
        let base = primitive
            .material()
            .pbr_metallic_roughness()
            .base_color_texture()
            .expect("a base colour texture");
        let image = &images[base.texture().source().index()];
        assert_eq!(
            (image.width, image.height),
            texture.image.dimensions(),
            "{name}: the embedded texture"
        );

        // The project's own loader: the same vertices, weights and joints.
        let back = load_template(&path, &TemplateOptions::default()).unwrap();
        assert_eq!(back.mesh.positions.len(), vertices, "{name}: vertex count");
        let moved = back
            .mesh
            .positions
            .iter()
            .zip(&fitted.model.mesh.positions)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0f32, f32::max);
        assert!(moved <= 1e-5, "{name}: a vertex came back {moved} m away");
        let (weights, original) = (back.skin.unwrap(), fitted.model.skin.as_ref().unwrap());
        for (v, (a, b)) in weights.weights.iter().zip(&original.weights).enumerate() {
            for k in 0..4 {
                let (ja, jb) = (weights.joints[v][k], original.joints[v][k]);
                assert!(
                    (a[k] - b[k]).abs() < 1e-6 && (a[k] == 0.0 || ja == jb),
                    "{name}: vertex {v}'s influence {k}"
                );
            }
        }
        let joints_back = back.skeleton.unwrap().rest_positions();
        let worst = joints_back
            .iter()
            .zip(skeleton.rest_positions())
            .map(|(a, b)| a.distance(b))
            .fold(0.0f32, f32::max);
        assert!(worst <= 1e-5, "{name}: a joint came back {worst} m away");
        eprintln!(
            "{name}: {} KiB, {vertices} vertices, {} joints, texture {}×{}, walk {duration:.2} s in {channels} channels",
            bytes.len() / 1024,
            skeleton.joints.len(),
            image.width,
            image.height
        );
        bevy_loads(&path, written.len(), skeleton.joints.len(), duration);
    }
}

/// Bevy's glTF loader reads the file: a mesh of `vertices` vertices, a skin of `joints` joints
/// and the walk as a clip `duration` long.
fn bevy_loads(path: &std::path::Path, vertices: usize, joints: usize, duration: f32) {
    use bevy::{
        animation::AnimationClip,
        gltf::{Gltf, GltfSkin},
        prelude::*,
    };
    let mut app = asset_app(path.parent().unwrap());
    let file = path.file_name().unwrap().to_str().unwrap();
    let handle = load_gltfs(&mut app, &[file]).remove(0);
    let world = app.world();
    let gltf = world
        .resource::<Assets<Gltf>>()
        .get(&handle)
        .expect("loaded");
    let skin = world
        .resource::<Assets<GltfSkin>>()
        .get(&gltf.skins[0])
        .unwrap();
    assert_eq!(skin.joints.len(), joints);
    let mesh = first_bevy_mesh(world, gltf);
    assert_eq!(mesh.count_vertices(), vertices);
    let clip = world
        .resource::<Assets<AnimationClip>>()
        .get(&gltf.named_animations["walk"])
        .expect("the walk as a clip");
    assert!(
        (clip.duration() - duration).abs() < 1e-4,
        "{} s",
        clip.duration()
    );
}

/// The in-app character and its exported file, side by side in one lit frame: the file, read
/// by Bevy's glTF loader, draws as the character drawn from the fit's own meshes.
#[test]
fn the_exported_character_renders_as_the_in_app_one() {
    use crate::common::{RENDER_LOCK, gpu_or_skip};
    use bevy::{
        camera::ScalingMode, core_pipeline::tonemapping::Tonemapping, prelude::*,
        render::view::Msaa, world_serialization::WorldAssetRoot,
    };
    use bevy_picture_character::{
        draw::{CharacterMaterial, character_material, character_mesh, texture_image},
        render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget},
    };
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !gpu_or_skip("the_exported_character_renders_as_the_in_app_one") {
        return;
    }
    let (name, fit, texture) = textured_mannequin_fits("", &[]).remove(0);
    let fitted = fit.fitted;
    let bytes = write_glb(&character_model(&name, &fitted.model, Some(&texture)).unwrap()).unwrap();
    let file = format!("render_{name}.glb");
    std::fs::write(output_dir().join(&file), bytes).unwrap();

    // Each copy a metre either side of the middle; 200 pixels a metre.
    const SHIFT: f32 = 1.0;
    const PIXELS_PER_METRE: f32 = 200.0;
    const WIDTH: u32 = 800;
    const HEIGHT: u32 = 480;
    let (lo, hi) = fitted.model.mesh.bounds();
    let centre_y = (lo.y + hi.y) / 2.0;
    #[derive(Resource)]
    struct Scene {
        mesh: Mesh,
        image: Image,
        file: String,
        centre_y: f32,
    }
    // The in-app copy with the file's one set of coordinates: the same colours on the same
    // triangles, so that only the materials are compared.
    let baked = bake(&fitted.model, &texture);
    let in_file = CharacterTexture {
        uvs: baked.uvs.clone(),
        well_seen_uvs: baked.uvs,
        ..texture.clone()
    };
    let scene = Scene {
        mesh: character_mesh(&baked.model, Some(&in_file)),
        image: texture_image(&texture),
        file,
        centre_y,
    };
    let setup = |mut commands: Commands,
                 scene: Res<Scene>,
                 target: Res<HeadlessTarget>,
                 assets: Res<AssetServer>,
                 mut meshes: ResMut<Assets<Mesh>>,
                 mut images: ResMut<Assets<Image>>,
                 mut materials: ResMut<Assets<CharacterMaterial>>| {
        commands.spawn((
            Camera3d::default(),
            target.render_target(),
            Projection::from(OrthographicProjection {
                scaling_mode: ScalingMode::Fixed {
                    width: WIDTH as f32 / PIXELS_PER_METRE,
                    height: HEIGHT as f32 / PIXELS_PER_METRE,
                },
                ..OrthographicProjection::default_3d()
            }),
            Tonemapping::None,
            Msaa::Off,
            Transform::from_xyz(0.0, scene.centre_y, 10.0).looking_to(Vec3::NEG_Z, Vec3::Y),
        ));
        commands.spawn((
            DirectionalLight {
                illuminance: 6000.0,
                ..default()
            },
            Transform::default().looking_to(Vec3::new(-0.4, -0.6, -1.0), Vec3::Y),
        ));
        let material = character_material(images.add(scene.image.clone()), scene.image.size());
        commands.spawn((
            Mesh3d(meshes.add(scene.mesh.clone())),
            MeshMaterial3d(materials.add(material)),
            Transform::from_xyz(-SHIFT, 0.0, 0.0),
        ));
        commands.spawn((
            WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset(scene.file.clone()))),
            Transform::from_xyz(SHIFT, 0.0, 0.0),
        ));
    };
    let settings = HeadlessSettings {
        width: WIDTH,
        height: HEIGHT,
        asset_folder: output_dir().display().to_string(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        app.insert_resource(scene).add_systems(Startup, setup);
    })
    .expect("start the headless renderer");
    assert!(renderer.update_until(600, |world| {
        world
            .query::<&bevy::mesh::skinning::SkinnedMesh>()
            .iter(world)
            .next()
            .is_some()
    }));
    for _ in 0..3 {
        renderer.update();
    }
    let frame = renderer
        .capture_png(&output_dir().join("export_side_by_side.png"))
        .unwrap();
    // The left half against the right, shifted by the two copies' distance.
    let shift = (2.0 * SHIFT * PIXELS_PER_METRE) as u32;
    let (mut error, mut pixels, mut drawn) = (0.0f64, 0usize, 0usize);
    let background = *frame.get_pixel(0, 0);
    for y in 0..HEIGHT {
        for x in 0..WIDTH - shift {
            let (a, b) = (frame.get_pixel(x, y), frame.get_pixel(x + shift, y));
            if *a == background && *b == background {
                continue;
            }
            drawn += usize::from(*a != background);
            for c in 0..3 {
                error += (a.0[c] as f64 - b.0[c] as f64).powi(2);
            }
            pixels += 1;
        }
    }
    let psnr = 10.0 * (255.0f64.powi(2) / (error / (3 * pixels.max(1)) as f64)).log10();
    eprintln!("exported against in-app: {psnr:.1} dB over {pixels} pixels ({drawn} drawn in-app)");
    assert!(drawn > 20_000, "only {drawn} pixels of the character");
    // A material that reflected differently (glTF's default 4% against the paint's) gave 29 dB.
    assert!(psnr > 40.0, "{psnr:.1} dB");
}
