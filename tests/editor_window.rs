//! The editor as a person uses it, in a real window: an X server of the test's own (Xvfb),
//! winit and lavapipe. The arms-out project opens fitted and walking; a correspondence is
//! dragged with the pointer (the window's input messages, as winit writes them: a move onto
//! it, a press, moves along the outline, a release) and the fitted silhouette and mesh
//! follow the drag; Ctrl+Z restores them exactly; the joints and the walk go on. Each step's
//! window is saved under `target/test-output/editor_window/`.

use crate::common::{RENDER_LOCK, gpu_or_skip, output_dir};
use crate::editor_files::project_folder;
use crate::plugin_fit::walk_elapsed;
use bevy::{
    input::{
        ButtonState,
        keyboard::{Key, KeyboardInput},
        mouse::MouseButtonInput,
    },
    mesh::VertexAttributeValues,
    prelude::*,
    render::view::screenshot::{Screenshot, save_to_disk},
    window::{CursorMoved, PrimaryWindow, WindowEvent, WindowResolution},
    winit::WinitPlugin,
};
use bevy_picture_character::{
    defaults::paths,
    editor::{
        CharacterEditor, EditorCamera, EditorFiles, PictureCharacterEditorPlugin,
        panels::PanelLayout,
    },
    plugin::{FitStatus, FittedPictureCharacter, PictureCharacterProject},
    prelude::PictureCharacterPlugins,
};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn shots() -> PathBuf {
    let dir = output_dir().join("editor_window");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// What the script saw of the character at one step.
#[derive(Clone, Debug, Default)]
struct Seen {
    pins: Vec<Vec2>,
    /// The head top's silhouette vertex: where the fit put it (pixels).
    head_at: Vec2,
    mesh: Vec<[f32; 3]>,
    joints: Vec<Entity>,
    walked: f32,
}

/// The script's record: before the drag, after it, after Ctrl+Z, and where it dragged to.
#[derive(Clone, Debug, Default)]
struct Record {
    before: Seen,
    dragged: Seen,
    undone: Seen,
    head: usize,
    to: Vec2,
}

/// The script: frames counted from when the character is ready, and what it recorded.
#[derive(Resource)]
struct Script {
    ready_at: Option<u32>,
    frame: u32,
    record: Arc<Mutex<Record>>,
    /// The picture points the pointer goes through, the drag's start first.
    path: Vec<Vec2>,
}

fn seen(world: &mut World, entity: Entity, head: usize) -> Seen {
    let fitted = world.get::<FittedPictureCharacter>(entity).unwrap().clone();
    let editor = world.resource::<CharacterEditor>();
    let pins: Vec<Vec2> = editor.correspondences().iter().map(|c| c.picture).collect();
    let head_vertex = match editor.correspondences()[head].template {
        bevy_picture_character::core::TemplatePoint::Vertex(v) => v,
        other => panic!("the editor keeps vertex pairs, not {other:?}"),
    };
    let head_at = fitted
        .fit
        .silhouette
        .vertices
        .iter()
        .zip(&fitted.fit.silhouette_targets)
        .find(|(v, _)| **v == head_vertex)
        .map(|(_, &at)| at)
        .unwrap();
    let mesh = world.resource::<Assets<Mesh>>().get(&fitted.mesh).unwrap();
    let Some(VertexAttributeValues::Float32x3(mesh)) = mesh.attribute(Mesh::ATTRIBUTE_POSITION)
    else {
        panic!("the mesh's positions");
    };
    let mesh = mesh.clone();
    let walked = walk_elapsed(world, fitted.body).unwrap_or(0.0);
    Seen {
        pins,
        head_at,
        mesh,
        joints: fitted.joints.clone(),
        walked,
    }
}

fn screenshot(world: &mut World, name: &str) {
    let file = shots().join(name);
    let _ = std::fs::remove_file(&file);
    world
        .commands()
        .spawn(Screenshot::primary_window())
        .observe(save_to_disk(file));
}

/// Plays the script, one step a frame (an exclusive system): input messages written as
/// winit writes them, what the character is like recorded, the window saved.
fn play(world: &mut World) {
    let window = world
        .query_filtered::<Entity, With<PrimaryWindow>>()
        .single(world)
        .unwrap();
    let mut script = world.remove_resource::<Script>().unwrap();
    script.frame += 1;
    let ready = world.resource::<CharacterEditor>().edited().filter(|&e| {
        matches!(world.get::<FitStatus>(e), Some(FitStatus::Fitted))
            && world.resource::<PanelLayout>().picture.is_some()
    });
    let Some(entity) = ready else {
        world.insert_resource(script);
        return;
    };
    // Once ready, a few frames for the panels to settle.
    let ready_at = *script.ready_at.get_or_insert(script.frame + 10);
    let t = script.frame as i64 - ready_at as i64;
    let frame = world.resource::<PanelLayout>().picture.unwrap();
    let on_screen = |p: Vec2| {
        let p = frame.to_screen(p);
        Vec2::new(p.x, p.y)
    };
    let mut record = script.record.lock().unwrap();
    let pointer = |world: &mut World, p: Vec2| {
        let moved = CursorMoved {
            window,
            position: on_screen(p),
            delta: None,
        };
        world.write_message(WindowEvent::CursorMoved(moved.clone()));
        world.write_message(moved);
    };
    let button = |world: &mut World, state| {
        let input = MouseButtonInput {
            button: MouseButton::Left,
            state,
            window,
        };
        world.write_message(WindowEvent::MouseButtonInput(input));
        world.write_message(input);
    };
    let key = |world: &mut World, key_code, logical_key, state| {
        world.write_message(KeyboardInput {
            key_code,
            logical_key,
            state,
            text: None,
            repeat: false,
            window,
        });
    };
    let steps = script.path.len() as i64;
    match t {
        0 => {
            let editor = world.resource::<CharacterEditor>();
            let head = editor
                .index_of("head_top")
                .expect("a correspondence at the head's top");
            let from = editor.correspondences()[head].picture;
            let fitted = world.get::<FittedPictureCharacter>(entity).unwrap();
            let contour = &fitted.fit.contour;
            let along = contour.arc_position(from);
            // 16 px along the outline, in eight moves.
            script.path = (0..=8)
                .map(|i| contour.point_at(along + 2.0 * i as f32))
                .collect();
            record.head = head;
            record.to = *script.path.last().unwrap();
            record.before = seen(world, entity, head);
            screenshot(world, "1-opened.png");
            pointer(world, from);
        }
        2 => button(world, ButtonState::Pressed),
        t if (3..3 + steps).contains(&t) => {
            let to = script.path[(t - 3) as usize];
            pointer(world, to);
        }
        t if t == 4 + steps => button(world, ButtonState::Released),
        t if t == 10 + steps => {
            record.dragged = seen(world, entity, record.head);
            screenshot(world, "2-dragged.png");
        }
        t if t == 11 + steps => key(
            world,
            KeyCode::ControlLeft,
            Key::Control,
            ButtonState::Pressed,
        ),
        t if t == 12 + steps => key(
            world,
            KeyCode::KeyZ,
            Key::Character("z".into()),
            ButtonState::Pressed,
        ),
        t if t == 13 + steps => {
            key(
                world,
                KeyCode::KeyZ,
                Key::Character("z".into()),
                ButtonState::Released,
            );
            key(
                world,
                KeyCode::ControlLeft,
                Key::Control,
                ButtonState::Released,
            );
        }
        t if t == 20 + steps => {
            record.undone = seen(world, entity, record.head);
            screenshot(world, "3-undone.png");
        }
        t if t > 20 + steps => {
            let saved = ["1-opened.png", "2-dragged.png", "3-undone.png"]
                .iter()
                .all(|name| shots().join(name).is_file());
            if saved || t > 200 + steps {
                world.write_message(AppExit::Success);
            }
        }
        _ => {}
    }
    drop(record);
    world.insert_resource(script);
}

fn setup(mut commands: Commands, assets: Res<AssetServer>) {
    commands.spawn(PictureCharacterProject(
        assets.load(paths::ARMS_OUT_PROJECT),
    ));
    commands.spawn(EditorCamera::default());
    commands.spawn((
        DirectionalLight {
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::default().looking_to(Vec3::new(0.4, -1.0, -0.6), Vec3::Y),
    ));
}

/// The child process of [`a_pointer_drag_in_the_window_refits_and_ctrl_z_restores_it`]: the
/// editor in a window on the X server its parent started, played by the script.
#[test]
#[ignore = "the child process of a_pointer_drag_in_the_window_refits_and_ctrl_z_restores_it"]
fn window_child() {
    assert!(
        std::env::var_os("DISPLAY").is_some(),
        "run by its parent test, which starts an X server"
    );
    let folder = project_folder("window");
    let record = Arc::new(Mutex::new(Record::default()));
    let exit = App::new()
        .add_plugins((
            DefaultPlugins
                .set(WindowPlugin {
                    primary_window: Some(Window {
                        resolution: WindowResolution::new(1440, 810),
                        ..default()
                    }),
                    ..default()
                })
                .set(AssetPlugin {
                    file_path: folder.display().to_string(),
                    ..default()
                })
                // The test runs off the main thread.
                .set(WinitPlugin {
                    run_on_any_thread: true,
                }),
            PictureCharacterPlugins,
            PictureCharacterEditorPlugin,
        ))
        .insert_resource(EditorFiles::in_folder(&folder))
        .insert_resource(Script {
            ready_at: None,
            frame: 0,
            record: record.clone(),
            path: Vec::new(),
        })
        .add_systems(Startup, setup)
        .add_systems(Update, play)
        .run();
    assert_eq!(exit, AppExit::Success);
    let record = record.lock().unwrap().clone();
    let Record {
        before,
        dragged,
        undone,
        head,
        to,
    } = record;
    assert!(!before.pins.is_empty(), "the script ran");

    // The correspondence went where the pointer took it, the others stayed.
    assert!(
        dragged.pins[head].distance(to) < 1.0,
        "{} for {to}",
        dragged.pins[head]
    );
    for (i, (a, b)) in before.pins.iter().zip(&dragged.pins).enumerate() {
        if i != head {
            assert_eq!(a, b, "pin {i}");
        }
    }
    // The fitted silhouette followed it along the outline, and the mesh moved.
    let went = before.head_at.distance(dragged.head_at);
    assert!(
        (12.0..=20.0).contains(&went),
        "the head's top went {went} px"
    );
    assert!(dragged.head_at.distance(to) < 2.0, "{}", dragged.head_at);
    assert_ne!(dragged.mesh, before.mesh);
    // Ctrl+Z: exactly as before.
    assert_eq!(undone.pins, before.pins);
    assert_eq!(undone.head_at, before.head_at);
    assert_eq!(undone.mesh, before.mesh);
    // The same joints throughout, and the walk went on.
    assert_eq!(undone.joints, before.joints);
    assert!(
        undone.walked > before.walked,
        "{} then {}",
        before.walked,
        undone.walked
    );
}

/// The Xvfb binary, if the machine has one.
fn xvfb() -> Option<PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|dir| PathBuf::from(dir).join("Xvfb"))
        .find(|path| path.is_file())
}

