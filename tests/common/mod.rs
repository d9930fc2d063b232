//! What the integration tests share: where the assets and the real test data are, where
//! pictures go, and whether render tests can run.

use bevy::math::{Vec2, Vec3};
use bevy_picture_character::{
    core::{
        template::{TemplateModel, TemplateOptions, load_template},
        view::FittingView,
    },
    render::gpu_adapter,
};
use image::RgbaImage;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The project's asset folder.
pub fn asset_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// Where tests save the pictures they make, for a person to look at.
pub fn output_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-output");
    std::fs::create_dir_all(&dir).expect("create target/test-output");
    dir
}

/// Render tests take this lock: each starts a renderer, and lavapipe is best used by one.
pub static RENDER_LOCK: Mutex<()> = Mutex::new(());

/// Whether a render test should run: yes where a GPU adapter (or lavapipe) exists. Where
/// none does, the test is skipped with a notice, unless `PICCHAR_REQUIRE_GPU` is set: then
/// the missing adapter is a failure.
pub fn gpu_or_skip(test: &str) -> bool {
    if let Some(adapter) = gpu_adapter() {
        eprintln!(
            "{test}: rendering on {} ({})",
            adapter.name, adapter.backend
        );
        return true;
    }
    if std::env::var_os("PICCHAR_REQUIRE_GPU").is_some_and(|v| !v.is_empty()) {
        panic!(
            "{test}: PICCHAR_REQUIRE_GPU is set but no GPU adapter was found; install mesa-vulkan-drivers and set WGPU_BACKEND=vulkan"
        );
    }
    eprintln!("{test}: skipped: no GPU adapter (install mesa-vulkan-drivers for lavapipe)");
    false
}

/// The real third-party test files (`PICCHAR_TESTDATA`), or `None` with a printed notice
/// where the variable is unset (a fresh clone). Where it is set, the folder must exist.
pub fn testdata(test: &str) -> Option<PathBuf> {
    let Some(dir) = std::env::var_os("PICCHAR_TESTDATA").filter(|v| !v.is_empty()) else {
        eprintln!("{test}: skipped: PICCHAR_TESTDATA is not set");
        return None;
    };
    let dir = PathBuf::from(dir);
    assert!(
        dir.is_dir(),
        "PICCHAR_TESTDATA={} is not a folder",
        dir.display()
    );
    Some(dir)
}

/// The positions and triangle indices of the first primitive of the first mesh of a glTF
/// file, as the `gltf` crate reads them.
pub fn first_primitive(path: &Path) -> (Vec<Vec3>, Vec<u32>) {
    let (document, buffers, _) =
        gltf::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mesh = document.meshes().next().expect("a mesh");
    let primitive = mesh.primitives().next().expect("a primitive");
    let reader = primitive.reader(|b| Some(&buffers[b.index()]));
    let positions = reader
        .read_positions()
        .expect("positions")
        .map(Vec3::from)
        .collect();
    let indices = reader.read_indices().expect("indices").into_u32().collect();
    (positions, indices)
}

/// The test data's four-legged template (the Khronos Fox) and four-legged drawing
/// (AnimatedDrawings' pig, a folder), relative to [`testdata`].
pub const FOX: &str = "gltf/khronos/Fox.glb";
pub const PIG: &str = "characters/animated-drawings/char6";

