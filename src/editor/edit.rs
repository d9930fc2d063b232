//! What a person does in the editor, as [`EditorAction`] messages that the panels (or a
//! test, or a game's own UI) write and ordinary systems apply: the correspondences edited
//! and the template's joints turned, parts drawn in front of the body marked with a brush,
//! strokes painted on the texture (each change kept for undo, a drag that would cross
//! another refused), the character refitted or repainted in place, and its motions played,
//! paused, sped and scrubbed.
//!
//! The character being edited ([`CharacterEditor::target`]) is adopted when it is first
//! fitted: its correspondences, whatever they came from (joints, landmarks or a file),
//! become a set of vertex pairs in a correspondence asset of its own, which every edit
//! changes and the plugin re-solves for ([`crate::core::FitSession`]: nothing is factored
//! again), in the frame of the change. A turn of a joint (§3's pose adjustment by hand) or a
//! part marked fits the character afresh on the turned template, in the background: the
//! fit before stays, and the correspondences wait for the new one. Those whose vertices the
//! new pose takes off the outline are carried to the nearest ones on it, as part of that
//! change. "Auto" ([`EditorAction::Auto`]) fits it afresh the same way on the joints found
//! in its outline, and a picture's joint dragged ([`EditorAction::MoveJoint`]) on the
//! joints so moved: the correspondences found from them replace the ones it had.

use super::drag::DragStart;
use super::history::Edits;
use crate::core::{
    Correspondence, CorrespondenceSource, PartSource, PoseTurns, Refit, TemplatePoint,
    body::humanoid::{BodyJoint, Limb},
    compose::{Placement, SceneModel, ScenePlacements},
    landmark::OutlinePlace,
    metrics::FitFigures,
    overlay::OverlayShapes,
    texture::paint::{BrushStroke, TexturePaint},
};
use crate::motion::play::PlayMotion;
use crate::plugin::{
    AnnotatedJoints, CharacterFit, CharacterFitFailed, CharacterFitted, CharacterPart,
    CorrespondenceSet, FitStatus, FittedPictureCharacter, PictureCharacter, RefitInPlace,
};
use bevy::prelude::*;
use std::collections::HashMap;

