//! The editor as a person uses it, in a real window: an X server of the test's own (Xvfb),
//! winit and lavapipe. The arms-out project opens fitted and walking; a correspondence is
//! dragged with the pointer (the window's input messages, as winit writes them: a move onto
//! it, a press, moves along the outline, a release) and the fitted silhouette and mesh
//! follow the drag; Ctrl+Z restores them exactly; the joints and the walk go on. Then B takes
//! the brush and a drag down the chest paints the character's texture, the mesh untouched;
//! the 3D view in wireframe draws the mesh's edges over it, and through the picture's camera
//! it is a viewport of the picture's shape, where a click on the left elbow picks it for the
//! pose controls. Each step's window is saved under
//! `target/test-output/editor_window/`.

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
    core::{
        body::humanoid::{BodyJoint, Side},
        compose::{Placement, feet_of},
    },
    defaults::paths,
    editor::{
        Brush, CharacterEditor, CharacterEditorSystems, EditorAction, EditorCamera, EditorFiles,
        Eye, PictureCharacterEditorPlugin, Shading, View3d, panels::PanelLayout,
    },
    plugin::{FitStatus, FittedPictureCharacter, PictureCharacter, PictureCharacterProject},
    prelude::PictureCharacterPlugins,
};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The windows the script saves.
const SHOTS: [&str; 7] = [
    "1-opened.png",
    "2-dragged.png",
    "3-undone.png",
    "4-painted.png",
    "5-wireframe.png",
    "6-through-the-picture.png",
    "7-moved.png",
];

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
    /// The texture's pixels.
    texture: Vec<u8>,
    joints: Vec<Entity>,
    walked: f32,
}

/// The script's record: before the drag, after it, after Ctrl+Z, after the brush's stroke,
/// and where it dragged to.
#[derive(Clone, Debug, Default)]
struct Record {
    before: Seen,
    dragged: Seen,
    undone: Seen,
    painted: Seen,
    head: usize,
    to: Vec2,
    /// The 3D view's viewport (physical pixels) orbiting, and through the picture's camera,
    /// and the picture's size.
    orbiting: Option<URect>,
    through_picture: Option<URect>,
    picture: Vec2,
    /// The joint a click on the left elbow in the 3D view picked.
    picked: Option<BodyJoint>,
    /// Where a Shift-drag over the 3D view moved the character: its placement, and its
    /// body's place and its feet's on screen before and after.
    placement: Placement,
    body_moved: Vec3,
    feet_on_screen: (Vec2, Vec2),
}

/// The script: frames counted from when the character is ready, and what it recorded.
#[derive(Resource)]
struct Script {
    ready_at: Option<u32>,
    frame: u32,
    record: Arc<Mutex<Record>>,
    /// The picture points the pointer goes through, the drag's start first, and the
    /// brush's.
    path: Vec<Vec2>,
    stroke: Vec<Vec2>,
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
    let texture = world
        .resource::<Assets<Image>>()
        .get(&fitted.texture)
        .unwrap();
    let texture = texture.data.clone().unwrap();
    let walked = walk_elapsed(world, fitted.body).unwrap_or(0.0);
    Seen {
        pins,
        head_at,
        mesh,
        texture,
        joints: fitted.joints.clone(),
        walked,
    }
}

/// Where the 3D view draws the character's left elbow (logical window pixels).
fn elbow_on_screen(world: &mut World, entity: Entity) -> Vec2 {
    let fitted = world.get::<FittedPictureCharacter>(entity).unwrap();
    let humanoid = fitted.fit.body.as_ref().unwrap().humanoid();
    let joint = fitted.joints[humanoid.joint(BodyJoint::LowerArm(Side::Left))];
    let at = world.get::<GlobalTransform>(joint).unwrap().translation();
    let (camera, eye) = world
        .query_filtered::<(&Camera, &GlobalTransform), With<EditorCamera>>()
        .single(world)
        .unwrap();
    camera.world_to_viewport(eye, at).unwrap()
}

