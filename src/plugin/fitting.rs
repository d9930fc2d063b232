//! The fit's life on an entity: a [`PictureCharacter`] waits for its inputs to load, is
//! fitted on the `AsyncComputeTaskPool` (the frame never waits for it), and its result is
//! turned into assets and entities in the frame it arrives. A change to the component during a
//! fit drops that fit's task (latest wins), so only the newest inputs ever reach the scene.
//!
//! The finished job is kept on the entity ([`CharacterFit`]): when the correspondences alone
//! change (a new correspondence file named, or the file edited), its fit session re-solves
//! for them in the frame of the change and the character's assets and joints are updated
//! where they are (`refit_in_place`); a copy of the session then fits the skin afresh for
//! them in the background (`SettleTask`: as a first fit of those correspondences would), and
//! takes the session's place when it lands. An editor asks for the re-solve or the fit
//! afresh itself, in the frame. A new pose (by hand, or new joints: given, moved, or found
//! afresh in the outline) or new parts drawn in front start a new session on the same
//! template and outline in the background (`RefitTask`), the fit before staying in place
//! until it lands; any other change fits it afresh.

use super::FitSettings;
use super::assets::{AnnotatedJoints, CharacterTemplate, CorrespondenceSet};
use super::components::{
    CharacterCorrespondences, CharacterFitFailed, CharacterFitted, FitProgress, FitStatus,
    FittedPictureCharacter, PictureCharacter, PictureCompanion,
};
use super::error::PictureCharacterError;
use super::job::{self, CharacterParts, FitJob, FitOutcome, character_parts};
use super::spawn::{SceneAssets, add_assets, replace_character, spawn_fit};
use crate::core::{
    Correspondence, CorrespondenceSource, FitOptions, FitRequest, FitSession, OffOutline,
    PartSource, PosedTo, Refit,
    annotation::BodyPoints,
    job::{self as core_job, CompanionJob, FinishedJob, JobError},
    stick_figure::StickFigure,
};
use crate::motion::bvh::Motion;
use bevy::{
    asset::{LoadState, UntypedAssetId},
    ecs::system::SystemParam,
    prelude::*,
    tasks::{AsyncComputeTaskPool, Task, futures::check_ready},
};
use std::collections::HashSet;
use std::sync::Arc;

/// Work in the background, and its result once it has landed.
///
/// A result is delivered a frame after it lands. Bevy tells asset changes a frame late (it
/// sends `AssetEvent`s in `PostUpdate`, after these systems), so a result whose inputs
/// changed just before it landed is held until the change is seen, and then dropped with
/// its task (the character is fitted again) rather than delivered and then refitted: each
/// fit ends in one message.
pub(crate) struct Landing<T> {
    task: Task<Result<T, PictureCharacterError>>,
    landed: Option<Result<T, PictureCharacterError>>,
}

impl<T> Landing<T> {
    fn new(task: Task<Result<T, PictureCharacterError>>) -> Self {
        Landing { task, landed: None }
    }

    /// The result, once it has waited a frame since it landed.
    fn delivered(&mut self) -> Option<Result<T, PictureCharacterError>> {
        let delivered = self.landed.take();
        if delivered.is_none() {
            self.landed = check_ready(&mut self.task);
        }
        delivered
    }
}

/// A fit running in the background.
#[derive(Component)]
pub(crate) struct FitTask(Landing<FitOutcome>);

/// A fitted character's new session, for a new pose or new parts, being fitted in the
/// background: the fit before it stays in place until it lands.
#[derive(Component)]
pub(crate) struct RefitTask {
    task: Landing<Reposed>,
    /// The character as it was when the task started: what the new session fits.
    inputs: PictureCharacter,
}

/// A copy of a character's session fitting the skin afresh in the background for the
/// correspondences the character was just re-solved for: it takes the session's place when
/// it lands, unless the character has been settled since, and settles the newest
/// correspondences instead where they changed while it ran.
#[derive(Component)]
pub(crate) struct SettleTask {
    task: Landing<FitSession>,
    /// What it settles.
    pairs: Vec<Correspondence>,
}

impl SettleTask {
    /// Fits the skin of a copy of `job`'s session afresh for `pairs`, in the background.
    fn start(job: &FinishedJob, pairs: Vec<Correspondence>) -> SettleTask {
        let mut session = job.session.clone();
        let settling = pairs.clone();
        let task = AsyncComputeTaskPool::get().spawn(async move {
            session
                .set_correspondences(&settling, Refit::Settle)
                .map_err(|e| PictureCharacterError::from(JobError::from(e)))?;
            Ok(session)
        });
        SettleTask {
            task: Landing::new(task),
            pairs,
        }
    }
}