/// One thing a person does in the editor.
#[derive(Message, Clone, Debug, PartialEq)]
pub enum EditorAction {
    /// Starts dragging correspondence `index`: the whole drag is one step to undo.
    BeginDrag(usize),
    /// Moves correspondence `index`'s picture end to the contour point nearest `to`
    /// (picture pixels), or to a landmark the picture's joints mark on the contour within
    /// [`SNAP_PIXELS`](super::SNAP_PIXELS) of it (not the one it began on); refused, and
    /// said why, where it would cross another.
    DragTo {
        index: usize,
        to: Vec2,
    },
    /// Moves correspondence `index`'s template end along the silhouette, its picture end
    /// staying: to the silhouette vertex the fit put nearest `to` (picture pixels) when the
    /// drag began, or to a landmark's vertex within [`SNAP_PIXELS`](super::SNAP_PIXELS) of
    /// it (not the one it began on). That part of the template then goes to the
    /// correspondence's picture point. Refused, and said why, where it would cross another.
    SlideTemplate {
        index: usize,
        to: Vec2,
    },
    EndDrag,
    /// Pins the silhouette vertex the fit put nearest `at` (picture pixels) to the contour
    /// point nearest `at`.
    Add {
        at: Vec2,
    },
    Delete(usize),
    Select(Option<usize>),
    /// Picks the joint the pose controls turn.
    PickJoint(Option<BodyJoint>),
    /// Turns `joint` (and all that hangs from it) by hand to `degrees` about the view axis,
    /// counter-clockwise as the picture shows it ([`PoseTurns`]); the character is fitted
    /// afresh on the turned template, in the background. It ends a turn being dragged.
    Turn {
        joint: BodyJoint,
        degrees: f32,
    },
    /// A step of a turn being dragged (a slider's): as [`EditorAction::Turn`], each step
    /// fitted as the fits keep up, the whole drag one step to undo with the `Turn` that
    /// ends it.
    Turning {
        joint: BodyJoint,
        degrees: f32,
    },
    /// Stands a model of the scene (the character, a companion or a prop) at `placement`
    /// (moved along the ground, turned and scaled about its feet): it moves, unfitted. It
    /// ends a placement being dragged, and the model is the one the placement controls move
    /// from then on.
    Place(SceneModel, Placement),
    /// A step of a placement being dragged: as [`EditorAction::Place`], the whole drag one
    /// step to undo with the `Place` that ends it.
    Placing(SceneModel, Placement),
    /// Which model the placement controls move.
    PickModel(SceneModel),
    /// What a press and a drag on the picture do from now on.
    SetTool(Tool),
    SetBrush(Brush),
    /// Takes the brush's colour from the picture at `at` (pixels), and paints with it.
    PickColour {
        at: Vec2,
    },
    /// Starts a stroke of the brush at `at` (picture pixels): the whole stroke is one step
    /// to undo. On the texture ([`Tool::Paint`]) it is repainted at each of its steps; on a
    /// part ([`Tool::MarkPart`]) the character is fitted afresh when it ends.
    BeginStroke {
        at: Vec2,
    },
    /// Takes the stroke in progress on to `at`.
    StrokeTo {
        at: Vec2,
    },
    EndStroke,
    /// Moves the picture's joint `joint` to `to` (picture pixels): the template is posed to
    /// the joints so moved and fitted afresh in the background, and the correspondences are
    /// found again from them, in place of the ones the character has. One step to undo.
    MoveJoint {
        joint: BodyJoint,
        to: Vec2,
    },
    /// Finds the correspondences afresh, in place of the ones the character has (placed by
    /// hand, or found from its annotated joints): the template posed to the joints found in
    /// its outline ([`crate::core::stick_figure`]) and the correspondences found from them,
    /// fitted in the background. One step to undo.
    Auto,
    /// Takes away the part drawn in front that `Limb` was marked as (its mask and strokes);
    /// the character is fitted afresh without it.
    RemovePart(Limb),
    Undo,
    Redo,
    /// Plays the character's clip `index` (cross-faded from the one playing).
    Play(usize),
    /// The playing clip's speed: 1 as captured, 0 paused.
    SetSpeed(f32),
    /// Puts the playing clip at `seconds`.
    Seek(f32),
    /// Whether the playing clip starts again when it ends.
    SetLoop(bool),
    /// Opens a project (`.picchar.ron`) or a picture (with its `char_cfg.yaml` beside it,
    /// fitted with the open character's template and motions), a path in the asset folder,
    /// in place of the character; the character stays until the new one is fitted.
    Open(String),
    /// Saves the character to its project ([`super::EditorFiles::project`]).
    Save,
    /// Saves the character to the project at this path in the asset folder, which it then
    /// saves to.
    SaveAs(String),
    /// Opens the unsaved work found beside the project ([`super::EditorFiles::recovery`]).
    Recover,
    /// Deletes the unsaved work found beside the project.
    DiscardRecovery,
    /// Writes the character with its motions as a `.glb` at this path in the asset folder.
    Export(String),
    /// Adds the BVH at this path on disk to the character's motions (copied into the asset
    /// folder if it is outside it); the character is fitted again with it.
    AddMotion(std::path::PathBuf),
    /// Takes the character's motion `index` away.
    RemoveMotion(usize),
}

/// What the editor changes of a character: its correspondences and where they came from,
/// the turns of its joints, its parts drawn in front, the strokes painted on its texture and
/// where it stands in its scene.
#[derive(Clone, Debug, PartialEq)]
pub struct CharacterEdit {
    pub correspondences: Vec<Correspondence>,
    /// The character's correspondence source, its pairs being `correspondences`: what the
    /// template is posed to. [`CorrespondenceSource::Automatic`] while the correspondences
    /// "Auto" asked for are being found.
    pub source: EditedSource,
    pub pose: PoseTurns,
    pub parts: Vec<CharacterPart>,
    pub paint: TexturePaint,
    /// Where the character, its companions and its props stand.
    pub placements: ScenePlacements,
}

impl CharacterEdit {
    /// The part marked as `limb`, made (marked by nothing yet) if there is none.
    fn part(&mut self, limb: Limb) -> &mut CharacterPart {
        let at = match self.parts.iter().position(|p| p.limb == limb) {
            Some(at) => at,
            None => {
                self.parts
                    .push(PartSource::brushed(limb, TexturePaint::default()));
                self.parts.len() - 1
            }
        };
        &mut self.parts[at]
    }

