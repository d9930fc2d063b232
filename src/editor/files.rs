//! The editor's files. The character is saved to a project (`*.picchar.ron`, written whole
//! or not at all), its correspondences listed in it; unsaved work is written beside the
//! project every few seconds ([`autosave_path`]) and offered back when the project is next
//! opened, so a crash loses at most that interval. Projects and pictures open in place of
//! the character (the old one stays until the new one is fitted, and stays for good if it
//! fails); a BVH dropped on the window is added to its motions; the `.glb` is exported
//! through the library's writer. Every path the editor is given is in the asset folder,
//! relative to it.

use super::edit::{CharacterEditor, EditorAction};
use crate::core::atomic_file::{Existing, write_atomically};
use crate::core::{Correspondence, CorrespondenceSource};
use crate::export::model::character_glb;
use crate::motion::bvh::{Motion, MotionOptions};
use crate::plugin::{
    AnnotatedJoints, CharacterFit, CharacterFitFailed, CharacterFitted, CharacterTemplate,
    CorrespondenceSet, ListedInputs, PictureCharacter, PictureCharacterProject,
    project::project_text,
};
use bevy::asset::AssetPath;
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use std::path::{Component as PathPart, Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// How many projects the recent list keeps.
const RECENT: usize = 8;

/// A project's file name ends so.
const PROJECT: &str = ".picchar.ron";

/// Where the editor's files are, how often unsaved work is kept, and the project being
/// edited.
#[derive(Resource, Clone, Debug)]
pub struct EditorFiles {
    /// The asset folder on disk, which the app's `AssetPlugin` reads: every path the editor
    /// is given is relative to it, and projects are saved in it.
    pub asset_folder: PathBuf,
    /// How often unsaved work is written beside the project.
    pub autosave_every: Duration,
    /// Where the recent list is kept between runs; in memory only where `None`.
    pub recent_file: Option<PathBuf>,
    /// The projects opened or saved lately, the latest first.
    pub recent: Vec<String>,
    /// The project the character is saved to (an asset path): the one it was opened from,
    /// or one beside its picture.
    pub project: Option<String>,
    /// Work autosaved after the project was, found when it was opened, until it is
    /// recovered or discarded (it is not autosaved over meanwhile).
    pub recovery: Option<Recovery>,
    /// What the last file action did, or why it could not.
    pub notice: Option<Notice>,
    /// The project's text as the character now is, made when it changes; none where it
    /// cannot be saved.
    current: Option<String>,
    /// The project's text as last saved or opened; none for a character never saved.
    saved: Option<String>,
    /// The text last autosaved, and when.
    autosaved: Option<(String, Instant)>,
    /// The character the project was set up for.
    set_up_for: Option<Entity>,
    /// A character being opened in place of the edited one.
    opening: Option<Opening>,
    /// A file that a save or an export would have replaced, and was refused: the same
    /// action on it again, next, replaces it (the second asking is the user's yes).
    replace_asked: Option<String>,
}

/// What a file action did ([`Notice::Done`]) or why it could not ([`Notice::Failed`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Notice {
    Done(String),
    Failed(String),
}

/// Unsaved work found beside a project.
#[derive(Clone, Debug, PartialEq)]
pub struct Recovery {
    /// The autosave, an asset path.
    pub autosave: String,
    pub written: SystemTime,
}

/// A character opened, not yet fitted, and the project it will save to.
#[derive(Clone, Debug)]
struct Opening {
    entity: Entity,
    project: String,
    origin: Origin,
}

/// What a character was opened from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Origin {
    /// Its project, as saved.
    Project,
    /// A picture: it is not saved yet.
    Picture,
    /// Its project's autosave: work not saved yet.
    Recovered,
}

impl EditorFiles {
    /// The editor's files in `asset_folder`, autosaved every 10 seconds.
    pub fn in_folder(asset_folder: impl Into<PathBuf>) -> Self {
        EditorFiles {
            asset_folder: asset_folder.into(),
            autosave_every: Duration::from_secs(10),
            recent_file: None,
            recent: Vec::new(),
            project: None,
            recovery: None,
            notice: None,
            current: None,
            saved: None,
            autosaved: None,
            set_up_for: None,
            opening: None,
            replace_asked: None,
        }
    }

