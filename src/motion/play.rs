//! Playing clips on a character's joints: a [`PlayMotion`] on an entity finds the named joint
//! entities below it (spawned by the plugin, or by a glTF scene of the same skeleton), gives
//! each its [`joint_target`] id, and plays the clip through an `AnimationGraph` and
//! `AnimationPlayer`, looped (or not), at the given speed. Changing the clip cross-fades to
//! the new one over [`PlayMotion::fade`].

use super::clip::joint_target;
use bevy::animation::{AnimatedBy, RepeatAnimation};
use bevy::prelude::*;
use std::time::Duration;

/// Plays `clip` on the skeleton below this entity.
#[derive(Component, Clone, Debug)]
pub struct PlayMotion {
    pub clip: Handle<AnimationClip>,
    /// 1 is the capture's own speed.
    pub speed: f32,
    /// Whether the clip starts again when it ends (by default), or stops on its last frame.
    pub looped: bool,
    /// How long a change of clip takes to blend from the old to the new.
    pub fade: Duration,
}

impl PlayMotion {
    pub fn new(clip: Handle<AnimationClip>) -> Self {
        PlayMotion {
            clip,
            speed: 1.0,
            looped: true,
            fade: Duration::from_millis(300),
        }
    }

    fn repeat(&self) -> RepeatAnimation {
        if self.looped {
            RepeatAnimation::Forever
        } else {
            RepeatAnimation::Never
        }
    }
}

/// Registers the systems that start and cross-fade [`PlayMotion`]s.
#[derive(Default)]
pub struct MotionPlaybackPlugin;

impl Plugin for MotionPlaybackPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Update, (start_playing, change_clip).chain());
    }
}

/// The graph node each started [`PlayMotion`] plays, by clip.
#[derive(Component, Default)]
struct PlayingClips(Vec<(AssetId<AnimationClip>, AnimationNodeIndex)>);

/// Gives a new [`PlayMotion`]'s joints their target ids and starts its player, once its
/// joints exist (a glTF scene spawns a few frames after it is asked for).
fn start_playing(
    mut commands: Commands,
    starting: Query<(Entity, &PlayMotion), Without<PlayingClips>>,
    children: Query<&Children>,
    names: Query<&Name>,
    mut graphs: ResMut<Assets<AnimationGraph>>,
) {
    for (character, play) in &starting {
        let joints: Vec<(Entity, &Name)> = children
            .iter_descendants(character)
            .filter_map(|e| names.get(e).ok().map(|n| (e, n)))
            .collect();
        if joints.is_empty() {
            continue;
        }
        for (joint, name) in joints {
            commands
                .entity(joint)
                .insert((joint_target(name.as_str()), AnimatedBy(character)));
        }
        let (graph, node) = AnimationGraph::from_clip(play.clip.clone());
        let mut player = AnimationPlayer::default();
        let mut transitions = AnimationTransitions::new();
        transitions
            .play(&mut player, node, Duration::ZERO)
            .set_speed(play.speed)
            .set_repeat(play.repeat());
        commands.entity(character).insert((
            player,
            transitions,
            AnimationGraphHandle(graphs.add(graph)),
            PlayingClips(vec![(play.clip.id(), node)]),
        ));
    }
}

/// A [`PlayMotion`] whose clip, speed or looping changed: cross-fade to the clip, played so.
fn change_clip(
    mut changed: Query<
        (
            &PlayMotion,
            &AnimationGraphHandle,
            &mut AnimationPlayer,
            &mut AnimationTransitions,
            &mut PlayingClips,
        ),
        Changed<PlayMotion>,
    >,
    mut graphs: ResMut<Assets<AnimationGraph>>,
) {
    for (play, graph, mut player, mut transitions, mut playing) in &mut changed {
        let node = match playing.0.iter().find(|(clip, _)| *clip == play.clip.id()) {
            Some(&(_, node)) => node,
            None => {
                let Some(mut graph) = graphs.get_mut(&graph.0) else {
                    continue;
                };
                let root = graph.root;
                let node = graph.add_clip(play.clip.clone(), 1.0, root);
                playing.0.push((play.clip.id(), node));
                node
            }
        };
        if transitions.get_main_animation() == Some(node) {
            if let Some(active) = player.animation_mut(node) {
                active.set_speed(play.speed).set_repeat(play.repeat());
            }
            continue;
        }
        transitions
            .play(&mut player, node, play.fade)
            .set_speed(play.speed)
            .set_repeat(play.repeat());
    }
}
