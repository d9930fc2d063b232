//! A character walking with its motion's travel ([`PictureCharacter::root_motion`]), or one
//! of its companions, stops at a prop's side rather than walk through it: each frame, after the animation has moved its
//! hips, a step that would take them into a prop standing on the floor (its footprint
//! widened by the character's own half-depth) is held back, so that the character walks on
//! the spot there until its path turns away. A prop it stands on (whose top is at or below
//! its feet) is no obstacle. A prop's footprint is its box along the scene's axes (a turned
//! prop's is larger than the prop). The floor is level, so the feet stay on it as captured.

use super::components::{FittedPictureCharacter, PictureCharacter};
use super::fitting::CharacterFit;
use crate::core::{FittedCharacter, compose::feet_of, template::TriMesh};
use crate::motion::retarget::Retargeted;
use bevy::math::Affine3A;
use bevy::prelude::*;

/// On a body walking with its motion's travel: the travel its obstacles have held back,
/// where its motion put its hips the frame before (along the ground, in the scene's space), and the hips' translation as this
/// system last left it (a frame the animation did not move them leaves it so).
#[derive(Component, Default)]
pub(crate) struct HeldBack {
    held: Vec2,
    last: Option<Vec2>,
    written: Option<Vec3>,
}

/// A step longer than this (metres in a frame) is the motion starting again, not a step: it
/// is taken whole, and what was held back is let go.
const RESTART_STEP: f32 = 0.5;

/// How far above the character's feet (metres) the top of a prop it stands on may be.
const STANDING_ON: f32 = 0.02;

/// A prop's footprint on the ground (least and greatest x and z), widened by `reach`.
struct Footprint {
    lo: Vec2,
    hi: Vec2,
}

impl Footprint {
    fn holds(&self, at: Vec2) -> bool {
        at.cmpge(self.lo).all() && at.cmple(self.hi).all()
    }
}

/// A body that may walk with its motion's travel: its entity, its joints, the first motion
/// it plays and the fit it plays on.
struct Walker<'a> {
    body: Entity,
    joints: &'a [Entity],
    moved: &'a Retargeted,
    fitted: &'a FittedCharacter,
}

/// Holds back the steps of each travelling character (and each of its companions) that would
/// take it into a prop.
pub(crate) fn stop_at_props(
    mut commands: Commands,
    characters: Query<(&PictureCharacter, &FittedPictureCharacter, &CharacterFit)>,
    mut held_backs: Query<&mut HeldBack>,
    mut transforms: Query<&mut Transform>,
) {
    for (spec, fitted, fit) in &characters {
        if !spec.root_motion || fitted.props.is_empty() {
            continue;
        }
        let job = fit.job();
        let first = job.motions.first().map(|(_, moved)| Walker {
            body: fitted.body,
            joints: &fitted.joints,
            moved,
            fitted: job.fitted(),
        });
        let companions =
            (fitted.companions.iter().zip(&job.companions)).filter_map(|(spawned, companion)| {
                let (_, moved) = companion.motions.first()?;
                Some(Walker {
                    body: spawned.body,
                    joints: &spawned.joints,
                    moved,
                    fitted: &companion.fitted,
                })
            });
        let props: Vec<(Entity, &TriMesh)> = (fitted.props.iter().copied())
            .zip(job.props.iter().map(|prop| &prop.prop.placed.mesh))
            .collect();
        for walker in first.into_iter().chain(companions) {
            match held_backs.get_mut(walker.body) {
                Ok(mut held_back) => hold_back(&walker, &props, &mut held_back, &mut transforms),
                Err(_) => {
                    commands.entity(walker.body).insert(HeldBack::default());
                }
            }
        }
    }
}

/// Holds back `walker`'s step this frame if it would take it into one of `props` (each its
/// entity and its mesh, in the scene's space).
fn hold_back(
    walker: &Walker,
    props: &[(Entity, &TriMesh)],
    held_back: &mut HeldBack,
    transforms: &mut Query<&mut Transform>,
) {
    let (Some(skeleton), Ok(body), Some(&hips)) = (
        walker.fitted.model.skeleton.as_ref(),
        transforms.get(walker.body),
        walker.joints.get(walker.moved.hips),
    ) else {
        return;
    };
    // The hips' translation is in their parent joint's rest frame (the parent stays at
    // rest), and the joints' rests are in the body's space.
    let parent = skeleton.joints[walker.moved.hips]
        .parent
        .map_or(Mat4::IDENTITY, |p| skeleton.joints[p].rest);
    let to_scene = Affine3A::from_mat4(body.to_matrix() * parent);
    let mesh = &walker.fitted.model.mesh;
    let feet = body
        .transform_point(feet_of(&mesh.positions, &walker.fitted.view))
        .y;
    let (lo, hi) = mesh.bounds();
    let reach = (hi.z - lo.z) / 2.0 * body.scale.z;
    let footprints: Vec<Footprint> = props
        .iter()
        .filter_map(|&(prop, prop_mesh)| {
            let placed = transforms.get(prop).ok()?;
            let corners: Vec<Vec3> = (prop_mesh.positions.iter())
                .map(|&p| placed.transform_point(p))
                .collect();
            let top = corners.iter().map(|p| p.y).fold(f32::MIN, f32::max);
            (top > feet + STANDING_ON).then(|| {
                let (lo, hi) = corners.iter().fold(
                    (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)),
                    |(lo, hi), p| (lo.min(p.xz()), hi.max(p.xz())),
                );
                Footprint {
                    lo: lo - reach,
                    hi: hi + reach,
                }
            })
        })
        .collect();
    let Ok(mut hips_at) = transforms.get_mut(hips) else {
        return;
    };
    // Not moved by the animation this frame (paused, or stopped): nothing to hold.
    if held_back.written == Some(hips_at.translation) {
        return;
    }
    let raw = to_scene.transform_point3(hips_at.translation);
    let now = raw.xz();
    if let Some(last) = held_back.last {
        let step = now - last;
        let inside = |at: Vec2| footprints.iter().any(|footprint| footprint.holds(at));
        if step.length() > RESTART_STEP {
            held_back.held = Vec2::ZERO;
        } else if inside(now - held_back.held) && !inside(last - held_back.held) {
            // A step into a prop, not one within it (a character drawn against a prop may
            // start inside the widened footprint) or out of it.
            held_back.held += step;
        }
    }
    held_back.last = Some(now);
    let shown = raw - Vec3::new(held_back.held.x, 0.0, held_back.held.y);
    hips_at.translation = to_scene.inverse().transform_point3(shown);
    held_back.written = Some(hips_at.translation);
}