/// A new session fitted in the background, the request it fitted, and the joints it found in
/// the outline where it was posed to those.
type Reposed = (FitSession, FitRequest, Option<StickFigure>);

/// What a refit in place did.
enum Refitted {
    /// Nothing: the character is fitted so already.
    Nothing,
    /// The character's new assets.
    Assets(Box<CharacterParts>),
    /// The character's new assets, re-solved for new correspondences: its skin is to be
    /// fitted afresh for them in the background ([`CharacterFit::settle_owed`]).
    Resolved(Box<CharacterParts>),
    /// A new session started in the background.
    Started(Box<RefitTask>),
}

/// The assets both a fit and a refit in place read: the asset server (which tells a loading
/// asset from a failed one), the correspondence files and the motions.
#[derive(SystemParam)]
pub(crate) struct LoadedInputs<'w> {
    server: Res<'w, AssetServer>,
    correspondences: Res<'w, Assets<CorrespondenceSet>>,
    joints: Res<'w, Assets<AnnotatedJoints>>,
    motions: Res<'w, Assets<Motion>>,
}

/// The assets a fit reads.
#[derive(SystemParam)]
pub(crate) struct FitInputs<'w> {
    loaded: LoadedInputs<'w>,
    images: Res<'w, Assets<Image>>,
    templates: Res<'w, Assets<CharacterTemplate>>,
    settings: Res<'w, FitSettings>,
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

