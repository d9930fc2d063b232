//! Parts drawn in front of the body (§3: "if occlusion occurs between some different parts,
//! the user needs to provide the contour of each part separately"). An arm across the chest
//! lies inside the character's outline, so the outline says nothing of its shape: fitted to
//! the outline alone, the arm keeps the template's width wherever the pose puts it. Each such
//! part is given its own coverage (a second mask, or one painted with a brush) and gets its
//! own contour loop, and its own silhouette loop: the outer boundary of the projection of its
//! limb's triangles alone. Its silhouette vertices are pinned to its contour in the same skin
//! fit as the outline's (§4.2), so the body and the part are fitted together and stay joined
//! where they meet.
//!
//! A part has no correspondences of its own: the posed template already puts it where it is
//! drawn, so its loop is laid on its contour at the offset along the contour that moves its
//! vertices least, spread between as the fit's spacing says (§4.1).
//!
//! The pose (§3) turns joints in the picture plane, so an arm turned across the belly keeps
//! the depth it had beside the body, which is inside the belly: once fitted (after the
//! thickness stage, which can thicken the belly past it), `bring_forward` shears the limb
//! toward the viewer, from nothing at its first joint to enough at its second for the rest
//! of it to lie in front of the body, as it is drawn.

use super::body::humanoid::{BodyJoint, Limb};
use super::body::{Body, Region};
use super::contour::{ContourError, ContourLoop, DEFAULT_SPACING, contour_loop};
use super::correspond::LoopPair;
use super::deform::silhouette::{SilhouetteSpacing, fit_silhouette};
use super::mask::CoverageMask;
use super::silhouette::{SilhouetteError, SilhouetteLoop, silhouette_loop};
use super::template::{TemplateModel, TriMesh};
use super::texture::paint::BrushStroke;
use super::view::FittingView;
use bevy::math::Vec2;
use thiserror::Error;

/// A limb drawn in front of the body, and where the picture shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct OccludingPart {
    pub limb: Limb,
    /// The part's coverage of the picture; only what lies inside the character's own
    /// coverage counts, so a brush may stray past the outline.
    pub mask: CoverageMask,
}

impl OccludingPart {
    /// A part marked by brush `strokes` (their colours aside) on a `width` × `height`
    /// picture, over what `mask` (of the same size) covers, if one is given: what a person
    /// paints over an arm to mark it, or to mend a mask that misses some of it.
    pub fn marked(
        limb: Limb,
        (width, height): (u32, u32),
        mask: Option<&CoverageMask>,
        strokes: &[BrushStroke],
    ) -> Self {
        let mut values = match mask {
            Some(mask) => mask.values().to_vec(),
            None => vec![0.0f32; (width * height) as usize],
        };
        for cover in strokes
            .iter()
            .filter_map(|s| s.cover((width, height), Vec2::ZERO))
        {
            for (x, y, amount) in cover.pixels() {
                let at = (y * width + x) as usize;
                values[at] = values[at].max(amount);
            }
        }
        OccludingPart {
            limb,
            mask: CoverageMask::from_values(width, height, values),
        }
    }
}

/// How a part was fitted: its two loops, and where its silhouette vertices went.
#[derive(Clone, Debug, PartialEq)]
pub struct FittedPart {
    pub limb: Limb,
    pub contour: ContourLoop,
    pub silhouette: SilhouetteLoop,
    /// The silhouette vertices' places on the part's contour (pixels), in silhouette order.
    pub targets: Vec<Vec2>,
}

/// Why a part could not be fitted.
#[derive(Debug, Error, PartialEq)]
pub enum PartError {
    #[error(
        "the part marked as the {} has no pixels inside the character: paint it over the character, or drop it",
        .0.describe()
    )]
    Unmarked(Limb),
    #[error(
        "the {} cannot be marked as a part in front: it is what the limbs hang from; mark an arm, a leg or the head",
        .0.describe()
    )]
    Trunk(Limb),
    #[error(
        "the template has no {} (no vertex is weighted to its joints); mark another part",
        .0.describe()
    )]
    NotInTemplate(Limb),
    #[error("the template's {} has no outline in the fitting view: {}", .0.describe(), .1)]
    Outline(Limb, SilhouetteError),
    #[error("the part marked as the {} is more than once in the request", .0.describe())]
    Twice(Limb),
}

/// The silhouette loop of the triangles of `mesh` whose corners all hang from `region`
/// (`regions`: each vertex's), in `view`.
fn region_silhouette(
    mesh: &TriMesh,
    regions: &[Region],
    region: Region,
    view: &FittingView,
) -> Option<Result<SilhouetteLoop, SilhouetteError>> {
    let triangles: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&v| regions[v as usize] == region))
        .copied()
        .collect();
    if triangles.is_empty() {
        return None;
    }
    let part = TriMesh {
        positions: mesh.positions.clone(),
        triangles,
        bridges: Vec::new(),
    };
    Some(silhouette_loop(&part, view))
}