#[test]
fn a_pointer_drag_in_the_window_refits_and_ctrl_z_restores_it() {
    let test = "a_pointer_drag_in_the_window_refits_and_ctrl_z_restores_it";
    if !gpu_or_skip(test) {
        return;
    }
    let Some(xvfb) = xvfb() else {
        if std::env::var_os("PICCHAR_REQUIRE_GPU").is_some_and(|v| !v.is_empty()) {
            panic!("{test}: PICCHAR_REQUIRE_GPU is set but there is no Xvfb; install xvfb");
        }
        eprintln!("{test}: skipped: no Xvfb (install xvfb)");
        return;
    };
    let _render = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let number = 90 + std::process::id() % 400;
    let display = format!(":{number}");
    let mut server = Command::new(xvfb)
        .args([&display, "-screen", "0", "1440x900x24", "-nolisten", "tcp"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let socket = PathBuf::from(format!("/tmp/.X11-unix/X{number}"));
    let start = Instant::now();
    while !socket.exists() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["editor_window::window_child", "--exact", "--ignored"])
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Bounded: a hung window is killed.
    let start = Instant::now();
    let finished = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        if start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let output = child.wait_with_output().unwrap();
    let _ = server.kill();
    let _ = server.wait();
    let shown = format!(
        "{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        finished.is_some_and(|s| s.success()),
        "the window's script failed: {shown}"
    );
    for name in ["1-opened.png", "2-dragged.png", "3-undone.png"] {
        let shot = image::open(shots().join(name)).unwrap().to_rgb8();
        assert_eq!(shot.dimensions(), (1440, 810), "{name}");
    }
}
