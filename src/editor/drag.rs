//! What a drag of a correspondence slides along and snaps to: the silhouette as the fit
//! placed it when the drag began, and the landmarks near the pointer, on the template (its
//! joints' places on the outline) and in the picture (its joints' places on the contour).

use crate::core::{
    Correspondence, TemplatePoint,
    job::FinishedJob,
    landmark::{OutlinePlace, find_places},
};
use bevy::math::Vec2;

/// How near (picture pixels) a dragged end must come to a landmark to snap to it.
pub const SNAP_PIXELS: f32 = 6.0;

/// What a drag slides along and snaps to, as the fit was when the drag began (the fit
/// follows each step; what the pointer points at should not). The landmarks the dragged
/// correspondence began on are left out: a drag off a landmark is not held on it.
pub(crate) struct DragStart {
    /// Each silhouette vertex and where the fit put it in the picture.
    outline: Vec<(u32, Vec2)>,
    /// The template's landmarks: their silhouette vertices.
    template_landmarks: Vec<u32>,
    /// The places on the contour the picture's joints mark as landmarks, where it has joints.
    picture_landmarks: Vec<Vec2>,
}

impl DragStart {
    /// The drag of `dragged`, in the fit of `job`.
    pub(crate) fn of(job: &FinishedJob, dragged: Option<&Correspondence>) -> DragStart {
        let fitted = job.fitted();
        let silhouette = &fitted.silhouette.vertices;
        let template_landmarks = job
            .session
            .places()
            .iter()
            .filter(|(place, _)| matches!(place, OutlinePlace::Landmark(_)))
            .filter_map(|(_, &position)| silhouette.get(position).copied())
            .filter(|&v| dragged.is_none_or(|c| c.template != TemplatePoint::Vertex(v)))
            .collect();
        let contour = &fitted.contour.points;
        let picture_landmarks = job
            .joints
            .as_ref()
            .map(|joints| find_places(contour, joints))
            .unwrap_or_default()
            .into_iter()
            .filter(|(place, _)| matches!(place, OutlinePlace::Landmark(_)))
            .map(|(_, i)| contour[i])
            .filter(|p| dragged.is_none_or(|c| c.picture.distance(*p) > SNAP_PIXELS))
            .collect();
        DragStart {
            outline: silhouette
                .iter()
                .copied()
                .zip(fitted.silhouette_targets.iter().copied())
                .collect(),
            template_landmarks,
            picture_landmarks,
        }
    }

    /// The picture landmark within [`SNAP_PIXELS`] of `to`, if any.
    pub(crate) fn picture_landmark(&self, to: Vec2) -> Option<Vec2> {
        nearest(self.picture_landmarks.iter().map(|&p| (p, p)), to)
            .filter(|&(_, d)| d <= SNAP_PIXELS)
            .map(|(p, _)| p)
    }

    /// The silhouette vertex that was placed nearest `to`, or a landmark's within
    /// [`SNAP_PIXELS`] of it.
    pub(crate) fn template_vertex(&self, to: Vec2) -> Option<u32> {
        let placed = |v: &u32| self.outline.iter().find(|(w, _)| w == v).map(|&(_, p)| p);
        let landmarks = self
            .template_landmarks
            .iter()
            .filter_map(|v| Some((*v, placed(v)?)));
        nearest(landmarks, to)
            .filter(|&(_, d)| d <= SNAP_PIXELS)
            .or_else(|| nearest(self.outline.iter().copied(), to))
            .map(|(v, _)| v)
    }
}

/// The item placed nearest `to`, and how far it is.
fn nearest<T>(placed: impl Iterator<Item = (T, Vec2)>, to: Vec2) -> Option<(T, f32)> {
    placed
        .map(|(item, at)| (item, at.distance(to)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}