/// A template read with the default options; a failure names the file.
pub fn load(path: &Path) -> TemplateModel {
    load_template(path, &TemplateOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The template's vertices in the picture.
pub fn projected_positions(model: &TemplateModel, view: &FittingView) -> Vec<Vec2> {
    view.project_all_xy(&model.mesh.positions)
}

/// Pixels that are mostly clay: red above green and blue. The sky and the ground are bluish
/// (red lowest), so an edge pixel counts when more than about half of it is clay.
pub fn is_clay(picture: &RgbaImage, x: u32, y: u32) -> bool {
    let [r, g, b, _] = picture.get_pixel(x, y).0.map(i32::from);
    r > g + 4 && r > b + 4
}

pub fn luminance(picture: &RgbaImage, x: u32, y: u32) -> f64 {
    let [r, g, b, _] = picture.get_pixel(x, y).0.map(f64::from);
    0.2126 * r + 0.7152 * g + 0.0722 * b
}

/// Spawns `skeleton`'s joints below `root` as the plugin spawns a character's
/// ([`bevy_picture_character::plugin::spawn::spawn_skeleton`]); returns them in the
/// skeleton's order.
pub fn spawn_joints(
    world: &mut bevy::prelude::World,
    skeleton: &bevy_picture_character::core::template::Skeleton,
    root: bevy::prelude::Entity,
) -> Vec<bevy::prelude::Entity> {
    let joints = bevy_picture_character::plugin::spawn::spawn_skeleton(
        &mut world.commands(),
        skeleton,
        root,
    );
    world.flush();
    joints
}

/// A character picture fitted from its annotated joints.
pub struct AnnotatedFit {
    pub picture: RgbaImage,
    pub mask: bevy_picture_character::core::mask::CoverageMask,
    pub joints: bevy_picture_character::core::annotation::BodyPoints,
    pub fitted: bevy_picture_character::core::FittedCharacter,
}

/// A character picture and the request that fits it from its annotated joints.
pub struct AnnotatedRequest {
    pub picture: RgbaImage,
    pub joints: bevy_picture_character::core::annotation::BodyPoints,
    pub request: bevy_picture_character::core::FitRequest,
}

/// The request that fits `template` to the character in `character` (an AnimatedDrawings
/// folder: `texture.png`, `mask.png`, `char_cfg.yaml`) with the correspondences its joints
/// give.
pub fn annotated_request(
    template: &TemplateModel,
    character: &Path,
    options: bevy_picture_character::core::FitOptions,
) -> AnnotatedRequest {
    use bevy_picture_character::core::{FitRequest, annotation::Annotation, mask::CoverageMask};
    let picture = image::open(character.join("texture.png"))
        .unwrap_or_else(|e| panic!("{}: {e}", character.display()))
        .to_rgba8();
    let mask = CoverageMask::from_gray(
        &image::open(character.join("mask.png"))
            .expect("mask.png")
            .to_luma8(),
    );
    let annotation = Annotation::load(&character.join("char_cfg.yaml")).expect("char_cfg.yaml");
    let joints = annotation.body_points().expect("the annotated joints");
    AnnotatedRequest {
        picture,
        request: FitRequest {
            template: template.clone(),
            mask,
            correspondences: Vec::new(),
            joints: Some(joints.clone()),
            pose: Default::default(),
            parts: Vec::new(),
            view: None,
            options,
        },
        joints,
    }
}

/// Fits `template` to the character in `character` as [`annotated_request`] asks.
pub fn fit_annotated(
    template: &TemplateModel,
    character: &Path,
    options: bevy_picture_character::core::FitOptions,
) -> Result<AnnotatedFit, bevy_picture_character::core::FitError> {
    let AnnotatedRequest {
        picture,
        joints,
        request,
    } = annotated_request(template, character, options);
    Ok(AnnotatedFit {
        fitted: bevy_picture_character::core::fit(&request)?,
        picture,
        mask: request.mask,
        joints,
    })
}

/// The mannequin fitted by its annotated joints to the project's arms-out character and to
/// the named real drawings (those of them present: see [`testdata`]), and each fit textured:
/// `(name, fit, texture)`.
pub fn textured_mannequin_fits(
    test: &str,
    drawings: &[&str],
) -> Vec<(
    String,
    AnnotatedFit,
    bevy_picture_character::core::texture::CharacterTexture,
)> {
    use bevy_picture_character::{
        core::{FitOptions, texture::transfer_texture},
        defaults::paths,
    };
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let mut folders = vec![(
        "arms_out".to_string(),
        asset_dir().join(paths::CHARACTERS[0]),
    )];
    if let Some(data) = testdata(test) {
        for &name in drawings {
            folders.push((
                name.into(),
                data.join("characters/animated-drawings").join(name),
            ));
        }
    }
    folders
        .into_iter()
        .map(|(name, folder)| {
            let fit = fit_annotated(&mannequin, &folder, FitOptions::default()).unwrap();
            let texture = transfer_texture(&fit.picture, &fit.mask, &fit.fitted);
            (name, fit, texture)
        })
        .collect()
}

/// Every BVH file in the real test data (`bvh/<dialect>/*.bvh`), sorted.
pub fn bvh_files(data: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dialect in std::fs::read_dir(data.join("bvh")).unwrap() {
        for file in std::fs::read_dir(dialect.unwrap().path()).unwrap() {
            let path = file.unwrap().path();
            if path.extension().is_some_and(|e| e == "bvh") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

/// A Bevy app with the default plugins and [`PictureCharacterPlugins`] but no renderer and no
/// window, its assets in `folder`: assets load and characters are fitted, nothing draws.
pub fn asset_app(folder: &Path) -> bevy::app::App {
    asset_app_with(folder, |_| {})
}

/// As [`asset_app`], with `plugins` added before the app is finished.
pub fn asset_app_with(folder: &Path, plugins: impl FnOnce(&mut bevy::app::App)) -> bevy::app::App {
    use bevy::app::PluginGroup;
    let mut app = bevy::app::App::new();
    app.add_plugins(
        bevy::DefaultPlugins
            .set(bevy::render::RenderPlugin {
                render_creation: bevy::render::settings::WgpuSettings {
                    backends: None,
                    ..Default::default()
                }
                .into(),
                ..Default::default()
            })
            .set(bevy::window::WindowPlugin {
                primary_window: None,
                exit_condition: bevy::window::ExitCondition::DontExit,
                ..Default::default()
            })
            .set(bevy::asset::AssetPlugin {
                file_path: folder.display().to_string(),
                ..Default::default()
            })
            .disable::<bevy::winit::WinitPlugin>()
            .disable::<bevy::log::LogPlugin>(),
    )
    .add_plugins(bevy_picture_character::PictureCharacterPlugins);
    plugins(&mut app);
    app.finish();
    app.cleanup();
    app
}

/// Loads the glTF files at `paths` (relative to the app's asset folder) and updates `app`
/// until they and everything in them are loaded; a failure names the file.
pub fn load_gltfs(
    app: &mut bevy::app::App,
    paths: &[&str],
) -> Vec<bevy::asset::Handle<bevy::gltf::Gltf>> {
    use bevy::asset::{AssetServer, LoadState};
    let handles: Vec<_> = paths
        .iter()
        .map(|&p| app.world().resource::<AssetServer>().load(p.to_owned()))
        .collect();
    for _ in 0..1000 {
        app.update();
        let server = app.world().resource::<AssetServer>();
        for (handle, path) in handles.iter().zip(paths) {
            if let Some(LoadState::Failed(error)) = server.get_load_state(handle) {
                panic!("Bevy could not load {path}: {error}");
            }
        }
        if handles
            .iter()
            .all(|h| server.is_loaded_with_dependencies(h))
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    handles
}

/// The mesh of the first primitive of the first mesh of a loaded glTF file.
pub fn first_bevy_mesh<'w>(
    world: &'w bevy::ecs::world::World,
    gltf: &bevy::gltf::Gltf,
) -> &'w bevy::mesh::Mesh {
    use bevy::{asset::Assets, gltf::GltfMesh, mesh::Mesh};
    let gltf_mesh = world
        .resource::<Assets<GltfMesh>>()
        .get(&gltf.meshes[0])
        .expect("a mesh");
    world
        .resource::<Assets<Mesh>>()
        .get(&gltf_mesh.primitives[0].mesh)
        .expect("its primitive's mesh")
}

/// The highest point of `mesh` straight above or below (x, z), if any.
pub fn height_under(mesh: &bevy::mesh::Mesh, x: f32, z: f32) -> Option<f32> {
    let Some(bevy::mesh::VertexAttributeValues::Float32x3(positions)) =
        mesh.attribute(bevy::mesh::Mesh::ATTRIBUTE_POSITION)
    else {
        return None;
    };
    let indices: Vec<usize> = mesh.indices()?.iter().collect();
    indices
        .chunks(3)
        .filter_map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(positions[i]));
            // Barycentric coordinates of (x, z) in the triangle seen from above.
            let (ab, ac, ap) = (b - a, c - a, Vec3::new(x, 0.0, z) - a);
            let det = ab.x * ac.z - ab.z * ac.x;
            if det.abs() < 1e-12 {
                return None;
            }
            let v = (ap.x * ac.z - ap.z * ac.x) / det;
            let w = (ab.x * ap.z - ab.z * ap.x) / det;
            (v >= 0.0 && w >= 0.0 && v + w <= 1.0).then_some(a.y + v * ab.y + w * ac.y)
        })
        .reduce(f32::max)
}

/// The PNG files in `folder`, sorted; there must be some.
pub fn png_files(folder: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(folder)
        .unwrap_or_else(|e| panic!("{}: {e}", folder.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no PNG in {}", folder.display());
    files
}
