//! Dragging a correspondence: a fit session re-solves its factored system, so a moved
//! correspondence lands where it was dragged, the fit stays as good as a new one, and a
//! drag that would make the correspondences cross changes nothing; settled, the fit is a
//! first fit's of the same correspondences, bit for bit.

use crate::common::{AnnotatedRequest, annotated_request, asset_dir, load, output_dir};
use bevy::math::Vec2;
use bevy_picture_character::{
    core::{
        Correspondence, FitError, FitOptions, FitRequest, FitSession, FittedCharacter, Refit,
        correspond::CorrespondenceError, fit, metrics::FitFigures, overlay::draw_overlay,
    },
    defaults::paths,
};

/// Every vertex where the fit put it in the picture (pixels).
fn fitted_in_picture(fitted: &FittedCharacter) -> Vec<Vec2> {
    fitted.view.project_all_xy(&fitted.model.mesh.positions)
}

fn largest_distance(a: &[Vec2], b: &[Vec2]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(p, q)| p.distance(*q))
        .fold(0.0, f32::max)
}

/// The head top's correspondence (the one nearest the picture's top) of `fitted`: its index,
/// where it is, and a place 12 px along the contour from there (over the head, away from its
/// neighbours).
fn head_top_moved(fitted: &FittedCharacter) -> (usize, Vec2, Vec2) {
    let (index, &(_, at)) = fitted
        .pinned
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.y.total_cmp(&b.1.1.y))
        .unwrap();
    let contour = &fitted.contour;
    (index, at, contour.point_at(contour.arc_position(at) + 12.0))
}

#[test]
fn a_dragged_correspondence_is_refitted_by_re_solving() {
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let AnnotatedRequest {
        picture,
        joints,
        request,
    } = annotated_request(
        &mannequin,
        &asset_dir().join(paths::CHARACTERS[1]),
        FitOptions::default(),
    );
    let mut session = FitSession::start(&request).unwrap();
    let started = session.fitted().clone();
    let figures =
        |fitted: &FittedCharacter| FitFigures::measure(fitted, &request.mask, Some(&joints));
    let before = figures(&started);

    let (index, at, dragged_to) = head_top_moved(&started);
    let contour = &started.contour;
    let dragged = session.drag(index, dragged_to).unwrap().clone();
    let after = figures(&dragged);
    eprintln!(
        "drag of correspondence {index} by {:.1} px: {:?}; IoU {:.4} → {:.4}, folded {:.2}% → {:.2}%",
        at.distance(dragged_to),
        dragged.timings,
        before.iou,
        after.iou,
        before.folded_fraction * 100.0,
        after.folded_fraction * 100.0
    );
    draw_overlay(&picture, &dragged, Some(&joints))
        .save(output_dir().join("drag_step_forward.png"))
        .unwrap();

    // Every correspondence's vertex is where it is asked to be: the dragged one where it was
    // dragged, the others where they were.
    let moved = fitted_in_picture(&dragged);
    for (k, &(v, p)) in started.pinned.iter().enumerate() {
        let wanted = if k == index { dragged_to } else { p };
        assert!(
            moved[v as usize].distance(wanted) < 0.5,
            "correspondence {k}'s vertex is at {}, not {wanted}",
            moved[v as usize]
        );
    }
    // As good a fit as the first, and as a new fit with the correspondences where the drag
    // left them.
    let refit = fit(&FitRequest {
        correspondences: dragged.pinned_correspondences(),
        ..request.clone()
    })
    .unwrap();
    let fresh = figures(&refit);
    eprintln!(
        "a new fit with the dragged correspondences: IoU {:.4}, folded {:.2}%",
        fresh.iou,
        fresh.folded_fraction * 100.0
    );
    assert!(after.iou > before.iou - 0.005 && after.iou > fresh.iou - 0.005);
    assert!(after.folded_fraction <= 0.02);
    // The skin inside the outline followed the drag, not only the silhouette.
    let first = fitted_in_picture(&started);
    let on_silhouette: std::collections::HashSet<u32> =
        started.silhouette.vertices.iter().copied().collect();
    let followed = (0..moved.len() as u32)
        .filter(|v| !on_silhouette.contains(v))
        .map(|v| moved[v as usize].distance(first[v as usize]))
        .fold(0.0, f32::max);
    assert!(
        followed > 5.0,
        "the inside did not follow the drag ({followed} px)"
    );

    // Dragged back, the fit is the first again: the holds and factors were kept as they were.
    // (The contour point comes back to within rounding of its arc length, and the unfolding's
    // choices may tip on that for a vertex or two.)
    session.drag(index, at).unwrap();
    let (now, first) = (
        fitted_in_picture(session.fitted()),
        fitted_in_picture(&started),
    );
    let differing = now
        .iter()
        .zip(&first)
        .filter(|(p, q)| p.distance(**q) > 0.01)
        .count();
    let back = largest_distance(&now, &first);
    assert!(
        differing * 1000 <= now.len() && back < 2.0,
        "dragged back, {differing} vertices differ from the first fit, by up to {back} px"
    );

    // Past its neighbour along the contour, the correspondences would cross: refused, and
    // the fit is left as it was.
    let neighbour = started.pinned[(index + 1) % started.pinned.len()].1;
    let past = contour.point_at(contour.arc_position(neighbour) + 6.0);
    let error = session.drag(index, past).unwrap_err();
    assert!(
        matches!(
            error,
            FitError::Correspondence(CorrespondenceError::Crossing { .. })
        ),
        "{error}"
    );
    assert_eq!(fitted_in_picture(session.fitted()), now);
    let count = started.pinned.len();
    assert!(matches!(
        session.drag(count, at),
        Err(FitError::NoSuchCorrespondence { index, count: c }) if index == count && c == count
    ));
}