impl LoadedInputs<'_> {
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

    /// `source`'s pairs and joints, once loaded.
    fn correspondences(
        &self,
        source: &CharacterCorrespondences,
    ) -> Result<CorrespondenceSource<Vec<Correspondence>, BodyPoints>, NotYet> {
        source.try_map(
            |file| {
                let file = self.ready(&self.correspondences, file, "correspondence file")?;
                Ok::<_, NotYet>(file.0.clone())
            },
            |joints| Ok(self.ready(&self.joints, joints, "joints file")?.0.clone()),
        )
    }

    /// Each of `motions`, named by its file, copied out of its asset once loaded.
    fn owned_motions(&self, motions: &[Handle<Motion>]) -> Result<Vec<(String, Motion)>, NotYet> {
        Ok(self
            .motions(motions)?
            .into_iter()
            .map(|(name, motion)| (name, motion.clone()))
            .collect())
    }

    /// Each of `motions`, named by its file, once loaded.
    fn motions(&self, motions: &[Handle<Motion>]) -> Result<Vec<(String, &Motion)>, NotYet> {
        motions
            .iter()
            .enumerate()
            .map(|(i, handle)| {
                let motion = self.ready(&self.motions, handle, "motion")?;
                let name = handle
                    .path()
                    .and_then(|p| p.path().file_stem())
                    .map_or_else(|| format!("motion {i}"), |s| s.to_string_lossy().into());
                Ok((name, motion))
            })
            .collect()
    }

    /// Each of `spec`'s parts drawn in front, its mask image copied out of `images`, once
    /// loaded.
    fn parts(
        &self,
        images: &Assets<Image>,
        spec: &PictureCharacter,
    ) -> Result<Vec<PartSource<Image>>, NotYet> {
        spec.parts
            .iter()
            .map(|part| part.try_map(|mask| Ok(self.ready(images, mask, "part mask")?.clone())))
            .collect()
    }

    /// Refits `fit` (as far as `mark` says) to `spec`'s correspondences once loaded, with
    /// `spec`'s strokes painted on its texture, and gives the character's new assets: none
    /// where it is so already. A new pose (turns by hand, or joints other than those it was
    /// posed to) or new parts (their masks among `images`) start a new session in the
    /// background instead.
    fn refit(
        &self,
        images: &Assets<Image>,
        spec: &PictureCharacter,
        mark: RefitInPlace,
        fit: &mut CharacterFit,
    ) -> Result<Refitted, NotYet> {
        let correspondences = match spec.correspondences.pairs() {
            Some(file) => {
                &self
                    .ready(&self.correspondences, file, "correspondence file")?
                    .0
            }
            None => &Vec::new(),
        };
        let posed_to = spec.correspondences.posed_to();
        let reposed = posed_to != fit.inputs.correspondences.posed_to();
        if reposed || spec.pose != fit.inputs.pose || spec.parts != fit.inputs.parts {
            let parts = self.parts(images, spec)?;
            let size = fit.job.picture.dimensions();
            let mut request = fit.job.refit_request(&spec.pose, correspondences);
            let find_joints = reposed && posed_to == PosedTo::JointsFound;
            if reposed {
                request.joints = match posed_to {
                    PosedTo::Joints(file) => {
                        Some(self.ready(&self.joints, file, "joints file")?.0.clone())
                    }
                    PosedTo::Rest | PosedTo::JointsFound => None,
                };
            }
            let task = AsyncComputeTaskPool::get().spawn(async move {
                request.parts = core_job::occluding_parts(&job::grey_parts(parts)?, size)?;
                let found = find_joints
                    .then(|| StickFigure::for_template(&request.mask, &request.template))
                    .transpose()
                    .map_err(JobError::from)?;
                if let Some(found) = &found {
                    request.joints = Some(found.body_points());
                }
                let session = FitSession::start(&request).map_err(JobError::from)?;
                Ok((session, request, found))
            });
            return Ok(Refitted::Started(Box::new(RefitTask {
                task: Landing::new(task),
                inputs: spec.clone(),
            })));
        }
        let repainted = spec.paint != *fit.job.texture_crop.paint();
        if repainted {
            fit.job.repaint(&spec.paint);
        }
        // A change the editor did not ask for is re-solved in the frame; its skin is fitted
        // afresh in the background.
        let how = match mark {
            RefitInPlace::Changed => Refit::Resolve,
            RefitInPlace::Asked(how) => how,
        };
        // Without pairs of its own the fit keeps those its joints gave it.
        let fitted_so = spec.correspondences.pairs().is_none()
            || fit.fitted_to.as_ref().is_some_and(|(fitted, last)| {
                fitted == correspondences
                    && (*last == Refit::Settle || mark != RefitInPlace::Asked(Refit::Settle))
            });
        if fitted_so {
            return match repainted {
                true => Ok(Refitted::Assets(Box::new(character_parts(
                    &fit.job,
                    spec.root(),
                )?))),
                false => Ok(Refitted::Nothing),
            };
        }
        let motions = self.motions(&spec.motions)?;
        fit.job
            .refit(correspondences, how, by_name(&motions))
            .map_err(PictureCharacterError::from)?;
        fit.fitted_to = Some((correspondences.clone(), how));
        // The editor settles its own edits, in the frame.
        fit.settle_owed = (mark == RefitInPlace::Changed).then(|| correspondences.clone());
        let parts = Box::new(character_parts(&fit.job, spec.root())?);
        Ok(match mark {
            RefitInPlace::Changed => Refitted::Resolved(parts),
            RefitInPlace::Asked(_) => Refitted::Assets(parts),
        })
    }

    /// Takes the session a [`SettleTask`] settled for `fit`'s owed correspondences into
    /// `fit`, and gives the character's new assets.
    fn take_settled(
        &self,
        spec: &PictureCharacter,
        session: FitSession,
        fit: &mut CharacterFit,
    ) -> Result<CharacterParts, NotYet> {
        let motions = self.motions(&spec.motions)?;
        fit.job
            .take_session(session, by_name(&motions))
            .map_err(PictureCharacterError::from)?;
        fit.fitted_to = fit.settle_owed.take().map(|pairs| (pairs, Refit::Settle));
        Ok(character_parts(&fit.job, spec.root())?)
    }

    /// Takes the new session a [`RefitTask`] fitted for `spec` into `fit`, fitted to the
    /// pairs it carried to the new outline, and gives the character's new assets.
    fn adopt(
        &self,
        spec: &PictureCharacter,
        (session, request, found): Reposed,
        fit: &mut CharacterFit,
    ) -> Result<CharacterParts, NotYet> {
        let motions = self.motions(&spec.motions)?;
        let carried = session.first_correspondences().to_vec();
        fit.job
            .adopt(session, request, found, by_name(&motions))
            .map_err(PictureCharacterError::from)?;
        fit.fitted_to = Some((carried, Refit::Settle));
        fit.settle_owed = None;
        Ok(character_parts(&fit.job, spec.root())?)
    }
}

