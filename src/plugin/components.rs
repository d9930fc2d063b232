//! What an app spawns to get a character out of a picture ([`PictureCharacter`]), how far its
//! fit has come ([`FitStatus`]), and what it becomes ([`FittedPictureCharacter`]).

use super::assets::{AnnotatedJoints, CharacterTemplate, CorrespondenceSet};
use super::error::PictureCharacterError;
use crate::core::{
    CorrespondenceSource, FittedCharacter, MaskSource, PartSource, PoseTurns,
    compose::{Placement, SceneLayout, SceneModel, ScenePlacements},
    job::JobStage,
    room::Room,
    texture::paint::TexturePaint,
};
use crate::draw::CharacterMaterial;
use crate::motion::{bvh::Motion, clip::RootMotion};
use bevy::{
    asset::UntypedAssetId, camera::ScalingMode, mesh::skinning::SkinnedMeshInverseBindposes,
    prelude::*,
};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Where a [`PictureCharacter`]'s coverage comes from: the picture's alpha, a mask image,
/// or an estimate from the picture's background.
pub type CharacterMask = MaskSource<Handle<Image>>;

/// How a [`PictureCharacter`]'s template is matched to its outline (§4.1): a correspondence
/// file, the picture's annotated joints, or (not yet) the picture alone.
pub type CharacterCorrespondences =
    CorrespondenceSource<Handle<CorrespondenceSet>, Handle<AnnotatedJoints>>;

/// A limb drawn in front of the character's body (an arm across the chest, §3) and its mask:
/// a grey image of the picture's size, white on the part.
pub type CharacterPart = PartSource<Handle<Image>>;

/// A rigid object in the picture (a box, a stack of books), fitted with a rigid template and
/// placed beside the character (paper Fig. 6).
#[derive(Clone, Debug, PartialEq, Reflect)]
pub struct PictureProp {
    /// The object's coverage: a grey mask of the picture's size.
    pub mask: Handle<Image>,
    /// A template without a skin (the default box: `templates/box.glb`).
    pub template: Handle<CharacterTemplate>,
    /// Where it stands in the scene, against where the picture put it.
    pub placement: Placement,
}

/// Another character drawn in the same picture as a [`PictureCharacter`], fitted to its own
/// mask beside it (in parallel), and stood where the picture shows it: on the floor of the
/// picture's room, or on the prop under its feet ([`crate::core::standing`]).
#[derive(Clone, Debug, PartialEq, Reflect)]
pub struct PictureCompanion {
    /// Its coverage: a grey mask of the picture's size.
    pub mask: Handle<Image>,
    pub template: Handle<CharacterTemplate>,
    pub correspondences: CharacterCorrespondences,
    /// BVH motions, retargeted onto its fitted skeleton; the first one plays, in place or
    /// travelling as the [`PictureCharacter::root_motion`] says.
    pub motions: Vec<Handle<Motion>>,
    /// Where it stands in the scene, against where the picture put it.
    pub placement: Placement,
}

/// A character to lift out of a picture. Spawned on an entity, it is fitted in the background
/// (see [`FitStatus`]); when the fit is done the entity gets a [`FittedPictureCharacter`]
/// and children that draw it: the skinned, textured character (playing the first motion),
/// the picture's other characters ([`PictureCharacter::companions`]), the props, and — with [`PictureCharacter::backdrop`] — the completed picture behind them
/// and a ground under them. The entity's transform places the whole picture in the world.
///
/// Changing the component, or one of its input assets (a file edited while Bevy watches the
/// asset folder), fits it again; a fit of older inputs is dropped, and the last finished fit
/// stays in place until the new one replaces it.
#[derive(Component, Clone, Debug, PartialEq, Reflect)]
#[reflect(Component)]
#[require(Transform, Visibility, FitStatus)]
pub struct PictureCharacter {
    pub picture: Handle<Image>,
    pub mask: CharacterMask,
    pub template: Handle<CharacterTemplate>,
    pub correspondences: CharacterCorrespondences,
    /// Turns of the template's joints by hand (§3), after the pose from the joints. With
    /// turns, correspondences on vertices the turned template's outline lacks are carried
    /// to the nearest it has ([`crate::core::OffOutline::Carry`]).
    pub pose: PoseTurns,
    /// Limbs drawn in front of the body, each fitted to its own mask's outline (§3).
    pub parts: Vec<CharacterPart>,
    /// Strokes painted on the character's texture by hand (§4.5).
    pub paint: TexturePaint,
    /// BVH motions, retargeted onto the fitted skeleton; the first one plays.
    pub motions: Vec<Handle<Motion>>,
    /// Whether motions carry the character across the scene as they were captured; by
    /// default they play in place, where the character was drawn.
    pub root_motion: bool,
    /// The other characters drawn in the picture, each fitted to its own mask.
    pub companions: Vec<PictureCompanion>,
    pub props: Vec<PictureProp>,
    /// Whether to show the picture, completed where the character and props were, behind
    /// them, and a ground under their feet that takes their shadows.
    pub backdrop: bool,
    /// Where the character stands in the scene, against where the picture put it: changed,
    /// the character moves (its fit stays as it is).
    pub placement: Placement,
}

