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
use super::job::{self, FitJob, FitOutcome};
use super::spawn::{SceneAssets, spawn_fit};
use crate::core::{background::estimate_mask, contour::CoverageMask};
use crate::motion::bvh::Motion;
use bevy::{
    asset::{LoadState, UntypedAssetId},
    ecs::system::SystemParam,
    prelude::*,
    tasks::{AsyncComputeTaskPool, Task, futures::check_ready},
};
use image::RgbaImage;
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

impl FitInputs<'_> {
    /// The asset behind `handle` once it is loaded; `None` while it loads.
    fn get<'a, A: Asset>(
        &self,
        assets: &'a Assets<A>,
        handle: &Handle<A>,
        input: &'static str,
    ) -> Result<Option<&'a A>, PictureCharacterError> {
        if let Some(asset) = assets.get(handle) {
            return Ok(Some(asset));
        }
        match self.server.get_load_state(handle) {
            Some(LoadState::Loading) => Ok(None),
            Some(LoadState::Failed(error)) => Err(PictureCharacterError::Asset {
                input,
                path: handle
                    .path()
                    .map_or_else(|| "(unnamed)".into(), |p| p.to_string()),
                reason: error.to_string(),
            }),
            // Asked for, not started yet.
            Some(LoadState::NotLoaded) if handle.path().is_some() => Ok(None),
            // Loaded and then removed, or added to the assets and then removed.
            _ => Err(PictureCharacterError::Removed { input }),
        }
    }

    fn picture(&self, handle: &Handle<Image>) -> Result<Option<RgbaImage>, PictureCharacterError> {
        self.pixels(handle, "picture", |image| image.to_rgba8())
    }

    fn mask(
        &self,
        handle: &Handle<Image>,
        input: &'static str,
        picture: &RgbaImage,
    ) -> Result<Option<CoverageMask>, PictureCharacterError> {
        let Some(mask) = self.pixels(handle, input, |image| image.to_luma8())? else {
            return Ok(None);
        };
        if mask.dimensions() != picture.dimensions() {
            return Err(PictureCharacterError::MaskSize {
                input,
                width: mask.width(),
                height: mask.height(),
                picture_width: picture.width(),
                picture_height: picture.height(),
            });
        }
        Ok(Some(CoverageMask::from_gray(&mask)))
    }

    fn pixels<P>(
        &self,
        handle: &Handle<Image>,
        input: &'static str,
        convert: impl FnOnce(image::DynamicImage) -> P,
    ) -> Result<Option<P>, PictureCharacterError> {
        let Some(image) = self.get(&self.images, handle, input)? else {
            return Ok(None);
        };
        let dynamic =
            image
                .clone()
                .try_into_dynamic()
                .map_err(|e| PictureCharacterError::Pixels {
                    input,
                    reason: e.to_string(),
                })?;
        Ok(Some(convert(dynamic)))
    }

    /// Whether every input of `spec` has loaded (an error where one failed to).
    fn loaded(&self, spec: &PictureCharacter) -> Result<bool, PictureCharacterError> {
        let mask = match &spec.mask {
            MaskSource::Image(mask) => Some(mask),
            MaskSource::Alpha | MaskSource::Automatic => None,
        };
        let images = [(&spec.picture, "picture")]
            .into_iter()
            .chain(mask.map(|m| (m, "mask")))
            .chain(spec.props.iter().map(|p| (&p.mask, "prop mask")));
        let templates = [(&spec.template, "template")]
            .into_iter()
            .chain(spec.props.iter().map(|p| (&p.template, "prop template")));
        let mut loaded = true;
        for (handle, input) in images {
            loaded &= self.get(&self.images, handle, input)?.is_some();
        }
        for (handle, input) in templates {
            loaded &= self.get(&self.templates, handle, input)?.is_some();
        }
        for handle in &spec.motions {
            loaded &= self.get(&self.motions, handle, "motion")?.is_some();
        }
        loaded &= match &spec.correspondences {
            CorrespondenceSource::File(file) => self
                .get(&self.correspondences, file, "correspondence file")?
                .is_some(),
            CorrespondenceSource::Joints(joints) => {
                self.get(&self.joints, joints, "joints file")?.is_some()
            }
            CorrespondenceSource::Pairs(_) | CorrespondenceSource::Automatic => true,
        };
        Ok(loaded)
    }

    /// The job for `spec` once every input has loaded; `None` while any is loading. The
    /// pictures are read out of their images only then, once.
    fn job(&self, spec: &PictureCharacter) -> Result<Option<FitJob>, PictureCharacterError> {
        if !self.loaded(spec)? {
            return Ok(None);
        }
        let Some(picture) = self.picture(&spec.picture)? else {
            return Ok(None);
        };
        let mask = match &spec.mask {
            MaskSource::Alpha => CoverageMask::from_alpha(&picture),
            MaskSource::Automatic => estimate_mask(&picture),
            MaskSource::Image(handle) => match self.mask(handle, "mask", &picture)? {
                Some(mask) => mask,
                None => return Ok(None),
            },
        };
        let Some(template) = self.get(&self.templates, &spec.template, "template")? else {
            return Ok(None);
        };
        let (correspondences, joints) = match &spec.correspondences {
            CorrespondenceSource::Pairs(pairs) => (pairs.clone(), None),
            CorrespondenceSource::File(handle) => {
                match self.get(&self.correspondences, handle, "correspondence file")? {
                    Some(set) => (set.0.clone(), None),
                    None => return Ok(None),
                }
            }
            CorrespondenceSource::Joints(handle) => {
                match self.get(&self.joints, handle, "joints file")? {
                    Some(joints) => (Vec::new(), Some(joints.0.clone())),
                    None => return Ok(None),
                }
            }
            CorrespondenceSource::Automatic => {
                return Err(PictureCharacterError::AutomaticCorrespondences);
            }
        };
        let mut motions = Vec::with_capacity(spec.motions.len());
        for (i, handle) in spec.motions.iter().enumerate() {
            let Some(motion) = self.get(&self.motions, handle, "motion")? else {
                return Ok(None);
            };
            let name = handle
                .path()
                .and_then(|p| p.path().file_stem())
                .map_or_else(|| format!("motion {i}"), |s| s.to_string_lossy().into());
            motions.push((name, motion.clone()));
        }
        let mut props = Vec::with_capacity(spec.props.len());
        for prop in &spec.props {
            let Some(mask) = self.mask(&prop.mask, "prop mask", &picture)? else {
                return Ok(None);
            };
            let Some(template) = self.get(&self.templates, &prop.template, "prop template")? else {
                return Ok(None);
            };
            props.push((mask, template.0.clone()));
        }
        Ok(Some(FitJob {
            picture,
            mask,
            template: template.0.clone(),
            correspondences,
            joints,
            motions,
            props,
            backdrop: spec.backdrop,
            root_motion: spec.root_motion,
        }))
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
            Ok(None) => {}
            Ok(Some(job)) => {
                let task = AsyncComputeTaskPool::get().spawn(async move { job::run(job) });
                commands.entity(entity).insert(FitTask(task));
                *status = FitStatus::Fitting;
            }
            Err(error) => fail(entity, error, &mut status, &mut failures),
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
