//! The fit's life on an entity: a [`PictureCharacter`] waits for its inputs to load, is
//! fitted on the `AsyncComputeTaskPool` (the frame never waits for it), and its result is
//! turned into assets and entities in the frame it arrives. A change to the component during a
//! fit drops that fit's task (latest wins), so only the newest inputs ever reach the scene.

use super::assets::{AnnotatedJoints, CharacterTemplate, CorrespondenceSet};
use super::character::{
    CharacterFitFailed, CharacterFitted, CorrespondenceSource, FitStatus, FittedPictureCharacter,
    MaskSource, PictureCharacter,
};
use super::error::PictureCharacterError;
use super::job::{self, FitJob, FitOutcome, JobMask};
use super::spawn::{SceneAssets, spawn_fit};
use crate::motion::bvh::Motion;
use bevy::{
    asset::{LoadState, UntypedAssetId},
    ecs::system::SystemParam,
    prelude::*,
    tasks::{AsyncComputeTaskPool, Task, futures::check_ready},
};
use std::collections::HashSet;
use std::sync::Arc;

/// A fit running in the background.
#[derive(Component)]
pub(crate) struct FitTask(Task<Result<FitOutcome, PictureCharacterError>>);

/// The assets a fit reads.
#[derive(SystemParam)]
pub(crate) struct FitInputs<'w> {
    server: Res<'w, AssetServer>,
    images: Res<'w, Assets<Image>>,
    templates: Res<'w, Assets<CharacterTemplate>>,
    correspondences: Res<'w, Assets<CorrespondenceSet>>,
    joints: Res<'w, Assets<AnnotatedJoints>>,
    motions: Res<'w, Assets<Motion>>,
}

/// Why a fit cannot start yet.
pub(crate) enum NotYet {
    /// An input is still loading.
    Loading,
    /// An input failed, or the inputs do not go together.
    Failed(PictureCharacterError),
}

impl From<PictureCharacterError> for NotYet {
    fn from(error: PictureCharacterError) -> Self {
        NotYet::Failed(error)
    }
}

impl FitInputs<'_> {
    /// The asset behind `handle` once it is loaded.
    fn ready<'a, A: Asset>(
        &self,
        assets: &'a Assets<A>,
        handle: &Handle<A>,
        input: &'static str,
    ) -> Result<&'a A, NotYet> {
        if let Some(asset) = assets.get(handle) {
            return Ok(asset);
        }
        match self.server.get_load_state(handle) {
            Some(LoadState::Loading) => Err(NotYet::Loading),
            Some(LoadState::Failed(error)) => Err(NotYet::Failed(PictureCharacterError::Asset {
                input,
                path: handle
                    .path()
                    .map_or_else(|| "(unnamed)".into(), |p| p.to_string()),
                reason: error.to_string(),
            })),
            // Asked for, not started yet.
            Some(LoadState::NotLoaded) if handle.path().is_some() => Err(NotYet::Loading),
            // Loaded and then removed, or added to the assets and then removed.
            _ => Err(NotYet::Failed(PictureCharacterError::Removed { input })),
        }
    }

    /// The job for `spec` once every input has loaded. Only cheap copies are made here; the
    /// pictures are read out of their images in the job, off the frame.
    fn job(&self, spec: &PictureCharacter) -> Result<FitJob, NotYet> {
        let picture = self.ready(&self.images, &spec.picture, "picture")?.clone();
        let mask = match &spec.mask {
            MaskSource::Alpha => JobMask::Alpha,
            MaskSource::Automatic => JobMask::Automatic,
            MaskSource::Image(handle) => {
                JobMask::Image(Box::new(self.ready(&self.images, handle, "mask")?.clone()))
            }
        };
        let template = self.ready(&self.templates, &spec.template, "template")?;
        let (correspondences, joints) = match &spec.correspondences {
            CorrespondenceSource::Pairs(pairs) => (pairs.clone(), None),
            CorrespondenceSource::File(handle) => {
                let set = self.ready(&self.correspondences, handle, "correspondence file")?;
                (set.0.clone(), None)
            }
            CorrespondenceSource::Joints(handle) => {
                let joints = self.ready(&self.joints, handle, "joints file")?;
                (Vec::new(), Some(joints.0.clone()))
            }
            CorrespondenceSource::Automatic => {
                return Err(PictureCharacterError::AutomaticCorrespondences.into());
            }
        };
        let mut motions = Vec::with_capacity(spec.motions.len());
        for (i, handle) in spec.motions.iter().enumerate() {
            let motion = self.ready(&self.motions, handle, "motion")?;
            let name = handle
                .path()
                .and_then(|p| p.path().file_stem())
                .map_or_else(|| format!("motion {i}"), |s| s.to_string_lossy().into());
            motions.push((name, motion.clone()));
        }
        let mut props = Vec::with_capacity(spec.props.len());
        for prop in &spec.props {
            let mask = self.ready(&self.images, &prop.mask, "prop mask")?.clone();
            let template = self.ready(&self.templates, &prop.template, "prop template")?;
            props.push((mask, template.0.clone()));
        }
        Ok(FitJob {
            picture,
            mask,
            template: template.0.clone(),
            correspondences,
            joints,
            motions,
            props,
            backdrop: spec.backdrop,
            root_motion: spec.root_motion,
        })
    }
}