    /// The same, with the recent list kept in `file` (and read from it now).
    pub fn remembering_recent(mut self, file: impl Into<PathBuf>) -> Self {
        let file = file.into();
        self.recent = std::fs::read_to_string(&file)
            .ok()
            .and_then(|text| ron::from_str(&text).ok())
            .unwrap_or_default();
        self.recent_file = Some(file);
        self
    }

    /// Whether the character has changes its project does not hold.
    pub fn is_unsaved(&self) -> bool {
        self.current.is_none() || self.saved != self.current
    }

    /// Whether a character is being opened.
    pub fn is_opening(&self) -> bool {
        self.opening.is_some()
    }

    /// `typed` (a path in the asset folder, relative or absolute) as an asset path; refused
    /// where it leads out of the folder.
    pub fn asset_path(&self, typed: &str) -> Result<String, String> {
        let typed = Path::new(typed.trim());
        let relative = if typed.is_absolute() {
            typed.strip_prefix(&self.asset_folder).map_err(|_| {
                format!(
                    "{} is not in the asset folder {}; keep the project's files inside it",
                    typed.display(),
                    self.asset_folder.display()
                )
            })?
        } else {
            typed
        };
        let mut parts = Vec::new();
        for part in relative.components() {
            match part {
                PathPart::Normal(name) => parts.push(name.to_string_lossy().into_owned()),
                PathPart::CurDir => {}
                _ => {
                    return Err(format!(
                        "{} leads outside the asset folder; keep the project's files inside it",
                        relative.display()
                    ));
                }
            }
        }
        if parts.is_empty() {
            return Err("give a file's path in the asset folder".into());
        }
        Ok(parts.join("/"))
    }

    /// Where the asset `path` is on disk.
    pub fn on_disk(&self, path: &str) -> PathBuf {
        self.asset_folder.join(path)
    }

    fn remember(&mut self, project: &str) {
        self.recent.retain(|p| p != project);
        self.recent.insert(0, project.to_owned());
        self.recent.truncate(RECENT);
        if let Some(file) = &self.recent_file {
            let written = ron::to_string(&self.recent)
                .map_err(|e| e.to_string())
                .and_then(|text| write_file(file, text.as_bytes(), Existing::Replace));
            if let Err(error) = written {
                warn!("the recent list could not be kept: {error}");
            }
        }
    }
}

/// Writes `bytes` to `file` whole or not at all, its folder made if need be; the error names
/// the file.
fn write_file(file: &Path, bytes: &[u8], existing: Existing) -> Result<(), String> {
    let folder = file.parent().unwrap_or(Path::new(""));
    std::fs::create_dir_all(folder)
        .and_then(|()| write_atomically(file, bytes, existing))
        .map_err(|e| format!("{}: {e}", file.display()))
}

/// How an action may write `path` (an asset path): replacing the file there where the same
/// action was refused on it just before (the user, told it exists, asked again); where no
/// file is there, keeping any that appears before the write. Otherwise the file is left and
/// the refusal says how to replace it.
fn may_write(files: &mut EditorFiles, path: &str, action: &str) -> Result<Existing, String> {
    if files.replace_asked.take().as_deref() == Some(path) {
        return Ok(Existing::Replace);
    }
    if !files.on_disk(path).exists() {
        return Ok(Existing::Keep);
    }
    files.replace_asked = Some(path.to_owned());
    Err(format!("{path} exists: {action} to it again to replace it"))
}

/// Where `project`'s unsaved work is kept: beside it, `name.autosave.picchar.ron`.
pub fn autosave_path(project: &str) -> String {
    format!("{}.autosave{PROJECT}", project.trim_end_matches(PROJECT))
}

/// The project a character of `picture` saves to until it is saved elsewhere: beside it,
/// named after it.
pub fn project_beside(picture: &str) -> String {
    let path = Path::new(picture);
    let stem = path.file_stem().map_or_else(
        || "character".into(),
        |stem| stem.to_string_lossy().into_owned(),
    );
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(folder) => format!("{}/{stem}{PROJECT}", folder.to_string_lossy()),
        None => format!("{stem}{PROJECT}"),
    }
}

