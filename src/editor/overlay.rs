//! The paper's Fig. 1 as an egui widget: the picture, the contour loop in yellow, the fitted
//! silhouette loop in blue, the correspondences in red with their names, the fitted skeleton
//! in green, the picture's joints as rings (filled from orange to green as the estimate was
//! sure of them, white where annotated) and the folded triangles in orange. A press on a
//! correspondence and a drag move it along the contour (with Shift, its template end along
//! the silhouette, under it); a drag of a picture's joint moves it, the character fitted
//! afresh to it when it is let go; a click selects a correspondence, or picks the
//! skeleton's joint under it for the pose controls; a double click on the outline adds one. With the brush ([`Tool::Paint`])
//! a drag paints a stroke on the texture (drawn over the picture as it is painted); marking
//! a part ([`Tool::MarkPart`]) it paints where the part is, in translucent blue; and with
//! the colour picker a click takes the brush's colour from the picture. The
//! widget only reads what it draws and returns [`EditorAction`]s, so it is tested as it is
//! used, in egui alone.

use super::edit::{EditorAction, PictureJoint, Tool};
use crate::core::body::humanoid::BodyJoint;
use crate::core::overlay::{BLUE, GREEN, ORANGE, OverlayShapes, RED, YELLOW};
use crate::core::texture::paint::{BrushStroke, TexturePaint};
use crate::plugin::CharacterPart;
use bevy::math::Vec2;
use bevy_egui::egui::{self, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, TextureId, Ui};

/// How near (points on screen) a press must be to a correspondence to take it.
pub const PICK_RADIUS: f32 = 10.0;

/// Of `candidates`, each with its distance (points on screen) from a press, the nearest
/// within [`PICK_RADIUS`].
pub(super) fn picked<T>(candidates: impl IntoIterator<Item = (T, f32)>) -> Option<T> {
    candidates
        .into_iter()
        .filter(|&(_, d)| d <= PICK_RADIUS)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(candidate, _)| candidate)
}

/// What the overlay draws.
pub struct Overlay<'a> {
    /// The picture, as egui knows it (none draws the lines on white).
    pub picture: Option<TextureId>,
    /// The picture's size in pixels.
    pub size: Vec2,
    pub shapes: &'a OverlayShapes,
    /// The correspondences' picture ends, and their names.
    pub pins: &'a [(Vec2, String)],
    pub selected: Option<usize>,
    pub refused: Option<usize>,
    /// Which of the skeleton's joints ([`OverlayShapes::joints`]) is which body joint, for
    /// a click to pick, and the one picked.
    pub body: &'a [(BodyJoint, usize)],
    pub joint: Option<BodyJoint>,
    /// The picture's joints the template is posed to, for a drag to move.
    pub picture_joints: &'a [PictureJoint],
    /// What a press and a drag do, the strokes painted so far, and the parts drawn in
    /// front (their strokes drawn over the picture).
    pub tool: Tool,
    pub paint: &'a TexturePaint,
    pub parts: &'a [CharacterPart],
}

/// Where the picture is drawn in the widget: scaled to fit, centred.
#[derive(Clone, Copy, Debug)]
pub struct PictureFrame {
    origin: Pos2,
    scale: f32,
}

impl PictureFrame {
    pub fn within(rect: Rect, size: Vec2) -> PictureFrame {
        let scale = (rect.width() / size.x.max(1.0)).min(rect.height() / size.y.max(1.0));
        let drawn = egui::vec2(size.x, size.y) * scale;
        PictureFrame {
            origin: rect.center() - drawn / 2.0,
            scale,
        }
    }

    pub fn to_screen(&self, p: Vec2) -> Pos2 {
        self.origin + egui::vec2(p.x, p.y) * self.scale
    }

    pub fn to_picture(&self, p: Pos2) -> Vec2 {
        let d = (p - self.origin) / self.scale;
        Vec2::new(d.x, d.y)
    }
}