#[test]
fn a_new_set_of_correspondences_is_fitted_by_re_solving_as_a_drag_is() {
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let AnnotatedRequest { request, .. } = annotated_request(
        &mannequin,
        &asset_dir().join(paths::CHARACTERS[1]),
        FitOptions::default(),
    );
    let mut session = FitSession::start(&request).unwrap();
    let started = session.fitted().clone();
    let (index, at, moved_to) = head_top_moved(&started);
    // The same move, given as a whole new set of vertex correspondences.
    let mut given = started.pinned_correspondences();
    given[index].picture = moved_to;
    let refitted = session
        .set_correspondences(&given, Refit::Resolve)
        .unwrap()
        .clone();
    let t = refitted.timings;
    assert_eq!(
        (t.contour, t.pose, t.silhouette, t.factor),
        (0.0, 0.0, 0.0, 0.0)
    );
    assert!(t.solve > 0.0);
    let mut other = FitSession::start(&request).unwrap();
    let dragged = other.drag(index, moved_to).unwrap();
    assert!(
        largest_distance(&fitted_in_picture(&refitted), &fitted_in_picture(dragged)) < 1e-3,
        "a new set and a drag of the same move fit alike"
    );
    // A set that cannot be used changes nothing.
    let mut off = given.clone();
    off[0] = Correspondence::vertex(u32::MAX, at);
    assert!(matches!(
        session.set_correspondences(&off, Refit::Resolve),
        Err(FitError::Correspondence(
            CorrespondenceError::NotOnSilhouette { index: 0, .. }
        ))
    ));
    assert_eq!(
        fitted_in_picture(session.fitted()),
        fitted_in_picture(&refitted)
    );
}

#[test]
fn a_settled_refit_is_a_first_fit_of_its_correspondences_bit_for_bit() {
    let mannequin = load(&asset_dir().join(paths::MANNEQUIN));
    let AnnotatedRequest { request, .. } = annotated_request(
        &mannequin,
        &asset_dir().join(paths::CHARACTERS[0]),
        FitOptions::default(),
    );
    let mut session = FitSession::start(&request).unwrap();
    let (index, _, moved_to) = head_top_moved(session.fitted());
    let mut given = session.fitted().pinned_correspondences();
    given[index].picture = moved_to;
    // Dragged there (re-solved), then settled.
    session.set_correspondences(&given, Refit::Resolve).unwrap();
    let settled = session.settle().unwrap().clone();
    let t = settled.timings;
    assert_eq!((t.contour, t.pose, t.silhouette), (0.0, 0.0, 0.0));
    assert!(t.factor > 0.0, "the skin fitted afresh");

    // The same correspondences fitted from the start, on the same pose.
    let first = fit(&FitRequest {
        correspondences: given.clone(),
        ..request.clone()
    })
    .unwrap();
    assert_eq!(first.pinned, settled.pinned);
    assert_eq!(first.silhouette_targets, settled.silhouette_targets);
    assert_eq!(first.model.mesh.positions, settled.model.mesh.positions);
    // And so is a set settled straight away.
    let mut other = FitSession::start(&request).unwrap();
    let again = other.set_correspondences(&given, Refit::Settle).unwrap();
    assert_eq!(again.model.mesh.positions, first.model.mesh.positions);
}
