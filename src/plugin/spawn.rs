//! A finished fit as assets and entities: the skinned character under a body entity (its
//! joints named and parented in the fitted rest pose, each with its animation target id), the
//! props, the backdrop and the ground, all children of the [`super::PictureCharacter`]'s
//! entity.

use super::character::FittedPictureCharacter;
use super::job::FitOutcome;
use crate::character::{CharacterMaterial, character_material};
use crate::core::template::Skeleton;
use crate::motion::{clip::joint_target, play::PlayMotion};
use bevy::{
    camera::visibility::DynamicSkinnedMeshBounds,
    ecs::system::SystemParam,
    light::{NotShadowCaster, NotShadowReceiver},
    mesh::skinning::{SkinnedMesh, SkinnedMeshInverseBindposes},
    prelude::*,
};
use std::sync::Arc;

/// The asset collections a fit adds to.
#[derive(SystemParam)]
pub(crate) struct SceneAssets<'w> {
    meshes: ResMut<'w, Assets<Mesh>>,
    images: ResMut<'w, Assets<Image>>,
    materials: ResMut<'w, Assets<StandardMaterial>>,
    character_materials: ResMut<'w, Assets<CharacterMaterial>>,
    inverse_bindposes: ResMut<'w, Assets<SkinnedMeshInverseBindposes>>,
    clips: ResMut<'w, Assets<AnimationClip>>,
}

/// Spawns `skeleton`'s joints below `parent`, each named and placed at its rest transform
/// relative to its parent joint, with the animation target id of its name; returns them in
/// the skeleton's order.
pub fn spawn_skeleton(commands: &mut Commands, skeleton: &Skeleton, parent: Entity) -> Vec<Entity> {
    let joints: Vec<Entity> = skeleton
        .joints
        .iter()
        .map(|joint| {
            let parent_rest = joint
                .parent
                .map_or(Mat4::IDENTITY, |p| skeleton.joints[p].rest);
            commands
                .spawn((
                    Name::new(joint.name.clone()),
                    joint_target(&joint.name),
                    Transform::from_matrix(parent_rest.inverse() * joint.rest),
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

/// Adds `outcome`'s assets and spawns its entities below `root`.
pub(crate) fn spawn_fit(
    commands: &mut Commands,
    root: Entity,
    outcome: FitOutcome,
    assets: &mut SceneAssets,
) -> FittedPictureCharacter {
    let FitOutcome {
        fitted,
        mesh,
        texture,
        clips,
        props,
        layout,
        backdrop,
    } = outcome;
    let mesh = assets.meshes.add(mesh);
    let texture_size = texture.size();
    let texture = assets.images.add(texture);
    let material = assets
        .character_materials
        .add(character_material(texture.clone(), texture_size));
    let clips: Vec<(String, Handle<AnimationClip>)> = clips
        .into_iter()
        .map(|(name, clip)| (name, assets.clips.add(clip)))
        .collect();

    let body = commands
        .spawn((Name::new("picture character"), Transform::default()))
        .id();
    commands.entity(root).add_child(body);
    let drawn = commands
        .spawn((Mesh3d(mesh.clone()), MeshMaterial3d(material.clone())))
        .id();
    commands.entity(body).add_child(drawn);
    let (joints, inverse_bindposes) = match &fitted.model.skeleton {
        Some(skeleton) => {
            let joints = spawn_skeleton(commands, skeleton, body);
            let inverse_bindposes =
                assets
                    .inverse_bindposes
                    .add(SkinnedMeshInverseBindposes::from(
                        skeleton
                            .joints
                            .iter()
                            .map(|j| j.rest.inverse())
                            .collect::<Vec<_>>(),
                    ));
            commands.entity(drawn).insert((
                SkinnedMesh {
                    inverse_bindposes: inverse_bindposes.clone(),
                    joints: joints.clone(),
                },
                DynamicSkinnedMeshBounds,
            ));
            (joints, Some(inverse_bindposes))
        }
        None => (Vec::new(), None),
    };
    if let (Some((_, clip)), false) = (clips.first(), joints.is_empty()) {
        commands.entity(body).insert(PlayMotion::new(clip.clone()));
    }

    let props = props
        .into_iter()
        .enumerate()
        .map(|(i, prop)| {
            let size = prop.texture.size();
            let material = character_material(assets.images.add(prop.texture), size);
            let entity = commands
                .spawn((
                    Name::new(format!("prop {i}")),
                    Mesh3d(assets.meshes.add(prop.mesh)),
                    MeshMaterial3d(assets.character_materials.add(material)),
                ))
                .id();
            commands.entity(root).add_child(entity);
            entity
        })
        .collect();

    let (backdrop, ground) = match backdrop {
        Some((picture, ground_colour)) => {
            let size = layout.size();
            let picture = assets.images.add(picture);
            // Unlit: the picture shows as it was drawn, whatever the scene's light.
            let backdrop = commands
                .spawn((
                    Name::new("backdrop"),
                    Mesh3d(assets.meshes.add(Rectangle::new(size.x, size.y))),
                    MeshMaterial3d(assets.materials.add(StandardMaterial {
                        base_color_texture: Some(picture),
                        unlit: true,
                        ..default()
                    })),
                    Transform::from_translation(layout.backdrop_centre()),
                    NotShadowCaster,
                    NotShadowReceiver,
                ))
                .id();
            // Seen from the matching camera the ground is edge-on, so it hides nothing of the
            // picture; seen from above it takes the character's shadow.
            let (centre, extent) = layout.ground();
            let ground = commands
                .spawn((
                    Name::new("ground"),
                    Mesh3d(
                        assets
                            .meshes
                            .add(Plane3d::new(Vec3::Y, extent / 2.0).mesh()),
                    ),
                    MeshMaterial3d(assets.materials.add(StandardMaterial {
                        base_color: ground_colour,
                        perceptual_roughness: 0.9,
                        ..default()
                    })),
                    Transform::from_translation(centre),
                    NotShadowCaster,
                ))
                .id();
            commands.entity(root).add_children(&[backdrop, ground]);
            (Some(backdrop), Some(ground))
        }
        None => (None, None),
    };
    FittedPictureCharacter {
        body,
        joints,
        mesh,
        texture,
        material,
        inverse_bindposes,
        clips,
        props,
        backdrop,
        ground,
        layout,
        fit: Arc::new(fitted),
    }
}
