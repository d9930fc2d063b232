//! A finished fit as assets and entities, in two steps: `add_assets` adds its assets to
//! their collections, `spawn_fit` spawns the entities that draw them — the skinned
//! character under a body entity (its joints named and parented in the fitted rest pose, each
//! with its animation target id), each companion likewise, the props and the room (wall,
//! floor and ground), all children of the [`super::PictureCharacter`]'s entity. A refit in
//! place (`replace_character`) puts the character's new assets where the old ones were and
//! moves the joints it already has; `place_models` stands the character, its companions and
//! its props where their placements say.

use super::components::{CompanionBody, FittedPictureCharacter, PictureCharacter, PictureRoom};
use super::fitting::CharacterFit;
use super::job::{CharacterParts, FitOutcome};
use crate::core::{
    FittedCharacter, compose::SceneLayout, job::FinishedJob, room::Room, template::Skeleton,
};
use crate::draw::{CharacterMaterial, PictureSurfaceMaterial, character_material, picture_surface};
use crate::motion::{clip::joint_target, play::PlayMotion};
use bevy::{
    camera::visibility::DynamicSkinnedMeshBounds,
    ecs::system::SystemParam,
    light::NotShadowCaster,
    mesh::skinning::{SkinnedMesh, SkinnedMeshInverseBindposes},
    prelude::*,
};
use std::sync::Arc;

/// The asset collections a fit adds to.
#[derive(SystemParam)]
pub(crate) struct SceneAssets<'w> {
    meshes: ResMut<'w, Assets<Mesh>>,
    images: ResMut<'w, Assets<Image>>,
    character_materials: ResMut<'w, Assets<CharacterMaterial>>,
    surface_materials: ResMut<'w, Assets<PictureSurfaceMaterial>>,
    inverse_bindposes: ResMut<'w, Assets<SkinnedMeshInverseBindposes>>,
    clips: ResMut<'w, Assets<AnimationClip>>,
}

impl SceneAssets<'_> {
    /// The images (a part's mask among them), to read.
    pub(crate) fn images(&self) -> &Assets<Image> {
        &self.images
    }
}

/// Each joint's rest transform relative to its parent joint, in the skeleton's order.
pub fn local_rests(skeleton: &Skeleton) -> Vec<Transform> {
    skeleton
        .joints
        .iter()
        .map(|joint| {
            let parent_rest = joint
                .parent
                .map_or(Mat4::IDENTITY, |p| skeleton.joints[p].rest);
            Transform::from_matrix(parent_rest.inverse() * joint.rest)
        })
        .collect()
}

/// Spawns `skeleton`'s joints below `parent`, each named and placed at its rest transform
/// relative to its parent joint, with the animation target id of its name; returns them in
/// the skeleton's order.
pub fn spawn_skeleton(commands: &mut Commands, skeleton: &Skeleton, parent: Entity) -> Vec<Entity> {
    let joints: Vec<Entity> = skeleton
        .joints
        .iter()
        .zip(local_rests(skeleton))
        .map(|(joint, rest)| {
            commands
                .spawn((
                    Name::new(joint.name.clone()),
                    joint_target(&joint.name),
                    rest,
                ))
                .id()
        })
        .collect();
    for (joint, entity) in skeleton.joints.iter().zip(&joints) {
        let above = joint.parent.map_or(parent, |p| joints[p]);
        commands.entity(above).add_child(*entity);
    }
    joints
}

/// A fit's assets, added to their collections.
pub(crate) struct FitAssets {
    character: CharacterAssets,
    companions: Vec<CharacterAssets>,
    props: Vec<(Handle<Mesh>, Handle<CharacterMaterial>)>,
    /// The room's wall, floor and ground: their meshes and materials, and its layout.
    room: Option<(RoomAssets, Room)>,
    layout: SceneLayout,
}

/// A room surface's mesh and material.
type SurfaceAssets = (Handle<Mesh>, Handle<PictureSurfaceMaterial>);

/// The room's surfaces.
struct RoomAssets {
    wall: SurfaceAssets,
    floor: SurfaceAssets,
    plain_wall: SurfaceAssets,
    ground: SurfaceAssets,
}

/// The fitted character's own assets: those a refit replaces in place.
struct CharacterAssets {
    mesh: Handle<Mesh>,
    texture: Handle<Image>,
    material: Handle<CharacterMaterial>,
    inverse_bindposes: Option<Handle<SkinnedMeshInverseBindposes>>,
    clips: Vec<(String, Handle<AnimationClip>)>,
}

/// Each joint's rest inverted: the skin's bind poses.
fn inverse_bindposes(skeleton: &Skeleton) -> SkinnedMeshInverseBindposes {
    SkinnedMeshInverseBindposes::from(
        skeleton
            .joints
            .iter()
            .map(|j| j.rest.inverse())
            .collect::<Vec<_>>(),
    )
}