/// The character of the picture at `path` (an asset path), fitted with `template` by the
/// joints in the `char_cfg.yaml` beside it, or by the joints found in its outline where
/// there is none, with `motions`.
pub fn picture_character(
    files: &EditorFiles,
    path: &str,
    template: Handle<CharacterTemplate>,
    motions: Vec<Handle<Motion>>,
    server: &AssetServer,
) -> PictureCharacter {
    let joints = match Path::new(path).parent() {
        Some(folder) if !folder.as_os_str().is_empty() => {
            format!("{}/char_cfg.yaml", folder.to_string_lossy())
        }
        _ => "char_cfg.yaml".to_owned(),
    };
    let correspondences = if files.on_disk(&joints).is_file() {
        CorrespondenceSource::Joints(server.load::<AnnotatedJoints>(joints))
    } else {
        CorrespondenceSource::Automatic
    };
    let mut character =
        PictureCharacter::new(server.load(path.to_owned()), template, correspondences);
    character.motions = motions;
    character
}

/// Follows a character being opened: once fitted it takes the edited one's place (which is
/// despawned); if it fails, it is despawned, the error is the editor's message, and the
/// edited character stays as it was.
pub(crate) fn follow_opening(
    mut commands: Commands,
    mut files: ResMut<EditorFiles>,
    mut editor: ResMut<CharacterEditor>,
    mut fitted: MessageReader<CharacterFitted>,
    mut failed: MessageReader<CharacterFitFailed>,
) {
    let Some(opening) = files.opening.clone() else {
        fitted.clear();
        failed.clear();
        return;
    };
    if let Some(failure) = failed.read().find(|f| f.entity == opening.entity) {
        editor.message = Some(format!(
            "{} was not opened: {}",
            opening.project, failure.error
        ));
        commands.entity(opening.entity).despawn();
        files.opening = None;
        return;
    }
    if fitted.read().any(|f| f.entity == opening.entity) {
        if let Some(old) = editor.target.filter(|&t| t != opening.entity) {
            commands.entity(old).despawn();
        }
        editor.edit(opening.entity);
        files.set_up_for = None;
    }
}

/// What saving and exporting read of the edited character besides its own description: its
/// fit, and the joints it is posed to (listed in its project where they were moved).
#[derive(SystemParam)]
pub(crate) struct FilesRead<'w, 's> {
    fits: Query<'w, 's, &'static CharacterFit>,
    pairs: Res<'w, Assets<CorrespondenceSet>>,
    joints: Res<'w, Assets<AnnotatedJoints>>,
}

/// The files the editor's actions ask for: opened, saved, recovered, exported, motions
/// added and removed. Each says what it did, or why not, in [`EditorFiles::notice`].
pub(crate) fn apply_file_actions(
    mut commands: Commands,
    mut actions: MessageReader<EditorAction>,
    mut files: ResMut<EditorFiles>,
    editor: Res<CharacterEditor>,
    mut characters: Query<&mut PictureCharacter>,
    read: FilesRead,
    server: Res<AssetServer>,
) {
    let listed = ListedInputs {
        pairs: &read.pairs,
        joints: &read.joints,
    };
    for action in actions.read() {
        let edited = editor.edited();
        let spec = edited.and_then(|e| characters.get(e).ok());
        let done = match action {
            EditorAction::Open(path) => open(&mut commands, &mut files, path, spec, &server),
            EditorAction::Save => match files.project.clone() {
                Some(project) => save(&mut files, &editor, spec, &listed, &project),
                None => Err("there is nothing to save yet".into()),
            },
            EditorAction::SaveAs(path) => files
                .asset_path(path)
                .and_then(|project| save(&mut files, &editor, spec, &listed, &project)),
            EditorAction::Recover => recover(&mut commands, &mut files, &server),
            EditorAction::DiscardRecovery => discard_recovery(&mut files),
            EditorAction::Export(path) => {
                let fit = edited.and_then(|e| read.fits.get(e).ok());
                export(&mut files, fit, path)
            }
            EditorAction::AddMotion(file) => match edited.map(|e| characters.get_mut(e)) {
                Some(Ok(mut spec)) => add_motion(&files, &mut spec, file, &server),
                _ => Err("open a character before adding a motion to it".into()),
            },
            EditorAction::RemoveMotion(index) => {
                match edited.and_then(|e| characters.get_mut(e).ok()) {
                    Some(mut spec) if *index < spec.motions.len() => {
                        spec.motions.remove(*index);
                        Ok("removed the motion; the character is fitted again without it".into())
                    }
                    _ => Err(format!("there is no motion {index}")),
                }
            }
            _ => continue,
        };
        files.notice = Some(match done {
            Ok(done) => Notice::Done(done),
            Err(why) => Notice::Failed(why),
        });
    }
}