impl PictureCharacter {
    /// The character of `picture` (a cut-out: its alpha is the mask), fitted with
    /// `template` to the given correspondences.
    pub fn new(
        picture: Handle<Image>,
        template: Handle<CharacterTemplate>,
        correspondences: CharacterCorrespondences,
    ) -> Self {
        PictureCharacter {
            picture,
            mask: MaskSource::Alpha,
            template,
            correspondences,
            pose: PoseTurns::default(),
            parts: Vec::new(),
            paint: TexturePaint::default(),
            motions: Vec::new(),
            root_motion: false,
            companions: Vec::new(),
            props: Vec::new(),
            backdrop: false,
            placement: Placement::default(),
        }
    }

    pub fn with_mask(mut self, mask: Handle<Image>) -> Self {
        self.mask = MaskSource::Image(mask);
        self
    }

    pub fn with_motion(mut self, motion: Handle<Motion>) -> Self {
        self.motions.push(motion);
        self
    }

    pub fn with_companion(mut self, companion: PictureCompanion) -> Self {
        self.companions.push(companion);
        self
    }

    pub fn with_prop(mut self, prop: PictureProp) -> Self {
        self.props.push(prop);
        self
    }

    pub fn with_backdrop(mut self) -> Self {
        self.backdrop = true;
        self
    }

    /// Whether this character can be refitted in place from a fit of `fitted`: it differs
    /// from it in its correspondences, its turns by hand, its parts drawn in front, its
    /// paint and where it, its companions and its props are placed alone, so the fit
    /// re-solves for new pairs on the same pose (the same joints, the joints found in both,
    /// or the rest pose in both), or (for new turns, joints or parts) fits a new session on
    /// the same template, picture and outline.
    pub fn refits_in_place_from(&self, fitted: &PictureCharacter) -> bool {
        let same_but_correspondences = PictureCharacter {
            correspondences: self.correspondences.clone(),
            pose: self.pose.clone(),
            parts: self.parts.clone(),
            paint: self.paint.clone(),
            placement: self.placement,
            props: self.props.clone(),
            companions: self.companions.clone(),
            ..fitted.clone()
        };
        let same_props = self.props.len() == fitted.props.len()
            && (self.props.iter().zip(&fitted.props))
                .all(|(prop, was)| prop.mask == was.mask && prop.template == was.template);
        let same_companions = self.companions.len() == fitted.companions.len()
            && (self.companions.iter().zip(&fitted.companions)).all(|(companion, was)| {
                PictureCompanion {
                    placement: was.placement,
                    ..companion.clone()
                } == *was
            });
        same_props && same_companions && same_but_correspondences == *self
    }

    /// Where it, its companions and its props stand in the scene.
    pub fn placements(&self) -> ScenePlacements {
        ScenePlacements {
            character: self.placement,
            companions: self.companions.iter().map(|c| c.placement).collect(),
            props: self.props.iter().map(|p| p.placement).collect(),
        }
    }

    /// Stands `model` at `placement` (nothing, for a model it does not have).
    pub fn place(&mut self, model: SceneModel, placement: Placement) {
        let placed = match model {
            SceneModel::Character => Some(&mut self.placement),
            SceneModel::Companion(i) => self.companions.get_mut(i).map(|c| &mut c.placement),
            SceneModel::Prop(i) => self.props.get_mut(i).map(|p| &mut p.placement),
        };
        if let Some(placed) = placed {
            *placed = placement;
        }
    }

    /// How its clips play: along the capture's path, or in place.
    pub fn root(&self) -> RootMotion {
        if self.root_motion {
            RootMotion::Travel
        } else {
            RootMotion::InPlace
        }
    }

    /// Every asset the fit reads.
    pub fn inputs(&self) -> impl Iterator<Item = UntypedAssetId> + '_ {
        let mask = match &self.mask {
            MaskSource::Image(mask) => Some(mask.id().untyped()),
            MaskSource::Alpha | MaskSource::Automatic => None,
        };
        [self.picture.id().untyped(), self.template.id().untyped()]
            .into_iter()
            .chain(mask)
            .chain(correspondence_inputs(&self.correspondences))
            .chain(
                self.parts
                    .iter()
                    .flat_map(|p| p.mask.as_ref())
                    .map(|m| m.id().untyped()),
            )
            .chain(self.motions.iter().map(|m| m.id().untyped()))
            .chain(
                self.props
                    .iter()
                    .flat_map(|p| [p.mask.id().untyped(), p.template.id().untyped()]),
            )
            .chain(self.companions.iter().flat_map(PictureCompanion::inputs))
    }
}

