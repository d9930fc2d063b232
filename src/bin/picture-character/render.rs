//! `render`: a character file drawn by Bevy on a lit stage, headless, as PNG frames: a still,
//! the frames of a motion (its own first animation, or a BVH retargeted onto it), or a
//! turntable (front, three-quarter, side and back).

use super::{Failure, failed, write_output};
use bevy::{
    mesh::skinning::SkinnedMesh, prelude::*, time::TimeUpdateStrategy,
    world_serialization::WorldAssetRoot,
};
use bevy_picture_character::{
    core::template::{TemplateOptions, load_template},
    export::model::png_bytes,
    motion::{
        bvh::{Motion, MotionOptions},
        clip::{RootMotion, clip_for_template},
        mapping::JointMapOverrides,
        play::{MotionPlaybackPlugin, PlayMotion},
    },
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, Stage},
};
use std::f32::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Frames a second of a rendered motion.
const FPS: f32 = 30.0;

/// The turntable's views: a name and the character's turn about the vertical.
const TURNTABLE: [(&str, f32); 4] = [
    ("front", 0.0),
    ("three_quarter", -PI / 4.0),
    ("side", -PI / 2.0),
    ("back", PI),
];

/// What to render.
pub struct RenderJob {
    pub character: PathBuf,
    pub motion: Option<PathBuf>,
    pub out: PathBuf,
    pub frames: u32,
    pub turntable: bool,
    pub size: (u32, u32),
    pub force: bool,
}

/// Which clip plays: none, the file's own first animation, or one made from a BVH file.
enum Playing {
    Still,
    Own,
    Made(AnimationClip),
}

#[derive(Resource)]
struct Scene {
    file: String,
    stage: Stage,
    playing: Option<Playing>,
    own_animation: bool,
}

/// The character's root, turned for the turntable.
#[derive(Component)]
struct CharacterRoot;

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut clips: ResMut<Assets<AnimationClip>>,
    mut scene: ResMut<Scene>,
    target: Res<HeadlessTarget>,
    assets: Res<AssetServer>,
) {
    scene.stage.spawn(
        &mut commands,
        &mut meshes,
        &mut materials,
        Some(target.render_target()),
    );
    let mut root = commands.spawn((
        CharacterRoot,
        Transform::default(),
        WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset(scene.file.clone()))),
    ));
    // The file's own animation is played by the player its scene spawns
    // (`play_own_animation`); a BVH motion through `PlayMotion`, which targets joints by name.
    if let Some(Playing::Made(clip)) = scene.playing.take() {
        root.insert(PlayMotion::new(clips.add(clip)));
    }
}

/// Starts the file's first animation on the player Bevy's glTF loader gave its scene: that
/// animation's curves target the joints by their path in the file.
fn play_own_animation(
    mut commands: Commands,
    scene: Res<Scene>,
    assets: Res<AssetServer>,
    mut graphs: ResMut<Assets<AnimationGraph>>,
    mut players: Query<(Entity, &mut AnimationPlayer), Without<AnimationGraphHandle>>,
) {
    if !scene.own_animation {
        return;
    }
    for (entity, mut player) in &mut players {
        let clip = assets.load(GltfAssetLabel::Animation(0).from_asset(scene.file.clone()));
        let (graph, node) = AnimationGraph::from_clip(clip);
        player.play(node).repeat();
        commands
            .entity(entity)
            .insert(AnimationGraphHandle(graphs.add(graph)));
    }
}

pub fn render(job: &RenderJob) -> Result<Vec<PathBuf>, Failure> {
    let character = &job.character;
    let template =
        load_template(character, &TemplateOptions::default()).map_err(|e| failed(character, e))?;
    let playing = match &job.motion {
        Some(motion_path) => {
            let motion = Motion::load(motion_path, &MotionOptions::default())
                .map_err(|e| failed(motion_path, e))?;
            let clip = clip_for_template(
                &motion,
                &template,
                &JointMapOverrides::default(),
                RootMotion::Travel,
            )
            .map_err(|e| failed(motion_path, e))?;
            Playing::Made(clip)
        }
        None if job.frames > 1 => {
            // The document alone (read and checked as the template was, just above): its
            // buffers and images are Bevy's to load, inside the character's folder.
            let document = gltf::Gltf::open(character).map_err(|e| failed(character, e))?;
            if document.animations().next().is_none() {
                return Err(failed(
                    character,
                    "has no animation to render frames of; give --motion",
                ));
            }
            Playing::Own
        }
        None => Playing::Still,
    };
    let animated = !matches!(playing, Playing::Still);
    let outputs: Vec<PathBuf> = if job.turntable {
        TURNTABLE
            .iter()
            .map(|(view, _)| job.out.join(format!("turntable_{view}.png")))
            .collect()
    } else {
        (0..job.frames.max(1))
            .map(|f| job.out.join(format!("frame_{f:04}.png")))
            .collect()
    };
    if let Some(existing) = outputs.iter().find(|p| p.exists())
        && !job.force
    {
        return Err(failed(existing, "exists; pass --force to replace it"));
    }
    std::fs::create_dir_all(&job.out).map_err(|e| failed(&job.out, e))?;

    // The camera frames the character: its height fills two thirds of the frame.
    let (lo, hi) = template.mesh.bounds();
    let height = (hi.y - lo.y).max(0.1);
    let centre = (lo + hi) / 2.0;
    let stage = Stage {
        camera_position: Vec3::new(centre.x, centre.y + 0.1 * height, centre.z + 2.4 * height),
        camera_target: centre,
        ..Stage::default()
    };
    let folder = character.parent().unwrap_or(Path::new("."));
    let file = character
        .file_name()
        .ok_or_else(|| failed(character, "not a file"))?
        .to_string_lossy()
        .into_owned();
    let settings = HeadlessSettings {
        width: job.size.0,
        height: job.size.1,
        asset_folder: folder.display().to_string(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        app.add_plugins(MotionPlaybackPlugin)
            .insert_resource(Scene {
                file: file.clone(),
                stage,
                own_animation: matches!(playing, Playing::Own),
                playing: Some(playing),
            })
            // Time stands still; each frame is sought to.
            .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::ZERO))
            .add_systems(Startup, setup)
            .add_systems(Update, play_own_animation);
    })
    .map_err(|e| failed(character, e))?;
    let appeared = renderer.update_until(600, |world| {
        world.query::<&SkinnedMesh>().iter(world).next().is_some()
            || world.query::<&Mesh3d>().iter(world).count() > 1
    });
    let started = !animated
        || renderer.update_until(600, |world| {
            world
                .query_filtered::<&AnimationPlayer, With<AnimationGraphHandle>>()
                .iter(world)
                .next()
                .is_some()
        });
    if !appeared || !started {
        return Err(failed(character, "Bevy did not show the character"));
    }
    for (k, path) in outputs.iter().enumerate() {
        let world = renderer.world_mut();
        if job.turntable {
            let turn = TURNTABLE[k].1;
            for mut transform in world
                .query_filtered::<&mut Transform, With<CharacterRoot>>()
                .iter_mut(world)
            {
                transform.rotation = Quat::from_rotation_y(turn);
            }
        }
        for mut player in world.query::<&mut AnimationPlayer>().iter_mut(world) {
            for (_, animation) in player.playing_animations_mut() {
                animation.seek_to(k as f32 / FPS);
            }
        }
        let frame = renderer.capture().map_err(|e| failed(path, e))?;
        let png = png_bytes(&frame).map_err(|e| failed(path, e))?;
        write_output(path, &png, job.force)?;
    }
    Ok(outputs)
}