/// The part's coverage where it lies inside the character's.
fn inside_character(part: &CoverageMask, character: &CoverageMask) -> CoverageMask {
    let values = (0..part.height as i64)
        .flat_map(|y| (0..part.width as i64).map(move |x| (x, y)))
        .map(|(x, y)| part.get(x, y).min(character.get(x, y)))
        .collect();
    CoverageMask::from_values(part.width, part.height, values)
}

/// The largest number of a part's silhouette vertices the offset search compares: enough
/// to place a loop of thousands to within a contour step.
const COMPARED: usize = 128;

/// Fits `part` (whose limb hangs from `region` of `regions`) of the posed template `mesh`
/// seen through `view`, inside the `character`'s coverage.
pub(crate) fn fit_part(
    part: &OccludingPart,
    character: &CoverageMask,
    (mesh, regions, region): (&TriMesh, &[Region], Region),
    view: &FittingView,
    spacing: SilhouetteSpacing,
) -> Result<FittedPart, PartError> {
    let limb = part.limb;
    let contour = match contour_loop(&inside_character(&part.mask, character), DEFAULT_SPACING) {
        Ok(contour) => contour,
        Err(ContourError::Empty) => return Err(PartError::Unmarked(limb)),
        // A part covering the whole picture covers the whole character: its outline is
        // the character's.
        Err(_) => {
            contour_loop(character, DEFAULT_SPACING).map_err(|_| PartError::Unmarked(limb))?
        }
    };
    let silhouette = region_silhouette(mesh, regions, region, view)
        .ok_or(PartError::NotInTemplate(limb))?
        .map_err(|e| PartError::Outline(limb, e))?;
    let outline: Vec<Vec2> = silhouette
        .vertices
        .iter()
        .map(|&v| view.project_xy(mesh.positions[v as usize]))
        .collect();
    let first = LoopPair {
        silhouette: 0,
        contour: 0.0,
    };
    let from_start = fit_silhouette(&outline, &[first], &contour, spacing);
    let offset = nearest_offset(&outline, &from_start, &contour);
    let arcs: Vec<f32> = from_start.iter().map(|&s| s + offset).collect();
    Ok(FittedPart {
        limb,
        targets: contour.points_at(&arcs),
        contour,
        silhouette,
    })
}