/// The correspondence file and the joints file `correspondences` reads, where it reads them.
fn correspondence_inputs(
    correspondences: &CharacterCorrespondences,
) -> impl Iterator<Item = UntypedAssetId> {
    let pairs = correspondences.pairs().map(|file| file.id().untyped());
    let joints = correspondences.joints().map(|joints| joints.id().untyped());
    pairs.into_iter().chain(joints)
}

impl PictureCompanion {
    /// Every asset its fit reads.
    pub fn inputs(&self) -> impl Iterator<Item = UntypedAssetId> + '_ {
        [self.mask.id().untyped(), self.template.id().untyped()]
            .into_iter()
            .chain(correspondence_inputs(&self.correspondences))
            .chain(self.motions.iter().map(|m| m.id().untyped()))
    }
}

/// How far a [`PictureCharacter`]'s fit has come.
#[derive(Component, Clone, Debug, Default, Reflect)]
#[reflect(opaque)]
#[reflect(Component, Debug, Default)]
pub enum FitStatus {
    /// Waiting for its inputs to load.
    #[default]
    Queued,
    /// Being fitted in the background (its [`FitProgress`] says how far it has come).
    Fitting,
    /// Fitted: the entity has a [`FittedPictureCharacter`].
    Fitted,
    /// Fitted, and being fitted afresh in the background for a new pose by hand or new
    /// parts drawn in front; the fit before stays in place until the new one lands.
    Refitting,
    /// Re-solved for new correspondences in the frame they changed in, and its skin being
    /// fitted afresh for them in the background (as a first fit of them would be), which
    /// takes the re-solve's place when it lands.
    Settling,
    /// The last fit failed (the one before it, if any, stays in place).
    Failed(Arc<PictureCharacterError>),
}

impl FitStatus {
    /// Whether no fit is waiting or running: the last one is fitted or failed.
    pub fn is_settled(&self) -> bool {
        matches!(self, FitStatus::Fitted | FitStatus::Failed(_))
    }

    /// Whether a change of correspondences, pose, parts or paint alone can be fitted in
    /// place: the character is settled, settling, or being refitted for a pose or parts (a
    /// newer pose or parts start again; new correspondences wait for it).
    pub fn refits_in_place(&self) -> bool {
        self.is_settled() || matches!(self, FitStatus::Refitting | FitStatus::Settling)
    }
}

/// How far a [`PictureCharacter`]'s running fit has come: the stage its job is in, told by
/// the task as it goes. On the entity while it is [`FitStatus::Fitting`].
#[derive(Component, Clone, Debug, Default)]
pub struct FitProgress(Arc<AtomicUsize>);

impl FitProgress {
    /// The stage the job is in, once it has started.
    pub fn stage(&self) -> Option<JobStage> {
        let started = self.0.load(Ordering::Relaxed);
        started.checked_sub(1).map(|i| JobStage::ALL[i])
    }

    /// How much of the job is done, 0 to 1: the stages before the one it is in.
    pub fn fraction(&self) -> f32 {
        self.stage().map_or(0.0, |stage| {
            let done = JobStage::ALL.iter().position(|&s| s == stage).unwrap_or(0);
            done as f32 / JobStage::ALL.len() as f32
        })
    }

    /// Tells it that the job is starting `stage` (from the task).
    pub(crate) fn starting(&self, stage: JobStage) {
        let i = JobStage::ALL.iter().position(|&s| s == stage).unwrap_or(0);
        self.0.store(i + 1, Ordering::Relaxed);
    }
}

/// Sent, and triggered on the character's entity (for its observers), when a
/// [`PictureCharacter`]'s fit has replaced its parts or refitted them in place. A change of
/// correspondences is told once, when its skin has been fitted afresh (its re-solve in the
/// frame of the change is not), and each step of an editor's drag once.
#[derive(Message, EntityEvent, Clone, Copy, Debug, PartialEq, Eq)]
pub struct CharacterFitted {
    pub entity: Entity,
}

/// Sent, and triggered on the character's entity (for its observers), when a
/// [`PictureCharacter`] could not be fitted or refitted.
#[derive(Message, EntityEvent, Clone, Debug)]
pub struct CharacterFitFailed {
    pub entity: Entity,
    pub error: Arc<PictureCharacterError>,
}