    /// The strokes a stroke of the brush goes on: the texture's, or a part's.
    fn strokes(&mut self, on: Stroked) -> &mut Vec<BrushStroke> {
        match on {
            Stroked::Texture => &mut self.paint.0,
            Stroked::Part(limb) => &mut self.part(limb).strokes.0,
        }
    }
}

/// A character's correspondence source with its pairs left out (they are the edit's own).
pub type EditedSource = CorrespondenceSource<(), Handle<AnnotatedJoints>>;

/// `source`'s pairs left out.
fn edited(source: &crate::plugin::CharacterCorrespondences) -> EditedSource {
    source.map(|_| (), Clone::clone)
}

/// The colour the strokes that mark a part are kept in and drawn with over the picture.
pub const PART_INK: [u8; 4] = [30, 150, 255, 110];

/// What a stroke of the brush is painted on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stroked {
    Texture,
    Part(Limb),
}

/// What a press and a drag on the picture do.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tool {
    /// Move, add and select correspondences; pick the skeleton's joints.
    #[default]
    Correspondences,
    /// Paint on the character's texture with the brush.
    Paint,
    /// Take the brush's colour from the picture.
    PickColour,
    /// Mark where a limb drawn in front of the body is (an arm across the chest, §3) with
    /// the brush: the limb is fitted to the outline of what is marked.
    MarkPart(Limb),
}

/// The brush strokes are painted with: its radius (picture pixels) and colour (sRGBA).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brush {
    pub radius: f32,
    pub colour: [u8; 4],
}

impl Default for Brush {
    fn default() -> Self {
        Brush {
            radius: 4.0,
            colour: [40, 40, 40, 255],
        }
    }
}

/// The editor's state: which character it edits, its correspondences and pose with their
/// history, what is selected, and the fit as the overlay shows it.
#[derive(Resource, Default)]
pub struct CharacterEditor {
    /// The character being edited; the first one fitted, unless set.
    pub target: Option<Entity>,
    pub selected: Option<usize>,
    /// The joint the pose controls turn.
    pub joint: Option<BodyJoint>,
    /// The model the placement controls move.
    pub model: SceneModel,
    pub tool: Tool,
    pub brush: Brush,
    /// Why the last edit was refused, or the last fit failed; cleared by the next edit made.
    pub message: Option<String>,
    /// The correspondence whose last move was refused (it would have crossed another).
    pub refused: Option<usize>,
    editing: Option<Editing>,
    view: Option<FitView>,
}

/// The correspondences and pose of the adopted character, and the asset the
/// correspondences are kept in.
struct Editing {
    character: Entity,
    edits: Edits<CharacterEdit>,
    file: Handle<CorrespondenceSet>,
    /// Whether a new pose, new parts or a new source were asked and their fit has not come
    /// yet: the pairs it carries to the new outline (or, for "Auto", finds) become the
    /// change's.
    refitting: bool,
    /// The drag in progress's outline and landmarks, as the fit was when it began.
    drag: Option<DragStart>,
    /// What the stroke of the brush in progress is painted on.
    stroke: Option<Stroked>,
}

/// The fit as the editor shows it, measured each time the character is fitted.
pub struct FitView {
    pub shapes: OverlayShapes,
    /// The picture's joints the template was posed to, for a person to drag.
    pub joints: Vec<PictureJoint>,
    pub figures: FitFigures,
    /// The re-solve's (or the first fit's) time, milliseconds.
    pub fit_ms: f64,
    /// Each silhouette position's body place, for the correspondences' labels.
    places: HashMap<usize, OutlinePlace>,
    /// Each silhouette vertex's position in the silhouette loop.
    positions: HashMap<u32, usize>,
}

/// One of the picture's joints (annotated, found in the outline, or moved by hand), in
/// picture pixels, and how sure the estimate of it was where it was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PictureJoint {
    pub joint: BodyJoint,
    pub at: Vec2,
    pub confidence: Option<f32>,
}

impl CharacterEditor {
    /// The correspondences being edited, once a character is adopted.
    pub fn correspondences(&self) -> &[Correspondence] {
        self.editing
            .as_ref()
            .map_or(&[], |e| &e.edits.current().correspondences)
    }

    /// The turns of the template's joints by hand, once a character is adopted.
    pub fn pose(&self) -> Option<&PoseTurns> {
        self.editing.as_ref().map(|e| &e.edits.current().pose)
    }