/// The offset along `contour` (one of its points' arc lengths) that, added to every
/// vertex's arc length `arcs`, moves the vertices (at `outline`) least: the sum of squared
/// distances, over up to [`COMPARED`] vertices spread round the loop.
fn nearest_offset(outline: &[Vec2], arcs: &[f32], contour: &ContourLoop) -> f32 {
    let step = outline.len().div_ceil(COMPARED).max(1);
    let compared: Vec<usize> = (0..outline.len()).step_by(step).collect();
    let offsets = contour.arc_lengths();
    let cost = |offset: f32| -> f32 {
        let shifted: Vec<f32> = compared.iter().map(|&k| arcs[k] + offset).collect();
        contour
            .points_at(&shifted)
            .iter()
            .zip(&compared)
            .map(|(p, &k)| p.distance_squared(outline[k]))
            .sum()
    };
    offsets
        .iter()
        .map(|&offset| (offset, cost(offset)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0.0, |(offset, _)| offset)
}

/// The first two joints of `limb` (where it leaves the body, and its middle), if it has them.
fn limb_start(limb: Limb) -> Option<[BodyJoint; 2]> {
    match limb {
        Limb::Torso => None,
        Limb::Head => Some([BodyJoint::Neck, BodyJoint::Head]),
        Limb::Arm(side) => Some([BodyJoint::UpperArm(side), BodyJoint::LowerArm(side)]),
        Limb::Leg(side) => Some([BodyJoint::UpperLeg(side), BodyJoint::LowerLeg(side)]),
    }
}

/// Brings each of `limbs` of `template` (a fitted character, whose body is `body` and whose vertices
/// hang from `regions`) toward the viewer (+z, the fitting view's depth), so that beyond its
/// second joint it lies in front of the rest of the body wherever the view sees the two
/// overlap. Between its first two joints the shift grows from nothing along the bone, so
/// the limb stays joined to the body, and its joints move with it.
pub(crate) fn bring_forward(
    template: &mut TemplateModel,
    body: &Body,
    regions: &[Region],
    limbs: &[Limb],
) {
    let humanoid = body.humanoid();
    let Some(skeleton) = template.skeleton.as_mut() else {
        return;
    };
    if limbs.is_empty() {
        return;
    }
    let mesh = &mut template.mesh;
    let (lo, hi) = mesh.bounds();
    // A grid of the body's front surface, a hundredth of the body's height a cell.
    let cell = ((hi.y - lo.y) / 100.0).max(f32::MIN_POSITIVE);
    let key = |p: bevy::math::Vec3| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let joint_limbs = humanoid.joint_limbs(skeleton);
    for &limb in limbs {
        let region = body.limb_region(limb);
        let Some(joints) = limb_start(limb) else {
            continue;
        };
        let [Some(first), Some(second)] = joints.map(|j| humanoid.get(j)) else {
            continue;
        };
        let [a, b] = [first, second].map(|j| skeleton.joints[j].rest.w_axis.truncate());
        let bone = (b - a).truncate();
        // How far along the bone's first length a point lies, 0 to 1.
        let along = |p: bevy::math::Vec3| {
            ((p - a).truncate().dot(bone) / bone.length_squared().max(f32::MIN_POSITIVE))
                .clamp(0.0, 1.0)
        };
        let mut front: std::collections::HashMap<(i64, i64), f32> = Default::default();
        for (p, _) in mesh
            .positions
            .iter()
            .zip(regions)
            .filter(|(_, r)| **r != region)
        {
            let z = front.entry(key(*p)).or_insert(f32::NEG_INFINITY);
            *z = z.max(p.z);
        }
        // The limb beyond its middle joint, in front of the body's front where they overlap,
        // and a cell more.
        let shift = mesh
            .positions
            .iter()
            .zip(regions)
            .filter(|&(p, &r)| r == region && along(*p) >= 1.0)
            .filter_map(|(p, _)| front.get(&key(*p)).map(|&z| z - p.z))
            .fold(0.0f32, f32::max);
        if shift <= 0.0 {
            continue;
        }
        let shift = shift + cell;
        for (p, _) in mesh
            .positions
            .iter_mut()
            .zip(regions)
            .filter(|(_, r)| **r == region)
        {
            p.z += shift * along(*p);
        }
        for (joint, _) in skeleton
            .joints
            .iter_mut()
            .zip(&joint_limbs)
            .filter(|(_, l)| **l == limb)
        {
            let at = joint.rest.w_axis.truncate();
            joint.rest.w_axis.z += shift * along(at);
        }
    }
}

/// The parts' silhouette vertices that the skin fit pins besides the outline's, each
/// once: a vertex both on the outline and on a part's loop follows the outline.
#[derive(Clone, Debug, Default)]
pub(crate) struct PartPins {
    pub vertices: Vec<u32>,
    /// Their places before the fit and on their part's contour (pixels).
    pub before: Vec<Vec2>,
    pub targets: Vec<Vec2>,
}

impl PartPins {
    /// The pins of `parts`, with `outline` (the silhouette vertices) pinned already and
    /// the template's vertices at `projected` in the view.
    pub fn new(parts: &[FittedPart], outline: &[u32], projected: &[Vec2]) -> PartPins {
        let mut pinned: std::collections::HashSet<u32> = outline.iter().copied().collect();
        let mut pins = PartPins::default();
        for part in parts {
            for (&v, &target) in part.silhouette.vertices.iter().zip(&part.targets) {
                if pinned.insert(v) {
                    pins.vertices.push(v);
                    pins.before.push(projected[v as usize]);
                    pins.targets.push(target);
                }
            }
        }
        pins
    }

    /// `first` (the outline's), then these pins' `second`: the order the skin system pins
    /// them in.
    pub fn after<T: Copy>(first: &[T], second: &[T]) -> Vec<T> {
        first.iter().chain(second).copied().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square loop of `side` pixels at `corner`, counter-clockwise on screen, sampled
    /// every pixel.
    fn square(corner: Vec2, side: f32) -> ContourLoop {
        let corners = [
            corner,
            corner + Vec2::new(0.0, side),
            corner + Vec2::new(side, side),
            corner + Vec2::new(side, 0.0),
        ];
        ContourLoop {
            points: corners.to_vec(),
        }
        .resampled(1.0)
    }

    #[test]
    fn a_loop_is_laid_where_it_lies_on_its_contour() {
        let contour = square(Vec2::ZERO, 40.0);
        // The same square, starting a third of the way round, a little inset.
        let start = contour.perimeter() / 3.0;
        let arcs: Vec<f32> = (0..80).map(|k| start + k as f32 * 2.0).collect();
        let outline: Vec<Vec2> = contour
            .points_at(&arcs)
            .iter()
            .map(|&p| p + (Vec2::splat(20.0) - p) * 0.05)
            .collect();
        let from_zero: Vec<f32> = (0..80).map(|k| k as f32 * 2.0).collect();
        let offset = nearest_offset(&outline, &from_zero, &contour);
        assert!(
            (offset - start).abs() <= 1.0,
            "offset {offset}, drawn at {start}"
        );
    }

    #[test]
    fn a_vertex_on_the_outline_is_pinned_once() {
        let part = FittedPart {
            limb: Limb::Head,
            contour: square(Vec2::ZERO, 4.0),
            silhouette: SilhouetteLoop {
                vertices: vec![1, 2, 3],
            },
            targets: vec![Vec2::X, Vec2::Y, Vec2::ONE],
        };
        let projected = vec![Vec2::ZERO; 4];
        let pins = PartPins::new(&[part.clone(), part], &[0, 2], &projected);
        assert_eq!(pins.vertices, vec![1, 3]);
        assert_eq!(pins.targets, vec![Vec2::X, Vec2::ONE]);
    }
}