/// Motions as a job retargets them: each by its name.
fn by_name<'a>(motions: &'a [(String, &'a Motion)]) -> impl Iterator<Item = (&'a str, &'a Motion)> {
    motions
        .iter()
        .map(|(name, motion)| (name.as_str(), *motion))
}

impl FitInputs<'_> {
    /// The job for `spec` once every input has loaded. Only cheap copies are made here; the
    /// pictures are read out of their images in the job, off the frame.
    fn job(&self, spec: &PictureCharacter) -> Result<FitJob, NotYet> {
        let picture = self
            .loaded
            .ready(&self.images, &spec.picture, "picture")?
            .clone();
        let mask = spec.mask.try_map(|handle| {
            Ok::<_, NotYet>(self.loaded.ready(&self.images, handle, "mask")?.clone())
        })?;
        let template = self
            .loaded
            .ready(&self.templates, &spec.template, "template")?;
        let correspondences = self.loaded.correspondences(&spec.correspondences)?;
        let motions = self.loaded.owned_motions(&spec.motions)?;
        let parts = self.loaded.parts(&self.images, spec)?;
        let mut props = Vec::with_capacity(spec.props.len());
        for prop in &spec.props {
            let mask = self
                .loaded
                .ready(&self.images, &prop.mask, "prop mask")?
                .clone();
            let template = self
                .loaded
                .ready(&self.templates, &prop.template, "prop template")?;
            props.push((mask, template.0.clone()));
        }
        let companions = spec
            .companions
            .iter()
            .map(|companion| {
                Ok(CompanionJob {
                    mask: (self.loaded)
                        .ready(&self.images, &companion.mask, "companion mask")?
                        .clone(),
                    template: (self.loaded)
                        .ready(&self.templates, &companion.template, "companion template")?
                        .0
                        .clone(),
                    correspondences: self.loaded.correspondences(&companion.correspondences)?,
                    motions: self.loaded.owned_motions(&companion.motions)?,
                })
            })
            .collect::<Result<_, NotYet>>()?;
        Ok(FitJob {
            picture,
            mask,
            template: template.0.clone(),
            correspondences,
            pose: spec.pose.clone(),
            parts,
            paint: spec.paint.clone(),
            options: FitOptions {
                // Pairs placed on another pose (a turn asked while a fit ran) are carried onto
                // this one's outline, as a refit in place carries them.
                off_outline: match spec.pose.is_empty() {
                    true => self.settings.options.off_outline,
                    false => OffOutline::Carry,
                },
                ..self.settings.options
            },
            motions,
            companions,
            props,
            backdrop: spec.backdrop,
            root: spec.root(),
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

/// The assets `events` say were modified (a file edited while Bevy watches the folder).
pub(crate) fn modified<A: Asset>(
    events: &mut MessageReader<AssetEvent<A>>,
) -> impl Iterator<Item = AssetId<A>> {
    events.read().filter_map(|event| match event {
        AssetEvent::Modified { id } => Some(*id),
        _ => None,
    })
}

/// A fitted character's job, kept for refits in place, and the inputs it was fitted from.
#[derive(Component)]
pub(crate) struct CharacterFit {
    job: FinishedJob,
    inputs: PictureCharacter,
    /// The correspondences of its last refit in place, and how far it went: a refit to the
    /// same set (the file saved unchanged, or an edit the editor has refitted already) does
    /// nothing, unless it settles a set only re-solved.
    fitted_to: Option<(Vec<Correspondence>, Refit)>,
    /// The correspondences a change re-solved it for, whose skin is still to be fitted
    /// afresh in the background ([`SettleTask`]); none once settled, or once an editor's
    /// refit took over.
    settle_owed: Option<Vec<Correspondence>>,
}

impl CharacterFit {
    /// The finished job, as its last refit left it.
    pub(crate) fn job(&self) -> &FinishedJob {
        &self.job
    }

    /// The character as it was fitted.
    pub(crate) fn inputs(&self) -> &PictureCharacter {
        &self.inputs
    }
}

/// Marks a fitted character whose correspondences alone changed: it is refitted in place,
/// in the frame the mark is applied.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub(crate) enum RefitInPlace {
    /// Its correspondence file (or the source naming it) changed: the skin is re-solved for
    /// the set (and then fitted afresh for it in the background), unless the character is
    /// fitted to that set already.
    Changed,
    /// As an editor asks, as it changes the correspondences (rather than wait for the
    /// asset's change to be announced a frame later): a drag's step re-solves; a settle fits
    /// the skin afresh, even for the set the step re-solved for.
    Asked(Refit),
}

/// When one of a character's inputs changed: marks it for a refit in place where only its
/// correspondence file did (and it has a settled fit to re-solve), and changed (so that it
/// is fitted again) otherwise.
pub(crate) fn refit_changed_inputs(
    mut commands: Commands,
    mut changes: InputChanges,
    mut characters: Query<(
        Entity,
        &mut PictureCharacter,
        &FitStatus,
        Option<&CharacterFit>,
    )>,
) {
    let correspondences: HashSet<UntypedAssetId> = modified(&mut changes.correspondences)
        .map(AssetId::untyped)
        .collect();
    let others: HashSet<UntypedAssetId> = (modified(&mut changes.images).map(AssetId::untyped))
        .chain(modified(&mut changes.templates).map(AssetId::untyped))
        .chain(modified(&mut changes.joints).map(AssetId::untyped))
        .chain(modified(&mut changes.motions).map(AssetId::untyped))
        .collect();
    if correspondences.is_empty() && others.is_empty() {
        return;
    }
    for (entity, mut spec, status, fit) in &mut characters {
        // A companion is fitted only with the whole picture: its correspondences changed
        // fit it all afresh, as its other inputs do.
        let companions_changed = (spec.companions.iter())
            .flat_map(PictureCompanion::inputs)
            .any(|id| correspondences.contains(&id));
        if companions_changed || spec.inputs().any(|id| others.contains(&id)) {
            // The kept fit is of the old picture or template: fitted afresh.
            commands.entity(entity).remove::<CharacterFit>();
            spec.set_changed();
        } else if spec.inputs().any(|id| correspondences.contains(&id)) {
            // A fit in flight read the file before it changed: that one starts again.
            if status.refits_in_place()
                && fit.is_some_and(|fit| spec.refits_in_place_from(&fit.inputs))
            {
                commands.entity(entity).insert_if_new(RefitInPlace::Changed);
            } else {
                spec.set_changed();
            }
        }
    }
}

/// Marks a changed character queued (dropping a fit of its older inputs), or for a refit in
/// place where only its correspondences changed, and starts the fit of each queued character
/// whose inputs have all loaded.
pub(crate) fn start_fits(
    mut commands: Commands,
    mut characters: Query<(
        Entity,
        Ref<PictureCharacter>,
        &mut FitStatus,
        Option<&CharacterFit>,
    )>,
    inputs: FitInputs,
    mut failures: MessageWriter<CharacterFitFailed>,
) {
    for (entity, spec, mut status, fit) in &mut characters {
        if spec.is_changed() {
            if status.refits_in_place()
                && fit.is_some_and(|fit| spec.refits_in_place_from(&fit.inputs))
            {
                commands.entity(entity).insert_if_new(RefitInPlace::Changed);
                continue;
            }
            commands
                .entity(entity)
                .remove::<(FitTask, FitProgress, RefitInPlace, RefitTask, SettleTask)>();
            *status = FitStatus::Queued;
        }
        if !matches!(*status, FitStatus::Queued) {
            continue;
        }
        match inputs.job(&spec) {
            Ok(job) => {
                let progress = FitProgress::default();
                let told = progress.clone();
                let task = AsyncComputeTaskPool::get().spawn(async move { job::run(job, &told) });
                commands
                    .entity(entity)
                    .insert((FitTask(Landing::new(task)), progress));
                *status = FitStatus::Fitting;
            }
            Err(NotYet::Loading) => {}
            Err(NotYet::Failed(error)) => {
                fail(entity, error, &mut commands, &mut status, &mut failures)
            }
        }
    }
}

/// Turns each finished fit into the character's assets and entities, replacing those of the
/// fit before it, a frame after it finished ([`Landing`]).
pub(crate) fn finish_fits(
    mut commands: Commands,
    mut fits: Query<(
        Entity,
        &mut FitTask,
        &mut FitStatus,
        &PictureCharacter,
        Option<&FittedPictureCharacter>,
    )>,
    mut assets: SceneAssets,
    mut fitted: MessageWriter<CharacterFitted>,
    mut failures: MessageWriter<CharacterFitFailed>,
) {
    for (entity, mut task, mut status, spec, previous) in &mut fits {
        let Some(result) = task.0.delivered() else {
            continue;
        };
        commands.entity(entity).remove::<(FitTask, FitProgress)>();
        match result {
            Ok(outcome) => {
                for part in previous.iter().flat_map(|p| p.parts()) {
                    commands.entity(part).despawn();
                }
                let (fit_assets, job) = add_assets(outcome, &mut assets);
                let parts = spawn_fit(&mut commands, entity, fit_assets, &job);
                let inputs = spec.clone();
                commands.entity(entity).insert((
                    parts,
                    CharacterFit {
                        job,
                        inputs,
                        fitted_to: None,
                        settle_owed: None,
                    },
                ));
                succeed(entity, &mut commands, &mut status, &mut fitted);
            }
            Err(error) => fail(entity, error, &mut commands, &mut status, &mut failures),
        }
    }
}

/// What a refit in place changes: the character's assets and joints, and the messages that
/// tell of it.
#[derive(SystemParam)]
pub(crate) struct InPlace<'w, 's> {
    assets: SceneAssets<'w>,
    joints: Query<'w, 's, &'static mut Transform>,
    fitted: MessageWriter<'w, CharacterFitted>,
    failures: MessageWriter<'w, CharacterFitFailed>,
}

impl InPlace<'_, '_> {
    /// Puts `parts` (of `job`) in place of `character`'s own, where they are.
    fn replace(
        &mut self,
        character: &mut FittedPictureCharacter,
        parts: CharacterParts,
        job: &FinishedJob,
    ) {
        replace_character(character, parts, job, &mut self.assets, &mut self.joints);
    }

    fn succeed(&mut self, entity: Entity, commands: &mut Commands, status: &mut FitStatus) {
        succeed(entity, commands, status, &mut self.fitted);
    }

    fn fail(
        &mut self,
        entity: Entity,
        error: PictureCharacterError,
        commands: &mut Commands,
        status: &mut FitStatus,
    ) {
        fail(entity, error, commands, status, &mut self.failures);
    }
}

/// A character marked for a refit in place: what the refit reads and changes.
type MarkedForRefit = (
    Entity,
    &'static PictureCharacter,
    &'static mut CharacterFit,
    &'static mut FittedPictureCharacter,
    &'static mut FitStatus,
    &'static RefitInPlace,
    Has<SettleTask>,
);

/// Refits in place each character whose correspondences alone changed: its fit session
/// re-solves for them (nothing is factored again; a copy of it then fits the skin afresh in
/// the background, [`SettleTask`]), or does what an editor asks, and its mesh, texture,
/// clips and joints are updated where they are, so a playing motion goes on through the
/// refit. A new pose or new parts start a new session in the background ([`RefitTask`]);
/// any change made while one runs waits for it to land, so that a pose dragged through many
/// turns is fitted at each turn the fits can keep up with, and the last.
pub(crate) fn refit_in_place(
    mut commands: Commands,
    mut characters: Query<
        MarkedForRefit,
        // A running task cannot be stopped part way (its fit runs to the end on its
        // thread): a newer change waits for it to land rather than pile up beside it.
        Without<RefitTask>,
    >,
    inputs: LoadedInputs,
    mut in_place: InPlace,
) {
    for (entity, spec, mut fit, mut character, mut status, refit, settling) in &mut characters {
        if !spec.refits_in_place_from(&fit.inputs) {
            commands.entity(entity).remove::<RefitInPlace>();
            continue;
        }
        let result = inputs.refit(in_place.assets.images(), spec, *refit, &mut fit);
        if matches!(result, Err(NotYet::Loading)) {
            continue;
        }
        commands.entity(entity).remove::<RefitInPlace>();
        match result {
            Ok(Refitted::Nothing) => fit.inputs = spec.clone(),
            Ok(Refitted::Assets(parts)) => {
                in_place.replace(&mut character, *parts, &fit.job);
                fit.inputs = spec.clone();
                // New paint on a character still settling: the settle's landing ends it.
                if fit.settle_owed.is_none() {
                    in_place.succeed(entity, &mut commands, &mut status);
                }
            }
            Ok(Refitted::Resolved(parts)) => {
                in_place.replace(&mut character, *parts, &fit.job);
                fit.inputs = spec.clone();
                // One settle at a time (a running one cannot be stopped): one in flight
                // settles the newest pairs after its own when it lands.
                if !settling {
                    start_owed_settle(&mut commands, entity, &fit);
                }
                *status = FitStatus::Settling;
            }
            Ok(Refitted::Started(task)) => {
                commands.entity(entity).insert(*task).remove::<SettleTask>();
                *status = FitStatus::Refitting;
            }
            Err(NotYet::Loading) => {}
            Err(NotYet::Failed(error)) => in_place.fail(entity, error, &mut commands, &mut status),
        }
    }
}

/// A fitted character with a task in the background: what its landing reads and changes.
type Landed<Task> = (
    Entity,
    &'static mut Task,
    &'static mut CharacterFit,
    &'static mut FittedPictureCharacter,
    &'static mut FitStatus,
);

/// Takes each new session fitted in the background for a new pose or new parts in place of
/// the character's own, a frame after it finished ([`Landing`]), and updates its assets and
/// joints where they are.
pub(crate) fn finish_refits(
    mut commands: Commands,
    mut characters: Query<Landed<RefitTask>>,
    inputs: LoadedInputs,
    mut in_place: InPlace,
) {
    for (entity, mut task, mut fit, mut character, mut status) in &mut characters {
        let Some(result) = task.task.delivered() else {
            continue;
        };
        commands.entity(entity).remove::<RefitTask>();
        let spec = &task.inputs;
        match result
            .map_err(NotYet::Failed)
            .and_then(|new| inputs.adopt(spec, new, &mut fit))
        {
            Ok(parts) => {
                in_place.replace(&mut character, parts, &fit.job);
                fit.inputs = spec.clone();
                in_place.succeed(entity, &mut commands, &mut status);
            }
            // A motion it read was taken away and is loading again: it starts again.
            Err(NotYet::Loading) => {
                commands.entity(entity).insert(RefitInPlace::Changed);
            }
            Err(NotYet::Failed(error)) => {
                in_place.fail(entity, error, &mut commands, &mut status);
                // The session stays, re-solved for pairs still to be settled.
                start_owed_settle(&mut commands, entity, &fit);
            }
        }
    }
}

/// Takes each session settled in the background ([`SettleTask`]) in place of the
/// character's own, a frame after it finished ([`Landing`]), where the character still owes
/// the settle of what it settled; where it was re-solved for newer correspondences since
/// (in this frame too: this runs after [`refit_in_place`]), those are settled next; where
/// nothing is owed (an editor settled it, or took over), it is dropped.
pub(crate) fn finish_settles(
    mut commands: Commands,
    mut characters: Query<(Landed<SettleTask>, &PictureCharacter)>,
    inputs: LoadedInputs,
    mut in_place: InPlace,
) {
    for ((entity, mut task, mut fit, mut character, mut status), spec) in &mut characters {
        let Some(result) = task.task.delivered() else {
            continue;
        };
        commands.entity(entity).remove::<SettleTask>();
        match &fit.settle_owed {
            // Settled since, or taken over by an editor: nothing is owed.
            None => continue,
            Some(owed) if *owed != task.pairs => {
                start_owed_settle(&mut commands, entity, &fit);
                continue;
            }
            Some(_) => {}
        }
        let settled = result
            .map_err(NotYet::Failed)
            .and_then(|session| inputs.take_settled(spec, session, &mut fit));
        match settled {
            Ok(parts) => {
                in_place.replace(&mut character, parts, &fit.job);
                // A change that failed since keeps its failure.
                if matches!(*status, FitStatus::Settling) {
                    in_place.succeed(entity, &mut commands, &mut status);
                }
            }
            // A motion it read was taken away and is loading again: it settles again.
            Err(NotYet::Loading) => start_owed_settle(&mut commands, entity, &fit),
            Err(NotYet::Failed(error)) => in_place.fail(entity, error, &mut commands, &mut status),
        }
    }
}

/// Starts the settle `fit` owes, if it owes one.
fn start_owed_settle(commands: &mut Commands, entity: Entity, fit: &CharacterFit) {
    if let Some(pairs) = &fit.settle_owed {
        commands
            .entity(entity)
            .insert(SettleTask::start(&fit.job, pairs.clone()));
    }
}

fn succeed(
    entity: Entity,
    commands: &mut Commands,
    status: &mut FitStatus,
    fitted: &mut MessageWriter<CharacterFitted>,
) {
    *status = FitStatus::Fitted;
    fitted.write(CharacterFitted { entity });
    commands.trigger(CharacterFitted { entity });
}

/// Marks `entity`'s fit failed with `error`, sends it and triggers it on the entity.
pub(crate) fn fail(
    entity: Entity,
    error: PictureCharacterError,
    commands: &mut Commands,
    status: &mut FitStatus,
    failures: &mut MessageWriter<CharacterFitFailed>,
) {
    warn!("picture character {entity}: {error}");
    let failed = CharacterFitFailed {
        entity,
        error: Arc::new(error),
    };
    *status = FitStatus::Failed(failed.error.clone());
    failures.write(failed.clone());
    commands.trigger(failed);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::CorrespondenceSource;
    use crate::core::template::{TemplateOptions, load_template};
    use crate::defaults::paths;
    use crate::draw::{CharacterMaterial, PictureSurfaceMaterial};
    use bevy::mesh::skinning::SkinnedMeshInverseBindposes;

    /// The messages sent for each character, in order: `None` for fitted, the error for
    /// failed.
    #[derive(Resource, Default)]
    struct Told(Vec<(Entity, Option<String>)>);

    fn tell(
        mut told: ResMut<Told>,
        mut fitted: MessageReader<CharacterFitted>,
        mut failed: MessageReader<CharacterFitFailed>,
    ) {
        told.0.extend(fitted.read().map(|m| (m.entity, None)));
        told.0
            .extend(failed.read().map(|m| (m.entity, Some(m.error.to_string()))));
    }

    /// The plugin's systems over the assets they read and write, without a renderer.
    fn app() -> App {
        let mut app = App::new();
        app.add_plugins((MinimalPlugins, AssetPlugin::default()))
            .init_asset::<Image>()
            .init_asset::<Mesh>()
            .init_asset::<CharacterMaterial>()
            .init_asset::<PictureSurfaceMaterial>()
            .init_asset::<SkinnedMeshInverseBindposes>()
            .init_asset::<AnimationClip>()
            .init_asset::<CharacterTemplate>()
            .init_asset::<CorrespondenceSet>()
            .init_asset::<AnnotatedJoints>()
            .init_asset::<Motion>()
            .add_plugins(super::super::PictureCharacterPlugin::default())
            .init_resource::<Told>()
            .add_systems(PostUpdate, tell);
        app
    }

    /// The race of issue 24: a fit that has finished in the background when one of its
    /// inputs changes, before the frame that would deliver it. Bevy tells the change in that
    /// frame's `PostUpdate`, after the fitting systems; the fit must not be delivered from
    /// the old input and then fitted again, but dropped, and the character told once.
    #[test]
    fn a_fit_finished_as_its_template_changes_is_dropped_and_the_character_told_once() {
        let mut app = app();
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let template = load_template(&root.join(paths::MANNEQUIN), &TemplateOptions::default())
            .expect("the mannequin");
        let world = app.world_mut();
        // A picture with nothing drawn on it: a fit of it fails at once, on the coverage.
        let picture = world.resource_mut::<Assets<Image>>().add(Image::default());
        let template = world
            .resource_mut::<Assets<CharacterTemplate>>()
            .add(CharacterTemplate(template));
        let spec =
            PictureCharacter::new(picture, template.clone(), CorrespondenceSource::Automatic);
        let entity = world.spawn(spec).id();
        app.update();
        // Its fit, made one that has finished with an answer of the old template's.
        let landed = AsyncComputeTaskPool::get()
            .spawn(async { Err(PictureCharacterError::Removed { input: "stale" }) });
        while !landed.is_finished() {
            std::thread::yield_now();
        }
        let world = app.world_mut();
        assert!(matches!(
            world.get::<FitStatus>(entity),
            Some(FitStatus::Fitting)
        ));
        world
            .entity_mut(entity)
            .insert(FitTask(Landing::new(landed)));
        // The template changed as it would be by its file saved again.
        let mut templates = world.resource_mut::<Assets<CharacterTemplate>>();
        let same = templates.get(&template).unwrap().clone();
        templates.insert(&template, same).unwrap();
        // Until it has failed, and a few frames on for any later word.
        let mut frames_after = 0;
        for _ in 0..2000 {
            if frames_after == 5 {
                break;
            }
            app.update();
            if matches!(
                app.world().get::<FitStatus>(entity),
                Some(FitStatus::Failed(_))
            ) {
                frames_after += 1;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let told = &app.world().resource::<Told>().0;
        assert_eq!(told.len(), 1, "told {told:?}");
        let (whom, error) = &told[0];
        assert_eq!(*whom, entity);
        let error = error.as_deref().expect("a picture of nothing fails");
        assert!(
            !error.contains("stale"),
            "the stale fit was delivered: {error}"
        );
    }
}