    /// Where the model the placement controls move stands in its scene, once a character is
    /// adopted.
    pub fn placement(&self) -> Option<Placement> {
        self.placements()
            .map(|placements| placements.of(self.model))
    }

    /// Where every model of the scene stands, once a character is adopted.
    pub fn placements(&self) -> Option<&ScenePlacements> {
        self.editing.as_ref().map(|e| &e.edits.current().placements)
    }

    /// The strokes painted on the texture by hand, once a character is adopted.
    pub fn paint(&self) -> Option<&TexturePaint> {
        self.editing.as_ref().map(|e| &e.edits.current().paint)
    }

    /// The parts drawn in front of the body, once a character is adopted: as marked so far,
    /// a stroke in progress included.
    pub fn parts(&self) -> &[CharacterPart] {
        self.editing
            .as_ref()
            .map_or(&[], |e| &e.edits.current().parts)
    }

    pub fn can_undo(&self) -> bool {
        self.editing.as_ref().is_some_and(|e| e.edits.can_undo())
    }

    pub fn can_redo(&self) -> bool {
        self.editing.as_ref().is_some_and(|e| e.edits.can_redo())
    }

    /// The character whose correspondences are being edited, once one is adopted.
    pub fn edited(&self) -> Option<Entity> {
        self.editing.as_ref().map(|e| e.character)
    }

    /// Edits `character` from now on (adopted when it is next fitted), the one before
    /// forgotten.
    pub(crate) fn edit(&mut self, character: Entity) {
        *self = CharacterEditor {
            target: Some(character),
            ..default()
        };
    }

    pub fn is_dragging(&self) -> bool {
        self.editing.as_ref().is_some_and(|e| e.edits.is_dragging())
    }

    /// The fit as last measured.
    pub fn view(&self) -> Option<&FitView> {
        self.view.as_ref()
    }

    /// The correspondence a person calls `label` ([`CharacterEditor::label`]), if any.
    pub fn index_of(&self, label: &str) -> Option<usize> {
        self.correspondences()
            .iter()
            .position(|c| self.label(c) == label)
    }

    /// What a person calls correspondence `c`: its landmark or body place, or its vertex.
    pub fn label(&self, c: &Correspondence) -> String {
        match c.template {
            TemplatePoint::Landmark(landmark) => landmark.name().into(),
            TemplatePoint::Vertex(vertex) => self
                .view
                .as_ref()
                .and_then(|view| view.places.get(view.positions.get(&vertex)?))
                .map_or_else(|| format!("vertex {vertex}"), |place| place.label()),
        }
    }
}