/// Opens the project or picture at `typed` in place of the edited character.
fn open(
    commands: &mut Commands,
    files: &mut EditorFiles,
    typed: &str,
    edited: Option<&PictureCharacter>,
    server: &AssetServer,
) -> Result<String, String> {
    let path = files.asset_path(typed)?;
    if !files.on_disk(&path).is_file() {
        return Err(format!(
            "{path}: there is no such file in the asset folder {}",
            files.asset_folder.display()
        ));
    }
    let extension = Path::new(&path)
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase());
    let (entity, project, origin) = if path.ends_with(PROJECT) {
        let project = server.load(path.clone());
        let entity = commands.spawn(PictureCharacterProject(project)).id();
        (entity, path.clone(), Origin::Project)
    } else if matches!(extension.as_deref(), Some("png" | "jpg" | "jpeg")) {
        let edited = edited.ok_or_else(|| {
            format!("{path}: a picture is fitted with the template of the character open; open a project first")
        })?;
        let character = picture_character(
            files,
            &path,
            edited.template.clone(),
            edited.motions.clone(),
            server,
        );
        let entity = commands.spawn(character).id();
        (entity, project_beside(&path), Origin::Picture)
    } else {
        return Err(format!(
            "{path}: open a project (.picchar.ron) or a picture (.png, .jpg)"
        ));
    };
    if let Some(earlier) = files.opening.replace(Opening {
        entity,
        project,
        origin,
    }) {
        commands.entity(earlier.entity).despawn();
    }
    Ok(format!("opening {path}…"))
}

/// Saves the edited character to `project` (an asset path), whole or not at all; its
/// autosaves go, and it joins the recent list.
fn save(
    files: &mut EditorFiles,
    editor: &CharacterEditor,
    spec: Option<&PictureCharacter>,
    listed: &ListedInputs,
    project: &str,
) -> Result<String, String> {
    if !project.ends_with(PROJECT) {
        return Err(format!("{project}: a project's name ends in {PROJECT}"));
    }
    let spec = spec.ok_or("there is nothing to save yet")?;
    let text = text_of(spec, editor.correspondences(), listed, project)
        .map_err(|e| format!("{project} was not saved: {e}"))?;
    // The project it was opened from is saved over; another is replaced only if asked twice.
    let existing = if files.project.as_deref() == Some(project) {
        Existing::Replace
    } else {
        may_write(files, project, "save")?
    };
    write_file(&files.on_disk(project), text.as_bytes(), existing)
        .map_err(|e| format!("{project} was not saved: {e}"))?;
    for old in [files.project.clone(), Some(project.to_owned())]
        .into_iter()
        .flatten()
    {
        let _ = std::fs::remove_file(files.on_disk(&autosave_path(&old)));
    }
    files.project = Some(project.to_owned());
    files.current = Some(text.clone());
    files.saved = Some(text);
    files.recovery = None;
    files.remember(project);
    Ok(format!("saved {project}"))
}

/// The edited character's project text, its correspondences listed, and its joints too
/// where they were moved in the editor (as `listed` holds them).
fn text_of(
    spec: &PictureCharacter,
    correspondences: &[Correspondence],
    listed: &ListedInputs,
    project: &str,
) -> Result<String, String> {
    project_text(
        spec,
        Some(correspondences),
        listed,
        &AssetPath::parse(project),
    )
    .map_err(|e| e.to_string())
}