/// A fitted picture character: its assets and the entities that draw it, all below the
/// [`PictureCharacter`]'s entity, and where the picture's parts lie in that entity's space.
#[derive(Component, Clone, Debug, Reflect)]
#[reflect(Component, from_reflect = false)]
pub struct FittedPictureCharacter {
    /// The entity holding the character's joints and skinned mesh, which plays its motions.
    pub body: Entity,
    /// The joint entities, in the skeleton's order (named, parented, with target ids).
    pub joints: Vec<Entity>,
    pub mesh: Handle<Mesh>,
    pub texture: Handle<Image>,
    pub material: Handle<CharacterMaterial>,
    /// `None` for a rigid template.
    pub inverse_bindposes: Option<Handle<SkinnedMeshInverseBindposes>>,
    /// Each motion's name and clip, in the order given.
    pub clips: Vec<(String, Handle<AnimationClip>)>,
    /// The picture's other characters, in the order of [`PictureCharacter::companions`].
    pub companions: Vec<CompanionBody>,
    pub props: Vec<Entity>,
    /// The room the picture shows, where it is composed with a backdrop.
    #[reflect(ignore)]
    pub room: Option<PictureRoom>,
    #[reflect(ignore)]
    pub layout: SceneLayout,
    /// The fit itself: view, contour, silhouette, correspondences and timings.
    #[reflect(ignore)]
    pub fit: Arc<FittedCharacter>,
}

/// Another character of the picture, as spawned: the entity holding its joints and skinned
/// mesh (a child of the [`PictureCharacter`]'s entity, which plays its first motion), its
/// joints in its skeleton's order, and each motion's name and clip.
#[derive(Clone, Debug, Reflect)]
pub struct CompanionBody {
    pub body: Entity,
    pub joints: Vec<Entity>,
    pub clips: Vec<(String, Handle<AnimationClip>)>,
}

/// A composed picture's room, as spawned: its layout and the entities that draw its wall,
/// its floor and the plain wall and ground around them (children of the
/// [`PictureCharacter`]'s entity).
#[derive(Clone, Copy, Debug)]
pub struct PictureRoom {
    pub wall: Entity,
    pub floor: Entity,
    pub plain_wall: Entity,
    pub ground: Entity,
    pub layout: Room,
}

impl PictureRoom {
    /// Every entity that draws the room.
    pub fn entities(&self) -> [Entity; 4] {
        [self.wall, self.floor, self.plain_wall, self.ground]
    }
}

impl FittedPictureCharacter {
    /// The entity that draws `model`, if the fit has it.
    pub fn entity_of(&self, model: SceneModel) -> Option<Entity> {
        match model {
            SceneModel::Character => Some(self.body),
            SceneModel::Companion(i) => self.companions.get(i).map(|c| c.body),
            SceneModel::Prop(i) => self.props.get(i).copied(),
        }
    }

    /// Every entity this fit spawned (each with its children).
    pub fn parts(&self) -> impl Iterator<Item = Entity> + '_ {
        std::iter::once(self.body)
            .chain(self.companions.iter().map(|companion| companion.body))
            .chain(self.props.iter().copied())
            .chain(self.room.iter().flat_map(PictureRoom::entities))
    }

    /// The camera that sees the scene as the picture was drawn, in the [`PictureCharacter`]
    /// entity's space; its viewport should have the picture's aspect ratio. In a room, the
    /// room's pinhole camera ([`crate::core::room`]), which sees the floor lying flat as it
    /// was drawn; without one, orthographic, looking down −Z over the picture's rectangle,
    /// which sees the fitted models exactly as the fit placed them.
    pub fn matching_camera(&self) -> (Projection, Transform) {
        if let Some(room) = &self.room {
            let camera = &room.layout.camera;
            let (width, height) = camera.picture_size;
            let (near, far) = room.layout.depth_range();
            let projection = Projection::Perspective(PerspectiveProjection {
                fov: camera.vertical_fov(),
                aspect_ratio: width as f32 / height as f32,
                near,
                far,
                ..PerspectiveProjection::default()
            });
            let transform =
                Transform::from_translation(camera.eye).with_rotation(camera.rotation());
            return (projection, transform);
        }
        let size = self.layout.size();
        // Far enough in front that nothing of the scene is behind the camera.
        let distance = size.y * 4.0;
        let projection = Projection::from(OrthographicProjection {
            scaling_mode: ScalingMode::Fixed {
                width: size.x,
                height: size.y,
            },
            near: 0.0,
            far: distance * 2.0,
            ..OrthographicProjection::default_3d()
        });
        let eye = self.layout.camera_position(distance);
        (
            projection,
            Transform::from_translation(eye).looking_at(self.layout.centre(), Vec3::Y),
        )
    }
}