/// Chooses the character to edit (the first fitted), adopts it when it is fitted, and
/// measures each fit of it for the overlay and the figures; a failed fit is the message.
pub(crate) fn follow_fits(
    mut editor: ResMut<CharacterEditor>,
    mut fitted: MessageReader<CharacterFitted>,
    mut failed: MessageReader<CharacterFitFailed>,
    mut characters: Query<(
        &mut PictureCharacter,
        &FittedPictureCharacter,
        &CharacterFit,
    )>,
    mut files: ResMut<Assets<CorrespondenceSet>>,
) {
    let editor = &mut *editor;
    for failure in failed.read() {
        if editor.target.is_none_or(|t| t == failure.entity) {
            editor.message = Some(failure.error.to_string());
        }
        // A turn or part that could not be fitted is taken back: the fit before stays.
        if let Some(editing) = editor.editing.as_mut()
            && editing.character == failure.entity
            && std::mem::take(&mut editing.refitting)
            && editing.edits.retract()
            && let Ok((mut spec, ..)) = characters.get_mut(failure.entity)
        {
            let current = editing.edits.current();
            spec.pose = current.pose.clone();
            spec.parts = current.parts.clone();
            spec.correspondences = current.source.map(|()| editing.file.clone(), Clone::clone);
            editor.message = Some(format!("not done: {}", failure.error));
        }
    }
    for message in fitted.read() {
        let entity = message.entity;
        if *editor.target.get_or_insert(entity) != entity {
            continue;
        }
        let Ok((mut spec, character, fit)) = characters.get_mut(entity) else {
            continue;
        };
        let job = fit.job();
        let fitted = job.fitted();
        let positions: HashMap<u32, usize> = fitted
            .silhouette
            .vertices
            .iter()
            .enumerate()
            .map(|(i, &v)| (v, i))
            .collect();
        // Measuring the fit rasterises it over the picture (longer than a re-solve): a drag's
        // steps show the figures of the fit it began from, and its end measures them anew.
        let figures = match &editor.view {
            Some(view) if editor.is_dragging() => view.figures,
            _ => FitFigures::measure(fitted, &job.mask, job.joints.as_ref()),
        };
        let found = |joint: &BodyJoint| {
            let estimate = job.estimate.as_ref()?;
            Some(estimate.joints.get(joint)?.confidence)
        };
        editor.view = Some(FitView {
            shapes: OverlayShapes::of(fitted),
            joints: job
                .joints
                .iter()
                .flatten()
                .map(|(joint, &at)| PictureJoint {
                    joint: *joint,
                    at,
                    confidence: found(joint),
                })
                .collect(),
            figures,
            fit_ms: fitted.timings.total,
            places: job.session.places().iter().map(|(&p, &i)| (i, p)).collect(),
            positions,
        });
        // Adopted, and its pairs the editor's (or, while "Auto" finds them, none).
        let adopted = editor.editing.as_ref().is_some_and(|e| {
            e.character == entity && spec.correspondences.pairs().is_none_or(|p| *p == e.file)
        });
        // A fit of the pose, parts and source asked last (not one of those a dragged turn
        // went through on its way).
        let asked = |edit: &CharacterEdit| {
            let inputs = fit.inputs();
            inputs.pose == edit.pose
                && inputs.parts == edit.parts
                && edited(&inputs.correspondences) == edit.source
        };
        if let Some(editing) = editor.editing.as_mut().filter(|_| adopted)
            && editing.refitting
            && asked(editing.edits.current())
        {
            editing.refitting = false;
            // The change's pairs are those it carried to the new outline, or (for "Auto")
            // those the fit found, as vertex pairs, which the character is now fitted to.
            let current = editing.edits.current();
            let carried = CharacterEdit {
                correspondences: match current.source {
                    CorrespondenceSource::Automatic | CorrespondenceSource::Joints(_) => {
                        character.fit.pinned_correspondences()
                    }
                    _ => fit.job().session.first_correspondences().to_vec(),
                },
                source: current.source.with_pairs(()),
                ..current.clone()
            };
            if carried != *current {
                if let Some(mut file) = files.get_mut(&editing.file) {
                    file.0 = carried.correspondences.clone();
                }
                spec.correspondences = carried.source.map(|()| editing.file.clone(), Clone::clone);
                editing.edits.amend(carried);
            }
        }
        if !adopted {
            // The fit's own correspondences, as vertex pairs the editor changes, on the same
            // pose: the refit this asks for re-solves to the same pairs.
            let given = spec
                .correspondences
                .pairs()
                .and_then(|file| files.get(file))
                .map(|file| file.0.clone())
                .filter(|pairs| {
                    pairs
                        .iter()
                        .all(|c| matches!(c.template, TemplatePoint::Vertex(_)))
                });
            // Vertex pairs given (a project the editor saved) are kept as they are, so that
            // it edits what it saved.
            let pairs = given.unwrap_or_else(|| character.fit.pinned_correspondences());
            let file = files.add(CorrespondenceSet(pairs.clone()));
            spec.correspondences = spec.correspondences.with_pairs(file.clone());
            editor.editing = Some(Editing {
                character: entity,
                edits: Edits::new(CharacterEdit {
                    correspondences: pairs,
                    source: edited(&spec.correspondences),
                    pose: spec.pose.clone(),
                    parts: spec.parts.clone(),
                    paint: spec.paint.clone(),
                    placements: spec.placements(),
                }),
                file,
                refitting: false,
                drag: None,
                stroke: None,
            });
        }
    }
}

/// What an action asks of the correspondences and the pose.
enum Change {
    /// Nothing (a selection, a playback action, an edit with nothing to do).
    None,
    /// This set, to be checked: one step of the drag in progress, or a change of its own.
    Drag(CharacterEdit),
    Edit(CharacterEdit),
    /// An undo or redo (each set in the history was fitted once), or the end of a dragged
    /// turn: already made.
    Restored,
    /// None, but the set the drag re-solved for is fitted afresh: the drag ended.
    Settle,
}

