//! Correspondences S′ (§4.1): pairs of a silhouette vertex and a point on the contour loop,
//! placed from what the user gave (vertices or landmarks, [`pairs_from_correspondences`]) or
//! from the picture's annotated joints ([`pairs_from_joints`]), and the checks that make a set
//! of them usable ([`validate`]).
//!
//! Both loops run counter-clockwise on screen, so a valid set visits the silhouette and the
//! contour in the same cyclic order.

use super::annotation::BodyPoints;
use super::contour::ContourLoop;
use super::landmark::{Landmark, OutlinePlace, find_places, uncrossed};
use super::request::{Correspondence, TemplatePoint};
use super::silhouette::SilhouetteLoop;
use bevy::math::Vec2;
use std::collections::HashMap;
use thiserror::Error;

/// Where the places a body's joints mark (landmarks, the sides of each limb) lie on the
/// template's outline: each place's position in the silhouette loop.
pub type TemplatePlaces = HashMap<OutlinePlace, usize>;

/// One correspondence placed on both loops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopPair {
    /// Position in the silhouette loop (an index into [`SilhouetteLoop::vertices`]).
    pub silhouette: usize,
    /// Arc length along the contour loop from its first point (pixels).
    pub contour: f32,
}

/// Why a set of correspondences cannot be used.
#[derive(Debug, Error, PartialEq)]
pub enum CorrespondenceError {
    #[error(
        "{count} correspondence(s) given; at least 3 are needed to place the silhouette on the contour"
    )]
    TooFew { count: usize },
    #[error(
        "correspondences {first} and {second} both pin silhouette vertex {vertex}; move one of them to another vertex"
    )]
    SameVertex {
        vertex: u32,
        first: usize,
        second: usize,
    },
    #[error(
        "correspondences cross: {first} and {second} come in one order along the template's outline and in the other along the picture's; reorder them so both run the same way round"
    )]
    Crossing { first: usize, second: usize },
    #[error(
        "correspondence {index}: vertex {vertex} is not on the template's silhouette in this view; pick a vertex on the outline"
    )]
    NotOnSilhouette { index: usize, vertex: u32 },
    #[error(
        "landmark `{}` could not be found on the template's silhouette; use a vertex correspondence instead",
        .0.name()
    )]
    LandmarkNotFound(Landmark),
    #[error("correspondence {index} names silhouette position {position}, past the loop's {len}")]
    OutOfRange {
        index: usize,
        position: usize,
        len: usize,
    },
}

/// The correspondences given by hand, placed on both loops: a vertex where it is on the
/// silhouette, a landmark where the template's joints mark it (`places`).
pub fn pairs_from_correspondences(
    correspondences: &[Correspondence],
    silhouette: &SilhouetteLoop,
    places: &TemplatePlaces,
    contour: &ContourLoop,
) -> Result<Vec<LoopPair>, CorrespondenceError> {
    correspondences
        .iter()
        .enumerate()
        .map(|(index, c)| {
            let position = match c.template {
                TemplatePoint::Vertex(vertex) => silhouette
                    .vertices
                    .iter()
                    .position(|&v| v == vertex)
                    .ok_or(CorrespondenceError::NotOnSilhouette { index, vertex })?,
                TemplatePoint::Landmark(landmark) => *places
                    .get(&OutlinePlace::Landmark(landmark))
                    .ok_or(CorrespondenceError::LandmarkNotFound(landmark))?,
            };
            Ok(LoopPair {
                silhouette: position,
                contour: contour.arc_position(c.picture),
            })
        })
        .collect()
}

/// `correspondences` with each vertex that is not on the silhouette carried to the silhouette
/// vertex nearest it in the view (`outline` holds the silhouette vertices' places, and
/// `place` gives any vertex's); one carried where another correspondence pins that vertex
/// is dropped. Landmarks stay as they are.
pub fn carried_onto_outline(
    correspondences: &[Correspondence],
    silhouette: &SilhouetteLoop,
    outline: &[Vec2],
    place: impl Fn(u32) -> Vec2,
) -> Vec<Correspondence> {
    let on_outline: HashMap<u32, usize> = silhouette
        .vertices
        .iter()
        .enumerate()
        .map(|(i, &v)| (v, i))
        .collect();
    let pinned: Vec<u32> = correspondences
        .iter()
        .filter_map(|c| match c.template {
            TemplatePoint::Vertex(v) if on_outline.contains_key(&v) => Some(v),
            _ => None,
        })
        .collect();
    let mut carried_to = Vec::new();
    correspondences
        .iter()
        .filter_map(|c| {
            let TemplatePoint::Vertex(vertex) = c.template else {
                return Some(*c);
            };
            if on_outline.contains_key(&vertex) {
                return Some(*c);
            }
            let at = place(vertex);
            let nearest = (0..outline.len())
                .min_by(|&a, &b| outline[a].distance(at).total_cmp(&outline[b].distance(at)))?;
            let to = silhouette.vertices[nearest];
            if pinned.contains(&to) || carried_to.contains(&to) {
                return None;
            }
            carried_to.push(to);
            Some(Correspondence::vertex(to, c.picture))
        })
        .collect()
}