/// The inputs modified since the last frame.
#[derive(SystemParam)]
pub(crate) struct InputChanges<'w, 's> {
    images: MessageReader<'w, 's, AssetEvent<Image>>,
    templates: MessageReader<'w, 's, AssetEvent<CharacterTemplate>>,
    correspondences: MessageReader<'w, 's, AssetEvent<CorrespondenceSet>>,
    joints: MessageReader<'w, 's, AssetEvent<AnnotatedJoints>>,
    motions: MessageReader<'w, 's, AssetEvent<Motion>>,
}

fn modified<A: Asset>(
    events: &mut MessageReader<AssetEvent<A>>,
) -> impl Iterator<Item = UntypedAssetId> {
    events.read().filter_map(|event| match event {
        AssetEvent::Modified { id } => Some(id.untyped()),
        _ => None,
    })
}

/// Marks a character changed (so that it is fitted again) when one of its inputs changed.
pub(crate) fn refit_changed_inputs(
    mut changes: InputChanges,
    mut characters: Query<&mut PictureCharacter>,
) {
    let changed: HashSet<UntypedAssetId> = modified(&mut changes.images)
        .chain(modified(&mut changes.templates))
        .chain(modified(&mut changes.correspondences))
        .chain(modified(&mut changes.joints))
        .chain(modified(&mut changes.motions))
        .collect();
    if changed.is_empty() {
        return;
    }
    for mut spec in &mut characters {
        if spec.inputs().any(|id| changed.contains(&id)) {
            spec.set_changed();
        }
    }
}

/// Marks a changed character queued (dropping a fit of its older inputs) and starts the fit
/// of each queued character whose inputs have all loaded.
pub(crate) fn start_fits(
    mut commands: Commands,
    mut characters: Query<(Entity, Ref<PictureCharacter>, &mut FitStatus)>,
    inputs: FitInputs,
    mut failures: MessageWriter<CharacterFitFailed>,
) {
    for (entity, spec, mut status) in &mut characters {
        if spec.is_changed() {
            commands.entity(entity).remove::<FitTask>();
            *status = FitStatus::Queued;
        }
        if !matches!(*status, FitStatus::Queued) {
            continue;
        }
        match inputs.job(&spec) {
            Ok(job) => {
                let task = AsyncComputeTaskPool::get().spawn(async move { job::run(job) });
                commands.entity(entity).insert(FitTask(task));
                *status = FitStatus::Fitting;
            }
            Err(NotYet::Loading) => {}
            Err(NotYet::Failed(error)) => fail(entity, error, &mut status, &mut failures),
        }
    }
}

/// Turns each finished fit into the character's assets and entities, replacing those of the
/// fit before it.
pub(crate) fn finish_fits(
    mut commands: Commands,
    mut fits: Query<(
        Entity,
        &mut FitTask,
        &mut FitStatus,
        Option<&FittedPictureCharacter>,
    )>,
    mut assets: SceneAssets,
    mut fitted: MessageWriter<CharacterFitted>,
    mut failures: MessageWriter<CharacterFitFailed>,
) {
    for (entity, mut task, mut status, previous) in &mut fits {
        let Some(result) = check_ready(&mut task.0) else {
            continue;
        };
        commands.entity(entity).remove::<FitTask>();
        match result {
            Ok(outcome) => {
                for part in previous.iter().flat_map(|p| p.parts()) {
                    commands.entity(part).despawn();
                }
                let parts = spawn_fit(&mut commands, entity, outcome, &mut assets);
                commands.entity(entity).insert(parts);
                *status = FitStatus::Fitted;
                fitted.write(CharacterFitted { entity });
            }
            Err(error) => fail(entity, error, &mut status, &mut failures),
        }
    }
}

fn fail(
    entity: Entity,
    error: PictureCharacterError,
    status: &mut FitStatus,
    failures: &mut MessageWriter<CharacterFitFailed>,
) {
    warn!("picture character {entity}: {error}");
    let error = Arc::new(error);
    *status = FitStatus::Failed(error.clone());
    failures.write(CharacterFitFailed { entity, error });
}