/// Opens the autosave found in place of the edited character; it saves to its project.
fn recover(
    commands: &mut Commands,
    files: &mut EditorFiles,
    server: &AssetServer,
) -> Result<String, String> {
    let (Some(recovery), Some(project)) = (files.recovery.take(), files.project.clone()) else {
        return Err("there is no unsaved work to recover".into());
    };
    let entity = commands
        .spawn(PictureCharacterProject(
            server.load(recovery.autosave.clone()),
        ))
        .id();
    files.opening = Some(Opening {
        entity,
        project,
        origin: Origin::Recovered,
    });
    Ok(format!("recovering {}…", recovery.autosave))
}

fn discard_recovery(files: &mut EditorFiles) -> Result<String, String> {
    let recovery = files
        .recovery
        .take()
        .ok_or("there is no unsaved work to discard")?;
    std::fs::remove_file(files.on_disk(&recovery.autosave))
        .map_err(|e| format!("{}: {e}", recovery.autosave))?;
    Ok(format!("discarded {}", recovery.autosave))
}

/// Writes the edited character, with its motions, as a `.glb` at `typed`.
fn export(
    files: &mut EditorFiles,
    fit: Option<&CharacterFit>,
    typed: &str,
) -> Result<String, String> {
    let fit = fit.ok_or("there is no fitted character to export yet")?;
    let path = files.asset_path(typed)?;
    if !path.ends_with(".glb") {
        return Err(format!("{path}: the exported file's name ends in .glb"));
    }
    let name = Path::new(&path)
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let existing = may_write(files, &path, "export")?;
    let bytes = character_glb(&name, fit.job()).map_err(|e| format!("{path}: {e}"))?;
    write_file(&files.on_disk(&path), &bytes, existing)?;
    Ok(format!(
        "exported {path} ({} KB, {} motions)",
        bytes.len().div_ceil(1024),
        fit.job().motions.len()
    ))
}

/// Adds the BVH at `file` (anywhere on disk) to the character's motions: read first, so a
/// file that is not a motion changes nothing; copied into the asset folder's `motions/`
/// where it is outside it, so that the project can name it.
fn add_motion(
    files: &EditorFiles,
    spec: &mut PictureCharacter,
    file: &Path,
    server: &AssetServer,
) -> Result<String, String> {
    let shown = file.display();
    let bytes = std::fs::read(file).map_err(|e| format!("{shown}: {e}"))?;
    Motion::parse(&bytes, &MotionOptions::default())
        .map_err(|e| format!("{shown} is not a motion that can be used: {e}"))?;
    let inside = file
        .canonicalize()
        .ok()
        .zip(files.asset_folder.canonicalize().ok())
        .and_then(|(file, folder)| Some(file.strip_prefix(folder).ok()?.to_owned()));
    let (path, copied) = match inside {
        Some(relative) => (files.asset_path(&relative.to_string_lossy())?, false),
        None => (copy_into_motions(files, file, &bytes)?, true),
    };
    let handle = server.load::<Motion>(path.clone());
    if spec.motions.contains(&handle) {
        return Err(format!("{path} is one of the character's motions already"));
    }
    spec.motions.push(handle);
    let copied = if copied {
        " (copied into the asset folder)"
    } else {
        ""
    };
    Ok(format!(
        "added {path}{copied}; the character is fitted again with it"
    ))
}

/// `bytes` (the BVH at `file`) as a file of the asset folder's `motions/`, named after it:
/// the file of that name if it holds the same, else a new one.
fn copy_into_motions(files: &EditorFiles, file: &Path, bytes: &[u8]) -> Result<String, String> {
    let stem = file
        .file_stem()
        .map_or_else(|| "motion".into(), |s| s.to_string_lossy().into_owned());
    let folder = files.on_disk("motions");
    for n in 1.. {
        let name = match n {
            1 => format!("{stem}.bvh"),
            n => format!("{stem}-{n}.bvh"),
        };
        let target = folder.join(&name);
        match std::fs::read(&target) {
            Ok(existing) if existing == bytes => return Ok(format!("motions/{name}")),
            Ok(_) => continue,
            Err(_) => {
                write_file(&target, bytes, Existing::Keep)?;
                return Ok(format!("motions/{name}"));
            }
        }
    }
    unreachable!("a free name is found")
}