/// Correspondences from the picture's annotated `joints`: every place found both on the
/// template's outline (`places`) and on the picture's contour, less any that would cross
/// the others.
pub fn pairs_from_joints(
    places: &TemplatePlaces,
    contour: &ContourLoop,
    joints: &BodyPoints,
) -> Vec<LoopPair> {
    let arc = contour.arc_lengths();
    let picture_places = find_places(&contour.points, joints);
    let mut pairs: Vec<LoopPair> = picture_places
        .into_iter()
        .filter_map(|(place, i)| {
            Some(LoopPair {
                silhouette: *places.get(&place)?,
                contour: arc[i],
            })
        })
        .collect();
    pairs.sort_by_key(|p| p.silhouette);
    pairs.dedup_by_key(|p| p.silhouette);
    let loop_positions: Vec<(usize, f32)> =
        pairs.iter().map(|p| (p.silhouette, p.contour)).collect();
    uncrossed(&loop_positions, contour.perimeter())
        .into_iter()
        .map(|k| pairs[k])
        .collect()
}

/// Checks `pairs` against the loops and returns them sorted along the silhouette loop.
/// Errors name correspondences by their index in `pairs`.
pub fn validate(
    pairs: &[LoopPair],
    silhouette: &SilhouetteLoop,
    contour: &ContourLoop,
) -> Result<Vec<LoopPair>, CorrespondenceError> {
    if pairs.len() < 3 {
        return Err(CorrespondenceError::TooFew { count: pairs.len() });
    }
    let len = silhouette.vertices.len();
    if let Some((index, pair)) = pairs.iter().enumerate().find(|(_, p)| p.silhouette >= len) {
        return Err(CorrespondenceError::OutOfRange {
            index,
            position: pair.silhouette,
            len,
        });
    }
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    order.sort_by_key(|&i| pairs[i].silhouette);
    for w in order.windows(2) {
        if pairs[w[0]].silhouette == pairs[w[1]].silhouette {
            return Err(CorrespondenceError::SameVertex {
                vertex: silhouette.vertices[pairs[w[0]].silhouette],
                first: w[0].min(w[1]),
                second: w[0].max(w[1]),
            });
        }
    }
    // Going round the silhouette from the first pair, the contour positions must also go
    // round once, each further along than the last.
    let perimeter = contour.perimeter();
    let start = pairs[order[0]].contour;
    let offset = |i: usize| (pairs[i].contour - start).rem_euclid(perimeter);
    for w in order.windows(2).skip(1) {
        if offset(w[1]) <= offset(w[0]) {
            return Err(CorrespondenceError::Crossing {
                first: w[0],
                second: w[1],
            });
        }
    }
    if let [first, second, ..] = order[..]
        && offset(second) == 0.0
    {
        return Err(CorrespondenceError::Crossing { first, second });
    }
    Ok(order.into_iter().map(|i| pairs[i]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Vec2;

    fn loops() -> (SilhouetteLoop, ContourLoop) {
        let silhouette = SilhouetteLoop {
            vertices: (100..120).collect(),
        };
        let contour = ContourLoop {
            points: (0..100)
                .map(|i| {
                    let a = -(i as f32) / 100.0 * std::f32::consts::TAU;
                    Vec2::new(a.cos(), a.sin()) * 50.0
                })
                .collect(),
        };
        (silhouette, contour)
    }

    fn pair(silhouette: usize, contour: f32) -> LoopPair {
        LoopPair {
            silhouette,
            contour,
        }
    }

    #[test]
    fn a_valid_set_comes_back_sorted_along_the_silhouette() {
        let (s, c) = loops();
        // The same cyclic order, starting anywhere on the contour.
        let pairs = [pair(12, 10.0), pair(2, 250.0), pair(7, 300.0)];
        let sorted = validate(&pairs, &s, &c).unwrap();
        assert_eq!(
            sorted.iter().map(|p| p.silhouette).collect::<Vec<_>>(),
            [2, 7, 12]
        );
    }

    #[test]
    fn bad_sets_are_refused_with_the_offending_correspondences() {
        let (s, c) = loops();
        assert_eq!(
            validate(&[pair(1, 0.0), pair(2, 5.0)], &s, &c),
            Err(CorrespondenceError::TooFew { count: 2 })
        );
        assert_eq!(
            validate(&[pair(1, 0.0), pair(5, 5.0), pair(1, 9.0)], &s, &c),
            Err(CorrespondenceError::SameVertex {
                vertex: 101,
                first: 0,
                second: 2
            })
        );
        let crossed = validate(&[pair(1, 0.0), pair(5, 50.0), pair(9, 20.0)], &s, &c);
        assert_eq!(
            crossed,
            Err(CorrespondenceError::Crossing {
                first: 1,
                second: 2
            })
        );
        assert!(matches!(
            validate(&[pair(1, 0.0), pair(5, 50.0), pair(40, 20.0)], &s, &c),
            Err(CorrespondenceError::OutOfRange { index: 2, .. })
        ));
    }
}