/// `next` as a step of a slider's drag (`dragging`: the drag begun at its first step) or as
/// the change that ends it: its last step and the drag, one step to undo. Without a drag,
/// a change of its own.
fn dragged_change(edits: &mut Edits<CharacterEdit>, next: CharacterEdit, dragging: bool) -> Change {
    if dragging {
        if !edits.is_dragging() {
            edits.begin_drag();
        }
        Change::Drag(next)
    } else if edits.is_dragging() {
        edits.drag(next);
        edits.end_drag();
        Change::Restored
    } else {
        Change::Edit(next)
    }
}

/// Applies the editor's actions: an edit that can be fitted changes the correspondences
/// (and their asset) or the character's pose, and marks the character for a refit in
/// place, which the plugin does in this frame; one that cannot is refused with the reason,
/// and changes nothing.
pub(crate) fn apply_actions(
    mut commands: Commands,
    mut actions: MessageReader<EditorAction>,
    mut editor: ResMut<CharacterEditor>,
    mut files: ResMut<Assets<CorrespondenceSet>>,
    mut joints: ResMut<Assets<AnnotatedJoints>>,
    mut characters: Query<(
        &mut PictureCharacter,
        &CharacterFit,
        &FittedPictureCharacter,
        &FitStatus,
    )>,
    mut players: Query<(&mut PlayMotion, &mut AnimationPlayer, &AnimationTransitions)>,
) {
    if actions.is_empty() {
        // Untouched: what follows the editor's changes (its project, say) sees none.
        return;
    }
    let editor = &mut *editor;
    for action in actions.read() {
        let Some(editing) = editor.editing.as_mut() else {
            continue;
        };
        let Ok((mut spec, fit, character, status)) = characters.get_mut(editing.character) else {
            continue;
        };
        let fitted = fit.job().fitted();
        let contour = &fitted.contour;
        let edits = &mut editing.edits;
        // Where a move of a correspondence began: the drag under way, or one that begins
        // with this move (a move made without a drag begun).
        let fresh;
        let start = match (action, &editing.drag) {
            (_, Some(start)) if edits.is_dragging() => Some(start),
            (EditorAction::DragTo { index, .. } | EditorAction::SlideTemplate { index, .. }, _) => {
                fresh = DragStart::of(fit.job(), edits.current().correspondences.get(*index));
                Some(&fresh)
            }
            _ => None,
        };
        let change = match *action {
            EditorAction::BeginDrag(index) => {
                edits.begin_drag();
                let dragged = edits.current().correspondences.get(index);
                editing.drag = Some(DragStart::of(fit.job(), dragged));
                editor.selected = Some(index);
                Change::None
            }
            EditorAction::DragTo { index, to } => {
                let mut next = edits.current().clone();
                match (next.correspondences.get_mut(index), start) {
                    (Some(moved), Some(start)) => {
                        moved.picture = start
                            .picture_landmark(to)
                            .unwrap_or_else(|| contour.nearest_point(to));
                        Change::Drag(next)
                    }
                    _ => Change::None,
                }
            }
            EditorAction::SlideTemplate { index, to } => {
                let mut next = edits.current().clone();
                match (
                    next.correspondences.get_mut(index),
                    start.and_then(|start| start.template_vertex(to)),
                ) {
                    (Some(moved), Some(vertex)) => {
                        moved.template = TemplatePoint::Vertex(vertex);
                        Change::Drag(next)
                    }
                    _ => Change::None,
                }
            }
            EditorAction::EndDrag => {
                edits.end_drag();
                editing.drag = None;
                Change::Settle
            }
            EditorAction::Add { at } => {
                let current = &edits.current().correspondences;
                let taken = |vertex: u32| {
                    current
                        .iter()
                        .any(|c| c.template == TemplatePoint::Vertex(vertex))
                };
                let placed = contour.nearest_point(at);
                let nearest = fitted
                    .silhouette
                    .vertices
                    .iter()
                    .zip(&fitted.silhouette_targets)
                    .filter(|&(&v, _)| !taken(v))
                    .min_by(|a, b| a.1.distance(placed).total_cmp(&b.1.distance(placed)));
                match nearest {
                    Some((&vertex, _)) => {
                        let mut next = edits.current().clone();
                        next.correspondences
                            .push(Correspondence::vertex(vertex, placed));
                        editor.selected = Some(next.correspondences.len() - 1);
                        Change::Edit(next)
                    }
                    None => Change::None,
                }
            }
            EditorAction::Delete(index) if index < edits.current().correspondences.len() => {
                let mut next = edits.current().clone();
                next.correspondences.remove(index);
                editor.selected = None;
                Change::Edit(next)
            }
            EditorAction::Delete(_) => Change::None,
            EditorAction::Select(index) => {
                editor.selected = index;
                Change::None
            }
            EditorAction::PickJoint(joint) => {
                editor.joint = joint;
                Change::None
            }
            EditorAction::Turn { joint, degrees } | EditorAction::Turning { joint, degrees } => {
                editor.joint = Some(joint);
                let next = CharacterEdit {
                    pose: edits.current().pose.with(joint, degrees),
                    ..edits.current().clone()
                };
                dragged_change(edits, next, matches!(action, EditorAction::Turning { .. }))
            }
            EditorAction::Place(model, placement) | EditorAction::Placing(model, placement) => {
                editor.model = model;
                let mut next = edits.current().clone();
                next.placements.set(model, placement);
                dragged_change(edits, next, matches!(action, EditorAction::Placing(..)))
            }
            EditorAction::PickModel(model) => {
                editor.model = model;
                Change::None
            }
            EditorAction::SetTool(tool) => {
                editor.tool = tool;
                Change::None
            }
            EditorAction::SetBrush(brush) => {
                editor.brush = brush;
                Change::None
            }
            EditorAction::PickColour { at } => {
                let picture = &fit.job().picture;
                let (x, y) = (at.x.floor(), at.y.floor());
                if x >= 0.0 && y >= 0.0 && x < picture.width() as f32 && y < picture.height() as f32
                {
                    let [r, g, b, _] = picture.get_pixel(x as u32, y as u32).0;
                    editor.brush.colour = [r, g, b, editor.brush.colour[3]];
                    editor.tool = Tool::Paint;
                }
                Change::None
            }
            EditorAction::BeginStroke { at } => {
                edits.begin_drag();
                let (on, colour) = match editor.tool {
                    Tool::MarkPart(limb) => (Stroked::Part(limb), PART_INK),
                    _ => (Stroked::Texture, editor.brush.colour),
                };
                editing.stroke = Some(on);
                let mut next = edits.current().clone();
                next.strokes(on).push(BrushStroke {
                    radius: editor.brush.radius,
                    colour,
                    points: vec![at],
                });
                Change::Drag(next)
            }
            EditorAction::StrokeTo { at } if edits.is_dragging() => {
                let mut next = edits.current().clone();
                match editing.stroke.and_then(|on| next.strokes(on).last_mut()) {
                    Some(stroke) => {
                        stroke.points.push(at);
                        Change::Drag(next)
                    }
                    None => Change::None,
                }
            }
            EditorAction::StrokeTo { .. } => Change::None,
            EditorAction::EndStroke => {
                edits.end_drag();
                editing.stroke = None;
                Change::Settle
            }
            EditorAction::MoveJoint { .. } if editing.refitting => {
                editor.message =
                    Some("not done: wait for the fit in the background to land first".into());
                Change::None
            }
            EditorAction::MoveJoint { joint, to } => {
                let given = edits.current().source.joints().and_then(|j| joints.get(j));
                let posed_to = given.map(|j| &j.0).or(fit.job().joints.as_ref());
                match posed_to {
                    Some(points) if points.contains_key(&joint) => {
                        let mut moved = points.clone();
                        moved.insert(joint, to);
                        Change::Edit(CharacterEdit {
                            source: CorrespondenceSource::Joints(
                                joints.add(AnnotatedJoints(moved)),
                            ),
                            ..edits.current().clone()
                        })
                    }
                    Some(_) => {
                        editor.message =
                            Some(format!("not done: the picture's joints have no {joint:?}"));
                        Change::None
                    }
                    None => {
                        editor.message = Some(
                            "not done: the character has no joints to move (its \
                             correspondences were placed by hand); press Auto to find them"
                                .into(),
                        );
                        Change::None
                    }
                }
            }
            EditorAction::Auto => Change::Edit(CharacterEdit {
                source: CorrespondenceSource::Automatic,
                ..edits.current().clone()
            }),
            EditorAction::RemovePart(limb) => {
                let mut next = edits.current().clone();
                next.parts.retain(|part| part.limb != limb);
                Change::Edit(next)
            }
            EditorAction::Undo if edits.undo() => Change::Restored,
            EditorAction::Redo if edits.redo() => Change::Restored,
            EditorAction::Undo | EditorAction::Redo => Change::None,
            EditorAction::Play(index) => {
                if let (Some((_, clip)), Ok((mut play, ..))) =
                    (character.clips.get(index), players.get_mut(character.body))
                {
                    play.clip = clip.clone();
                }
                Change::None
            }
            EditorAction::SetSpeed(speed) => {
                if let Ok((mut play, ..)) = players.get_mut(character.body) {
                    play.speed = speed;
                }
                Change::None
            }
            EditorAction::Seek(seconds) => {
                if let Ok((_, mut player, transitions)) = players.get_mut(character.body)
                    && let Some(active) = transitions
                        .get_main_animation()
                        .and_then(|node| player.animation_mut(node))
                {
                    active.seek_to(seconds);
                }
                Change::None
            }
            EditorAction::SetLoop(looped) => {
                if let Ok((mut play, ..)) = players.get_mut(character.body) {
                    play.looped = looped;
                }
                Change::None
            }
            // The files' actions ([`super::files`]).
            EditorAction::Open(_)
            | EditorAction::Save
            | EditorAction::SaveAs(_)
            | EditorAction::Recover
            | EditorAction::DiscardRecovery
            | EditorAction::Export(_)
            | EditorAction::AddMotion(_)
            | EditorAction::RemoveMotion(_) => Change::None,
        };
        // A drag's end changes nothing: what a refused step said stays said.
        let settling = matches!(change, Change::Settle);
        let (next, dragged) = match change {
            Change::None => continue,
            Change::Restored | Change::Settle => (None, false),
            Change::Drag(next) => (Some(next), true),
            Change::Edit(next) => (Some(next), false),
        };
        if let Some(next) = next {
            let moved = next.correspondences != edits.current().correspondences;
            if moved && (editing.refitting || matches!(status, FitStatus::Refitting)) {
                editor.message = Some(
                    "not done: the character is being fitted afresh for its new pose or parts; \
                     move its correspondences once it is"
                        .into(),
                );
                continue;
            }
            if moved && let Err(error) = fit.job().session.check(&next.correspondences) {
                editor.message = Some(format!("not done: {error}"));
                editor.refused = match *action {
                    EditorAction::DragTo { index, .. }
                    | EditorAction::SlideTemplate { index, .. } => Some(index),
                    _ => None,
                };
                continue;
            }
            if dragged {
                edits.drag(next);
            } else {
                edits.change(next);
            }
        }
        if !settling {
            editor.message = None;
            editor.refused = None;
        }
        if let Some(mut file) = files.get_mut(&editing.file) {
            file.0 = edits.current().correspondences.clone();
        }
        // A new pose (turned, or undone) or new parts (once their stroke ends) fit the
        // character afresh; new paint repaints its texture.
        if spec.pose != edits.current().pose {
            spec.pose = edits.current().pose.clone();
            editing.refitting = true;
        }
        // A new placement moves the model; nothing is fitted.
        let placements = &edits.current().placements;
        if spec.placements() != *placements {
            for model in placements.models() {
                spec.place(model, placements.of(model));
            }
        }
        if spec.parts != edits.current().parts && !edits.is_dragging() {
            spec.parts = edits.current().parts.clone();
            editing.refitting = true;
        }
        let source = edits
            .current()
            .source
            .map(|()| editing.file.clone(), Clone::clone);
        if spec.correspondences != source {
            spec.correspondences = source;
            editing.refitting = true;
        }
        if spec.paint != edits.current().paint {
            spec.paint = edits.current().paint.clone();
        }
        if status.refits_in_place() {
            // A drag's steps re-solve, in milliseconds; the fit it ends on, and every other
            // change, is fitted afresh, as a first fit of the same set would be.
            let how = if dragged {
                Refit::Resolve
            } else {
                Refit::Settle
            };
            commands
                .entity(editing.character)
                .insert(RefitInPlace::Asked(how));
        }
        if editor
            .selected
            .is_some_and(|i| i >= edits.current().correspondences.len())
        {
            editor.selected = None;
        }
    }
}