/// Keeps the project: set up for each character the editor adopts (where it saves, what it
/// holds, unsaved work found beside it), its text made again when the character changes,
/// and that text autosaved, if it is not the project's, every
/// [`EditorFiles::autosave_every`].
pub(crate) fn keep_project(
    mut files: ResMut<EditorFiles>,
    editor: Res<CharacterEditor>,
    characters: Query<(Ref<PictureCharacter>, Option<&PictureCharacterProject>)>,
    pairs: Res<Assets<CorrespondenceSet>>,
    joints: Res<Assets<AnnotatedJoints>>,
) {
    let listed = ListedInputs {
        pairs: &pairs,
        joints: &joints,
    };
    let edited = editor.edited();
    let Some((spec, project_of)) = edited.and_then(|e| characters.get(e).ok()) else {
        return;
    };
    let set_up = files.set_up_for == edited;
    if !set_up {
        files.set_up_for = edited;
        let opened = files.opening.take().filter(|o| Some(o.entity) == edited);
        let (project, origin) = match (opened, project_of.and_then(|p| p.0.path())) {
            (Some(opened), _) => (opened.project, opened.origin),
            (None, Some(path)) => (path.to_string(), Origin::Project),
            (None, None) => {
                let picture = spec.picture.path().map(|p| p.to_string());
                (
                    project_beside(&picture.unwrap_or_default()),
                    Origin::Picture,
                )
            }
        };
        match origin {
            Origin::Project => {
                files.saved = text_of(&spec, editor.correspondences(), &listed, &project).ok();
                files.remember(&project);
            }
            Origin::Picture => files.saved = None,
            // Its project as it was opened stays what it is compared with.
            Origin::Recovered => {}
        }
        files.autosaved = None;
        files.recovery = match origin {
            Origin::Recovered => None,
            Origin::Project | Origin::Picture => unsaved_work(&files, &project),
        };
        files.project = Some(project);
    }
    let Some(project) = files.project.clone() else {
        return;
    };
    if !set_up || editor.is_changed() || spec.is_changed() || files.current.is_none() {
        match text_of(&spec, editor.correspondences(), &listed, &project) {
            Ok(text) => files.current = Some(text),
            Err(error) => {
                files.current = None;
                let notice = Some(Notice::Failed(format!(
                    "this character cannot be saved: {error}"
                )));
                if files.notice != notice {
                    files.notice = notice;
                }
                return;
            }
        }
    }
    let due = files
        .autosaved
        .as_ref()
        .is_none_or(|(_, at)| at.elapsed() >= files.autosave_every);
    let written = files.autosaved.as_ref().map(|(t, _)| t);
    if !files.is_unsaved() || !due || files.recovery.is_some() || written == files.current.as_ref()
    {
        return;
    }
    let Some(text) = files.current.clone() else {
        return;
    };
    match write_file(
        &files.on_disk(&autosave_path(&project)),
        text.as_bytes(),
        Existing::Replace,
    ) {
        Ok(()) => files.autosaved = Some((text, Instant::now())),
        Err(error) => {
            files.notice = Some(Notice::Failed(format!(
                "unsaved work could not be kept: {error}"
            )));
            // Tried again after the interval, not each frame.
            files.autosaved = Some((String::new(), Instant::now()));
        }
    }
}

/// The autosave beside `project`, where it was written after the project was (or the
/// project was never saved).
fn unsaved_work(files: &EditorFiles, project: &str) -> Option<Recovery> {
    let autosave = autosave_path(project);
    let written = std::fs::metadata(files.on_disk(&autosave))
        .and_then(|m| m.modified())
        .ok()?;
    let saved = std::fs::metadata(files.on_disk(project))
        .and_then(|m| m.modified())
        .ok();
    saved
        .is_none_or(|saved| written > saved)
        .then_some(Recovery { autosave, written })
}