fn colour([r, g, b]: [u8; 3]) -> Color32 {
    Color32::from_rgb(r, g, b)
}

impl Overlay<'_> {
    /// Draws the overlay in the space `ui` has left and returns what the pointer did.
    pub fn show(&self, ui: &mut Ui) -> (PictureFrame, Vec<EditorAction>) {
        let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::click_and_drag());
        let frame = PictureFrame::within(response.rect, self.size);
        let actions = match self.tool {
            Tool::Correspondences => self.edit_correspondences(ui, &response, &frame),
            Tool::Paint | Tool::MarkPart(_) => paint_strokes(ui, &response, &frame),
            Tool::PickColour => response
                .interact_pointer_pos()
                .filter(|_| response.clicked())
                .map(|at| EditorAction::PickColour {
                    at: frame.to_picture(at),
                })
                .into_iter()
                .collect(),
        };
        let dragged: Option<PictureJoint> = ui.ctx().data(|d| d.get_temp(joint_drag(&response)));
        self.paint(&painter, &frame, dragged);
        (frame, actions)
    }

    /// What a press, a drag and a click do to the correspondences and the joints.
    fn edit_correspondences(
        &self,
        ui: &Ui,
        response: &egui::Response,
        frame: &PictureFrame,
    ) -> Vec<EditorAction> {
        let mut actions = Vec::new();
        // The correspondence a drag took, kept by egui while the drag lasts.
        let dragging_id = response.id.with("dragging");
        let nearest = |at: Pos2| {
            let pins = self.pins.iter().enumerate();
            picked(pins.map(|(i, (p, _))| (i, frame.to_screen(*p).distance(at))))
        };
        let joint_id = joint_drag(response);
        let pressed = ui.ctx().input(|i| i.pointer.press_origin());
        let pressed_joint = pressed.and_then(|at| {
            let joints = self.picture_joints.iter();
            picked(joints.map(|j| (*j, frame.to_screen(j.at).distance(at))))
        });
        if response.drag_started()
            && pressed.and_then(nearest).is_none()
            && let Some(joint) = pressed_joint
        {
            ui.ctx().data_mut(|d| d.insert_temp(joint_id, joint));
        }
        let dragged_joint: Option<PictureJoint> = ui.ctx().data(|d| d.get_temp(joint_id));
        if let Some(joint) = dragged_joint {
            let to = response
                .interact_pointer_pos()
                .map(|at| frame.to_picture(at));
            if response.drag_stopped() {
                ui.ctx().data_mut(|d| d.remove::<PictureJoint>(joint_id));
                actions.push(EditorAction::MoveJoint {
                    joint: joint.joint,
                    to: to.unwrap_or(joint.at),
                });
            } else if let Some(to) = to {
                let moved = PictureJoint { at: to, ..joint };
                ui.ctx().data_mut(|d| d.insert_temp(joint_id, moved));
            }
        }
        if response.drag_started()
            && let Some(index) = pressed.and_then(nearest)
        {
            // With Shift the drag takes the template's end, not the picture's.
            let template = ui.input(|i| i.modifiers.shift);
            ui.ctx()
                .data_mut(|d| d.insert_temp(dragging_id, (index, template)));
            actions.push(EditorAction::BeginDrag(index));
        }
        let dragging: Option<(usize, bool)> = ui.ctx().data(|d| d.get_temp(dragging_id));
        if let Some((index, template)) = dragging {
            if response.dragged()
                && response.drag_delta() != egui::Vec2::ZERO
                && let Some(at) = response.interact_pointer_pos()
            {
                let to = frame.to_picture(at);
                actions.push(match template {
                    true => EditorAction::SlideTemplate { index, to },
                    false => EditorAction::DragTo { index, to },
                });
            }
            if response.drag_stopped() {
                ui.ctx()
                    .data_mut(|d| d.remove::<(usize, bool)>(dragging_id));
                actions.push(EditorAction::EndDrag);
            }
        }
        if let Some(at) = response.interact_pointer_pos() {
            if response.double_clicked() {
                actions.push(EditorAction::Add {
                    at: frame.to_picture(at),
                });
            } else if response.clicked() {
                let pin = nearest(at);
                let joint = picked(self.body.iter().filter_map(|&(joint, j)| {
                    Some((
                        joint,
                        frame.to_screen(*self.shapes.joints.get(j)?).distance(at),
                    ))
                }));
                actions.push(match (pin, joint) {
                    (None, Some(joint)) => EditorAction::PickJoint(Some(joint)),
                    _ => EditorAction::Select(pin),
                });
            }
        }
        actions
    }

    /// Draws the overlay, the picture's joint being dragged (if any) where it is.
    fn paint(&self, painter: &egui::Painter, frame: &PictureFrame, dragged: Option<PictureJoint>) {
        let picture = Rect::from_min_max(frame.to_screen(Vec2::ZERO), frame.to_screen(self.size));
        painter.rect_filled(picture, 0.0, Color32::WHITE);
        if let Some(texture) = self.picture {
            // Faded toward white, so the lines read over any picture.
            let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
            painter.image(texture, picture, uv, Color32::from_white_alpha(120));
        }
        let screen =
            |points: &[Vec2]| -> Vec<Pos2> { points.iter().map(|&p| frame.to_screen(p)).collect() };
        let shapes = self.shapes;
        // The folded triangles as one plain mesh: they are often slivers, which egui's
        // feathered polygons draw as long spikes.
        let fold = colour(ORANGE).gamma_multiply(0.7);
        let mut folds = egui::Mesh::default();
        for triangle in &shapes.folded {
            let first = folds.vertices.len() as u32;
            for &corner in triangle {
                folds.colored_vertex(frame.to_screen(corner), fold);
            }
            folds.add_triangle(first, first + 1, first + 2);
        }
        painter.add(Shape::mesh(folds));
        // The character's loops, then those of each part drawn in front (§3), a segment at
        // a time: a loop that turns back on itself (a part's, where the template's limb is
        // cut from the body) would be drawn by egui's mitred path with a long spike.
        let closed = |points: &[Vec2], stroke: Stroke| {
            let on_screen = screen(points);
            let next = on_screen.iter().cycle().skip(1);
            for (&a, &b) in on_screen.iter().zip(next) {
                painter.line_segment([a, b], stroke);
            }
        };
        for (contour, silhouette) in shapes.loops() {
            closed(contour, Stroke::new(2.0, colour(YELLOW)));
            closed(silhouette, Stroke::new(1.5, colour(BLUE)));
        }
        let joints = screen(&shapes.joints);
        for &(parent, child) in &shapes.bones {
            painter.line_segment(
                [joints[parent], joints[child]],
                Stroke::new(1.5, colour(GREEN)),
            );
        }
        for &joint in &joints {
            painter.circle_filled(joint, 2.5, colour(GREEN));
        }
        for joint in self.picture_joints {
            let joint = dragged.filter(|d| d.joint == joint.joint).unwrap_or(*joint);
            let fill = joint.confidence.map_or(Color32::WHITE, |sure| {
                let sure = sure.clamp(0.0, 1.0);
                let mix = |unsure: u8, certain: u8| {
                    (f32::from(unsure) + (f32::from(certain) - f32::from(unsure)) * sure) as u8
                };
                Color32::from_rgb(mix(240, 40), mix(140, 190), mix(20, 60))
            });
            let at = frame.to_screen(joint.at);
            painter.circle_filled(at, 4.0, fill);
            painter.circle_stroke(at, 4.0, Stroke::new(1.5, Color32::from_gray(40)));
        }
        let marks = self.parts.iter().flat_map(|part| &part.strokes.0);
        for stroke in self.paint.0.iter().chain(marks) {
            draw_stroke(painter, frame, stroke);
        }
        let picked = self
            .body
            .iter()
            .find(|&&(joint, _)| Some(joint) == self.joint)
            .and_then(|&(_, j)| joints.get(j));
        if let Some(&at) = picked {
            painter.circle_stroke(at, 7.0, Stroke::new(2.0, colour(GREEN)));
        }
        // Labels go out from the character's middle (two close pins, the sides of the neck,
        // name themselves apart), unless that would leave the picture: then inwards.
        let (lo, hi) = shapes
            .contour
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.x), hi.max(p.x))
            });
        let middle = (lo + hi) / 2.0;
        let shown = Rect::from_min_max(frame.to_screen(Vec2::ZERO), frame.to_screen(self.size));
        for (i, (p, label)) in self.pins.iter().enumerate() {
            let at = frame.to_screen(*p);
            let red = if self.refused == Some(i) {
                Color32::from_rgb(120, 0, 0)
            } else {
                colour(RED)
            };
            painter.circle_filled(at, 4.5, red);
            let selected = self.selected == Some(i);
            if selected {
                painter.circle_stroke(at, 8.0, Stroke::new(2.0, red));
            }
            // Landmarks are named; the many pairs across the limbs only when selected.
            if !selected && label.contains(',') {
                continue;
            }
            let galley = painter.layout_no_wrap(label.clone(), FontId::proportional(11.0), red);
            let width = galley.size().x;
            let left_of = |side: f32| {
                if side < 0.0 {
                    at.x - 7.0 - width
                } else {
                    at.x + 7.0
                }
            };
            let outwards = if p.x < middle { -1.0 } else { 1.0 };
            let fits = |side| (shown.left()..=shown.right() - width).contains(&left_of(side));
            let side = if fits(outwards) { outwards } else { -outwards };
            let corner = Pos2::new(left_of(side), at.y - 4.0 - galley.size().y);
            painter.galley(corner, galley, red);
        }
    }
}