/// A fitted character's `parts` added to their collections, with the bind poses of its
/// `skeleton`.
fn character_assets(
    CharacterParts {
        mesh,
        texture,
        clips,
    }: CharacterParts,
    skeleton: Option<&Skeleton>,
    assets: &mut SceneAssets,
) -> CharacterAssets {
    let texture_size = texture.size();
    let texture = assets.images.add(texture);
    CharacterAssets {
        mesh: assets.meshes.add(mesh),
        material: assets
            .character_materials
            .add(character_material(texture.clone(), texture_size)),
        texture,
        inverse_bindposes: skeleton
            .map(|skeleton| assets.inverse_bindposes.add(inverse_bindposes(skeleton))),
        clips: clips
            .into_iter()
            .map(|(name, clip)| (name, assets.clips.add(clip)))
            .collect(),
    }
}

/// Adds `outcome`'s assets to their collections; gives them back with the fit they came
/// from.
pub(crate) fn add_assets(
    outcome: FitOutcome,
    assets: &mut SceneAssets,
) -> (FitAssets, FinishedJob) {
    let FitOutcome {
        job,
        character,
        companions,
        props,
        room,
    } = outcome;
    let character = character_assets(character, job.fitted().model.skeleton.as_ref(), assets);
    let companions = (companions.into_iter().zip(&job.companions))
        .map(|(parts, companion)| {
            character_assets(parts, companion.fitted.model.skeleton.as_ref(), assets)
        })
        .collect();
    let props = props
        .into_iter()
        .map(|prop| {
            let size = prop.texture.size();
            let material = character_material(assets.images.add(prop.texture), size);
            (
                assets.meshes.add(prop.mesh),
                assets.character_materials.add(material),
            )
        })
        .collect();
    let layout = job.layout;
    let room = room.zip(job.backdrop.as_ref()).map(|(parts, backdrop)| {
        let picture = assets.images.add(parts.picture);
        let mut surface = |mesh: Mesh, picture: Option<Handle<Image>>, colour: Color| {
            let material = picture_surface(picture, colour);
            (
                assets.meshes.add(mesh),
                assets.surface_materials.add(material),
            )
        };
        let on_picture = Some(picture);
        let (plain_wall, wall_colour) = parts.plain_wall;
        let (ground, ground_colour) = parts.ground;
        let room_assets = RoomAssets {
            wall: surface(parts.wall, on_picture.clone(), Color::WHITE),
            floor: surface(parts.floor, on_picture, Color::WHITE),
            plain_wall: surface(plain_wall, None, wall_colour),
            ground: surface(ground, None, ground_colour),
        };
        (room_assets, backdrop.room)
    });
    let fit_assets = FitAssets {
        character,
        companions,
        props,
        room,
        layout,
    };
    (fit_assets, job)
}

/// Spawns the entities that draw `fit_assets` below `root`; `job` is the fit they came from.
pub(crate) fn spawn_fit(
    commands: &mut Commands,
    root: Entity,
    fit_assets: FitAssets,
    job: &FinishedJob,
) -> FittedPictureCharacter {
    let FitAssets {
        character,
        companions,
        props,
        room,
        layout,
    } = fit_assets;
    let fitted = job.fitted();
    let (body, joints) = spawn_body(commands, root, "picture character", &character, fitted);
    let companions = (companions.into_iter().zip(&job.companions))
        .enumerate()
        .map(|(i, (assets, companion))| {
            let name = format!("companion {i}");
            // Stood by its placement as the character and the props are ([`place_models`],
            // later in the same frame).
            let (body, joints) = spawn_body(commands, root, &name, &assets, &companion.fitted);
            CompanionBody {
                body,
                joints,
                clips: assets.clips,
            }
        })
        .collect();

    let props = props
        .into_iter()
        .enumerate()
        .map(|(i, (mesh, material))| {
            let entity = commands
                .spawn((
                    Name::new(format!("prop {i}")),
                    Mesh3d(mesh),
                    MeshMaterial3d(material),
                ))
                .id();
            commands.entity(root).add_child(entity);
            entity
        })
        .collect();

    let room = room.map(|(assets, layout)| {
        // The room takes shadows and casts none: the models stand in it.
        let mut spawn = |name: &'static str, (mesh, material): SurfaceAssets| {
            let entity = commands
                .spawn((
                    Name::new(name),
                    Mesh3d(mesh),
                    MeshMaterial3d(material),
                    NotShadowCaster,
                ))
                .id();
            commands.entity(root).add_child(entity);
            entity
        };
        PictureRoom {
            wall: spawn("wall", assets.wall),
            floor: spawn("floor", assets.floor),
            plain_wall: spawn("plain wall", assets.plain_wall),
            ground: spawn("ground", assets.ground),
            layout,
        }
    });
    FittedPictureCharacter {
        body,
        joints,
        mesh: character.mesh,
        texture: character.texture,
        material: character.material,
        inverse_bindposes: character.inverse_bindposes,
        clips: character.clips,
        companions,
        props,
        room,
        layout,
        fit: Arc::new(fitted.clone()),
    }
}