/// The 3D view's viewport (physical pixels).
/// The character's feet (the middle of its lowest points, as posed now) in the window
/// (logical pixels), as the 3D view's camera sees them.
fn feet_on_screen(world: &mut World, entity: Entity) -> Vec2 {
    let fitted = world.get::<FittedPictureCharacter>(entity).unwrap().clone();
    let feet = feet_of(&fitted.fit.model.mesh.positions, &fitted.fit.view);
    let body = *world.get::<GlobalTransform>(fitted.body).unwrap();
    let (camera, eye) = world
        .query_filtered::<(&Camera, &GlobalTransform), With<EditorCamera>>()
        .single(world)
        .unwrap();
    camera
        .world_to_viewport(eye, body.transform_point(feet))
        .unwrap()
}

fn viewport(world: &mut World) -> Option<URect> {
    let camera = world
        .query_filtered::<&Camera, With<EditorCamera>>()
        .single(world)
        .ok()?;
    let viewport = camera.viewport.as_ref()?;
    Some(URect::from_corners(
        viewport.physical_position,
        viewport.physical_position + viewport.physical_size,
    ))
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
    let pointer_on_screen = |world: &mut World, position: Vec2| {
        let moved = CursorMoved {
            window,
            position,
            delta: None,
        };
        world.write_message(WindowEvent::CursorMoved(moved.clone()));
        world.write_message(moved);
    };
    let pointer = |world: &mut World, p: Vec2| pointer_on_screen(world, on_screen(p));
    let button = |world: &mut World, state| {
        let input = MouseButtonInput {
            button: MouseButton::Left,
            state,
            window,
        };
        world.write_message(WindowEvent::MouseButtonInput(input));
        world.write_message(input);
    };
    let key = |world: &mut World, key_code, state| {
        let logical_key = match key_code {
            KeyCode::ControlLeft => Key::Control,
            KeyCode::KeyZ => Key::Character("z".into()),
            KeyCode::KeyB => Key::Character("b".into()),
            KeyCode::ShiftLeft => Key::Shift,
            other => panic!("the script presses no {other:?}"),
        };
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
    let strokes = script.stroke.len() as i64;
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
            // Down the middle of the chest, 24 px.
            let (lo, hi) = contour.points.iter().fold(
                (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
                |(lo, hi), &p| (lo.min(p), hi.max(p)),
            );
            let chest = Vec2::new((lo.x + hi.x) / 2.0, lo.y + 0.35 * (hi.y - lo.y));
            script.stroke = (0..=6)
                .map(|i| chest + Vec2::new(0.0, 4.0 * i as f32))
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
        t if t == 11 + steps => key(world, KeyCode::ControlLeft, ButtonState::Pressed),
        t if t == 12 + steps => key(world, KeyCode::KeyZ, ButtonState::Pressed),
        t if t == 13 + steps => {
            key(world, KeyCode::KeyZ, ButtonState::Released);
            key(world, KeyCode::ControlLeft, ButtonState::Released);
        }
        t if t == 20 + steps => {
            record.undone = seen(world, entity, record.head);
            screenshot(world, "3-undone.png");
        }
        // B: the brush; then a stroke down the chest.
        t if t == 21 + steps => {
            key(world, KeyCode::KeyB, ButtonState::Pressed);
        }
        t if t == 22 + steps => {
            key(world, KeyCode::KeyB, ButtonState::Released);
            pointer(world, script.stroke[0]);
        }
        t if t == 24 + steps => button(world, ButtonState::Pressed),
        t if (25 + steps..25 + steps + strokes).contains(&t) => {
            pointer(world, script.stroke[(t - 25 - steps) as usize]);
        }
        t if t == 26 + steps + strokes => button(world, ButtonState::Released),
        t if t == 32 + steps + strokes => {
            record.painted = seen(world, entity, record.head);
            record.orbiting = viewport(world);
            screenshot(world, "4-painted.png");
        }
        // The View panel's buttons: wireframe, then the picture's camera.
        t if t == 33 + steps + strokes => {
            world.resource_mut::<View3d>().shading = Shading::Wireframe
        }
        t if t == 40 + steps + strokes => screenshot(world, "5-wireframe.png"),
        t if t == 41 + steps + strokes => {
            let mut view = world.resource_mut::<View3d>();
            view.shading = Shading::Textured;
            view.eye = Eye::Picture;
        }
        t if t == 48 + steps + strokes => {
            record.through_picture = viewport(world);
            let fitted = world.get::<FittedPictureCharacter>(entity).unwrap();
            record.picture = fitted.layout.size();
            screenshot(world, "6-through-the-picture.png");
        }
        // Paused (the panel's Pause), a click on the left elbow in the 3D view.
        t if t == 49 + steps + strokes => {
            world.write_message(EditorAction::SetSpeed(0.0));
        }
        t if t == 52 + steps + strokes => {
            let at = elbow_on_screen(world, entity);
            pointer_on_screen(world, at);
        }
        t if t == 54 + steps + strokes => button(world, ButtonState::Pressed),
        t if t == 55 + steps + strokes => button(world, ButtonState::Released),
        t if t == 58 + steps + strokes => {
            record.picked = world.resource::<CharacterEditor>().joint;
            world.resource_mut::<View3d>().eye = Eye::Orbit;
        }
        // Shift and a drag over the 3D view, from the feet 60 px to the right.
        t if t == 62 + steps + strokes => {
            let at = feet_on_screen(world, entity);
            record.feet_on_screen.0 = at;
            pointer_on_screen(world, at);
            key(world, KeyCode::ShiftLeft, ButtonState::Pressed);
        }
        t if t == 64 + steps + strokes => button(world, ButtonState::Pressed),
        t if (65 + steps + strokes..71 + steps + strokes).contains(&t) => {
            let step = (t - 64 - steps - strokes) as f32;
            let at = record.feet_on_screen.0 + Vec2::X * 10.0 * step;
            pointer_on_screen(world, at);
        }
        t if t == 72 + steps + strokes => {
            button(world, ButtonState::Released);
            key(world, KeyCode::ShiftLeft, ButtonState::Released);
        }
        t if t == 76 + steps + strokes => {
            let fitted = world.get::<FittedPictureCharacter>(entity).unwrap();
            let body = world.get::<Transform>(fitted.body).unwrap().translation;
            record.body_moved = body;
            record.placement = world.get::<PictureCharacter>(entity).unwrap().placement;
            record.feet_on_screen.1 = feet_on_screen(world, entity);
            screenshot(world, "7-moved.png");
        }
        t if t > 76 + steps + strokes => {
            let saved = SHOTS.iter().all(|name| shots().join(name).is_file());
            if saved || t > 200 + steps + strokes {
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
            stroke: Vec::new(),
        })
        .add_systems(Startup, setup)
        // After the editor's input systems, as input from the window comes between frames:
        // what the script sends in a frame is read in the next (in an order of its own, a
        // press and the move after it could be read in one frame).
        .add_systems(Update, play.after(CharacterEditorSystems))
        .run();
    assert_eq!(exit, AppExit::Success);
    let record = record.lock().unwrap().clone();
    let Record {
        before,
        dragged,
        undone,
        painted,
        head,
        to,
        orbiting,
        through_picture,
        picture,
        picked,
        placement,
        body_moved,
        feet_on_screen,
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
    // The brush's stroke: the texture painted (the default brush's dark grey), the mesh and
    // the correspondences as they were.
    let dark = |texture: &[u8]| {
        texture
            .chunks(4)
            .filter(|p| p[..3] == Brush::default().colour[..3])
            .count()
    };
    let more = dark(&painted.texture) - dark(&undone.texture);
    assert!(more > 100, "{more} pixels painted");
    assert_eq!(painted.mesh, undone.mesh);
    assert_eq!(painted.pins, undone.pins);
    // Through the picture's camera, the view is the largest part of the orbit's of the
    // picture's shape, in its middle.
    let (orbiting, through) = (orbiting.unwrap(), through_picture.unwrap());
    let shape = |rect: URect| rect.width() as f32 / rect.height() as f32;
    assert!(
        (shape(through) - picture.x / picture.y).abs() < 0.01,
        "{through:?} for {picture}"
    );
    assert!(orbiting.contains(through.min) && orbiting.contains(through.max - UVec2::ONE));
    assert!(through.width() == orbiting.width() || through.height() == orbiting.height());
    assert_eq!(picked, Some(BodyJoint::LowerArm(Side::Left)));
    // The Shift-drag moved the character along the ground, its feet following the pointer
    // (60 px to the right), the camera where it was.
    let (offset, along) = (
        Vec2::from(placement.offset),
        feet_on_screen.1 - feet_on_screen.0,
    );
    assert!(offset.length() > 0.05, "moved {offset}");
    assert!(
        (along.x - 60.0).abs() < 3.0 && along.y.abs() < 3.0,
        "the feet went {along} on screen"
    );
    assert!(
        Vec3::new(offset.x, 0.0, offset.y).abs_diff_eq(body_moved, 1e-4) || placement.turn != 0.0
    );
    std::fs::write(
        shots().join("viewport.txt"),
        format!(
            "{} {} {} {}",
            orbiting.min.x, orbiting.min.y, orbiting.max.x, orbiting.max.y
        ),
    )
    .unwrap();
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
    // A display no server holds (one killed earlier may have left its lock behind).
    let number = (0..400)
        .map(|k| 90 + (std::process::id() + k) % 400)
        .find(|n| !PathBuf::from(format!("/tmp/.X{n}-lock")).exists())
        .expect("a free X display number");
    let display = format!(":{number}");
    let mut server = Command::new(xvfb)
        .args([&display, "-screen", "0", "1440x900x24", "-nolisten", "tcp"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Ready once it takes a connection: its socket is there a little before it listens.
    let socket = PathBuf::from(format!("/tmp/.X11-unix/X{number}"));
    let start = Instant::now();
    while std::os::unix::net::UnixStream::connect(&socket).is_err()
        && start.elapsed() < Duration::from_secs(10)
    {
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
    // Asked to end, the server takes its lock and socket away with it (killed, it leaves
    // them for a later run to trip on).
    let asked = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status();
    if !asked.is_ok_and(|s| s.success()) {
        let _ = server.kill();
    }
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
    for name in SHOTS {
        let shot = image::open(shots().join(name)).unwrap().to_rgb8();
        assert_eq!(shot.dimensions(), (1440, 810), "{name}");
    }
    // In wireframe the mesh's edges are drawn over the clay: the 3D view's sharp changes of
    // brightness (the textured character has them only at its outline and stripes, the
    // background none) multiply.
    let corners: Vec<u32> = std::fs::read_to_string(shots().join("viewport.txt"))
        .unwrap()
        .split(' ')
        .map(|n| n.parse().unwrap())
        .collect();
    let edges = |name: &str| {
        let shot = image::open(shots().join(name)).unwrap().to_luma8();
        (corners[1]..corners[3])
            .flat_map(|y| (corners[0]..corners[2] - 1).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                shot.get_pixel(x, y).0[0].abs_diff(shot.get_pixel(x + 1, y).0[0]) > 50
            })
            .count()
    };
    let (textured, wired) = (edges("4-painted.png"), edges("5-wireframe.png"));
    assert!(
        wired > 3 * textured.max(100),
        "{wired} sharp changes in wireframe, {textured} textured"
    );
}
