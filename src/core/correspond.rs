//! Correspondences S′ (§4.1): pairs of a silhouette vertex and a point on the contour loop,
//! and the checks that make a set of them usable.
//!
//! Both loops run counter-clockwise on screen, so a valid set visits the silhouette and the
//! contour in the same cyclic order.

use super::contour::ContourLoop;
use super::silhouette::SilhouetteLoop;
use thiserror::Error;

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
    #[error("correspondence {index} names silhouette position {position}, past the loop's {len}")]
    OutOfRange {
        index: usize,
        position: usize,
        len: usize,
    },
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