/// Spawns the entity named `name` below `root` that draws a character fitted as `fitted`
/// with `assets`: its skinned mesh, and its joints (given back in the skeleton's order),
/// playing its first clip.
fn spawn_body(
    commands: &mut Commands,
    root: Entity,
    name: &str,
    assets: &CharacterAssets,
    fitted: &FittedCharacter,
) -> (Entity, Vec<Entity>) {
    let body = commands
        .spawn((Name::new(name.to_owned()), Transform::default()))
        .id();
    commands.entity(root).add_child(body);
    let drawn = commands
        .spawn((
            Mesh3d(assets.mesh.clone()),
            MeshMaterial3d(assets.material.clone()),
        ))
        .id();
    commands.entity(body).add_child(drawn);
    let joints = match (&fitted.model.skeleton, &assets.inverse_bindposes) {
        (Some(skeleton), Some(inverse_bindposes)) => {
            let joints = spawn_skeleton(commands, skeleton, body);
            commands.entity(drawn).insert((
                SkinnedMesh {
                    inverse_bindposes: inverse_bindposes.clone(),
                    joints: joints.clone(),
                },
                DynamicSkinnedMeshBounds,
            ));
            joints
        }
        _ => Vec::new(),
    };
    if let (Some((_, clip)), false) = (assets.clips.first(), joints.is_empty()) {
        commands.entity(body).insert(PlayMotion::new(clip.clone()));
    }
    (body, joints)
}

/// Puts a refit's `parts` where `character`'s assets were (the same handles, so everything
/// that draws or plays them goes on), and moves its `joints` to the refit's rest pose; the
/// joints' rotations are the playing motion's from the next frame on.
pub(crate) fn replace_character(
    character: &mut FittedPictureCharacter,
    parts: CharacterParts,
    job: &FinishedJob,
    assets: &mut SceneAssets,
    joints: &mut Query<&mut Transform>,
) {
    let fitted = job.fitted();
    if let Some(mut mesh) = assets.meshes.get_mut(&character.mesh) {
        *mesh = parts.mesh;
    }
    let texture_size = parts.texture.size();
    if let Some(mut texture) = assets.images.get_mut(&character.texture) {
        *texture = parts.texture;
    }
    if let Some(mut material) = assets.character_materials.get_mut(&character.material) {
        *material = character_material(character.texture.clone(), texture_size);
    }
    for ((_, handle), (_, clip)) in character.clips.iter().zip(parts.clips) {
        if let Some(mut old) = assets.clips.get_mut(handle) {
            *old = clip;
        }
    }
    if let (Some(skeleton), Some(handle)) = (&fitted.model.skeleton, &character.inverse_bindposes) {
        if let Some(mut poses) = assets.inverse_bindposes.get_mut(handle) {
            *poses = inverse_bindposes(skeleton);
        }
        for (&joint, rest) in character.joints.iter().zip(local_rests(skeleton)) {
            if let Ok(mut transform) = joints.get_mut(joint) {
                *transform = rest;
            }
        }
    }
    character.fit = Arc::new(fitted.clone());
}

/// A fitted character: where it and its props are asked to stand, what stands for them, and
/// their fit.
type PlacedModels = (
    &'static PictureCharacter,
    &'static FittedPictureCharacter,
    &'static CharacterFit,
);

/// A character whose placements or fit changed.
type Moved = Or<(Changed<PictureCharacter>, Changed<FittedPictureCharacter>)>;

/// Puts each fitted character, its companions and its props where their placements say,
/// whenever the character or its fit changes: about the feet the fit gave them, so that
/// however they are moved, turned or scaled they stand on the floor.
pub(crate) fn place_models(
    characters: Query<PlacedModels, Moved>,
    mut transforms: Query<&mut Transform>,
) {
    for (spec, fitted, fit) in &characters {
        let placements = spec.placements();
        for (model, _, matrix) in fit.job().placed_models(&placements) {
            let placed = Transform::from_matrix(matrix);
            if let Some(entity) = fitted.entity_of(model)
                && let Ok(mut transform) = transforms.get_mut(entity)
                && *transform != placed
            {
                *transform = placed;
            }
        }
    }
}