/// Where egui keeps the picture's joint a drag took, and where it has been taken.
fn joint_drag(response: &egui::Response) -> egui::Id {
    response.id.with("dragged joint")
}

/// A stroke of the brush in its colour: a disc at each of its points, joined.
fn draw_stroke(painter: &egui::Painter, frame: &PictureFrame, stroke: &BrushStroke) {
    let [r, g, b, a] = stroke.colour;
    let ink = Color32::from_rgba_unmultiplied(r, g, b, a);
    let width = stroke.radius * frame.scale;
    let path: Vec<Pos2> = stroke.points.iter().map(|&p| frame.to_screen(p)).collect();
    for &at in &path {
        painter.circle_filled(at, width, ink);
    }
    for pair in path.windows(2) {
        painter.line_segment([pair[0], pair[1]], Stroke::new(2.0 * width, ink));
    }
}

/// A drag's stroke of the brush: begun where it was pressed, taken on with the pointer and
/// ended where it is let go; a click is a dab.
fn paint_strokes(ui: &Ui, response: &egui::Response, frame: &PictureFrame) -> Vec<EditorAction> {
    let mut actions = Vec::new();
    if response.drag_started()
        && let Some(at) = ui.ctx().input(|i| i.pointer.press_origin())
    {
        actions.push(EditorAction::BeginStroke {
            at: frame.to_picture(at),
        });
    }
    if response.dragged()
        && response.drag_delta() != egui::Vec2::ZERO
        && let Some(at) = response.interact_pointer_pos()
    {
        actions.push(EditorAction::StrokeTo {
            at: frame.to_picture(at),
        });
    }
    if response.drag_stopped() {
        actions.push(EditorAction::EndStroke);
    }
    if response.clicked()
        && let Some(at) = response.interact_pointer_pos()
    {
        actions.extend([
            EditorAction::BeginStroke {
                at: frame.to_picture(at),
            },
            EditorAction::EndStroke,
        ]);
    }
    actions
}
