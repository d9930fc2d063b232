//! Two characters fitted from one picture (the generator's room with two characters): the
//! one on the books and its friend on the floor in front of them, each fitted to its own
//! mask. Through the room's camera each is seen where it was drawn, each stands (on the
//! books' top, on the floor), the friend nearer the viewer, and what the friend hides of the
//! books is not the books' texture.

use crate::common::{asset_dir, height_under};
use bevy::math::{Vec2, Vec3};
use bevy_picture_character::{
    core::{
        CorrespondenceSource, FitOptions,
        compose::feet_of,
        job::{self, FittedCompanion},
        mask::CoverageMask,
        metrics::{coverage_iou, silhouette_iou},
        room::PictureCamera,
        standing::Support,
    },
    defaults::paths,
    draw::character_mesh,
    plugin::project::project_job,
};

fn mask(name: &str) -> CoverageMask {
    let path = asset_dir().join(paths::ROOM_PAIR).join(name);
    CoverageMask::from_gray(&image::open(path).unwrap().to_luma8())
}

/// A fitted mesh's triangles as `camera` sees them, where it sees all three corners.
fn seen_triangles(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    camera: &PictureCamera,
) -> Vec<[Vec2; 3]> {
    let seen: Vec<Option<Vec2>> = positions.iter().map(|&p| camera.project(p)).collect();
    triangles
        .iter()
        .filter_map(|t| {
            let [a, b, c] = t.map(|v| seen[v as usize]);
            Some([a?, b?, c?])
        })
        .collect()
}

/// The companion's fitted vertices in the scene's space.
fn in_scene(companion: &FittedCompanion) -> Vec<Vec3> {
    (companion.fitted.model.mesh.positions.iter())
        .map(|&p| companion.to_scene.transform_point3(p))
        .collect()
}

#[test]
fn two_characters_of_one_picture_stand_where_it_shows_them_and_the_nearer_hides_the_books() {
    let assets = asset_dir();
    let (job, placements) = project_job(
        &assets.join(paths::ROOM_PAIR_PROJECT),
        &assets,
        FitOptions::default(),
    )
    .unwrap();
    assert_eq!(placements.companions.len(), 1);
    let finished = job::run(job).unwrap();
    let [friend] = &finished.companions[..] else {
        panic!("{} companions", finished.companions.len());
    };
    assert_eq!(friend.support, Support::Floor);
    let room = finished.backdrop.as_ref().expect("a room").room;
    let camera = &room.camera;

    // Each character, through the room's camera, covers its own mask nearly as well as its
    // orthographic fit does: the pinhole sees the parts of a model nearer than its middle a
    // little larger, and those farther off a little smaller, the more so the nearer it is
    // and the farther below the eye (the friend's toes, 6 m off and 2 m below the eye, are
    // seen some 7 pixels lower than drawn).
    let friend_mask = mask("friend_mask.png");
    let friend_positions = in_scene(friend);
    let mesh = &friend.fitted.model.mesh;
    let seen = coverage_iou(
        &friend_mask,
        &seen_triangles(&friend_positions, &mesh.triangles, camera),
    );
    let projected: Vec<Vec2> = (mesh.positions.iter())
        .map(|&p| friend.fitted.view.project_xy(p))
        .collect();
    let fitted = silhouette_iou(&friend_mask, &projected, &mesh.triangles);
    eprintln!("the friend: IoU {fitted:.3} in its fit, {seen:.3} through the room's camera");
    let main = &finished.fitted().model.mesh;
    let main_seen = coverage_iou(
        &mask("character_mask.png"),
        &seen_triangles(&main.positions, &main.triangles, camera),
    );
    eprintln!("the first character: IoU {main_seen:.3} through the room's camera");
    assert!(main_seen > 0.9, "{main_seen:.3}");
    assert!(
        fitted > 0.95 && seen > fitted - 0.06,
        "{fitted:.3} {seen:.3}"
    );

    // The friend stands on the floor: its lowest point within a picture pixel of the floor
    // under it, as the camera sees them.
    let lowest = friend_positions
        .iter()
        .copied()
        .reduce(|a, b| if b.y < a.y { b } else { a })
        .unwrap();
    let floor = lowest.with_y(room.floor_height);
    let gap = camera
        .project(lowest)
        .unwrap()
        .distance(camera.project(floor).unwrap());
    eprintln!("the friend's lowest point is {gap:.3} picture pixels from the floor");
    assert!(gap <= 1.0, "{gap}");
    // The first character stands on the books' top, the friend nearer the viewer.
    let main_lowest = main
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    assert!(main_lowest > room.floor_height + 0.1);
    let under = feet_of(&main.positions, &finished.fitted().view);
    let books_mesh = character_mesh(&finished.props[0].prop.placed, None);
    let top = height_under(&books_mesh, under.x, under.z).expect("the books under the feet");
    let top_gap = (main_lowest - top) * finished.fitted().view.scale;
    eprintln!(
        "the first character's lowest point is {top_gap:.3} picture pixels above the books' top"
    );
    assert!(top_gap.abs() <= 1.0, "{top_gap}");
    let main_feet = feet_of(&main.positions, &finished.fitted().view).z;
    assert!(
        friend.feet().z > main_feet,
        "the friend at z {} behind the first character at {main_feet}",
        friend.feet().z
    );

    // Where the friend's hand and arm cover the books' end, the books' texture is the
    // books' own colours carried on, not the friend.
    let (books, books_mask) = (&finished.props[0].texture, mask("books_mask.png"));
    let picture = &finished.picture;
    let (mut overlap, mut friend_coloured) = (0usize, 0usize);
    for y in 0..picture.height() {
        for x in 0..picture.width() {
            let (xi, yi) = (x as i64, y as i64);
            if friend_mask.get(xi, yi) < 1.0 || books_mask.get(xi, yi) < 1.0 {
                continue;
            }
            overlap += 1;
            let (tx, ty) = (x - books.origin.0, y - books.origin.1);
            let texel = books.image.get_pixel(tx, ty).0;
            let drawn = picture.get_pixel(x, y).0;
            if (0..3).all(|c| texel[c].abs_diff(drawn[c]) <= 8) {
                friend_coloured += 1;
            }
        }
    }
    let share = friend_coloured as f64 / overlap.max(1) as f64;
    eprintln!(
        "{overlap} pixels of the books behind the friend, {:.1}% of them the friend's colours in the books' texture",
        share * 100.0
    );
    assert!(overlap > 200 && share < 0.1, "{overlap} {share}");
}

/// The friend's joints found in its outline rather than read from its `friend_cfg.yaml`: it
/// is fitted and stood on the floor all the same.
#[test]
fn a_companion_fitted_automatically_stands_on_the_floor() {
    let assets = asset_dir();
    let (mut job, _) = project_job(
        &assets.join(paths::ROOM_PAIR_PROJECT),
        &assets,
        FitOptions::default(),
    )
    .unwrap();
    job.companions[0].correspondences = CorrespondenceSource::Automatic;
    let finished = job::run(job).unwrap();
    let friend = &finished.companions[0];
    assert_eq!(friend.support, Support::Floor);
    let room = finished.backdrop.as_ref().unwrap().room;
    let lowest = in_scene(friend)
        .into_iter()
        .reduce(|a, b| if b.y < a.y { b } else { a })
        .unwrap();
    let camera = &room.camera;
    let gap = (camera.project(lowest).unwrap())
        .distance(camera.project(lowest.with_y(room.floor_height)).unwrap());
    let mesh = &friend.fitted.model.mesh;
    let projected: Vec<Vec2> = (mesh.positions.iter())
        .map(|&p| friend.fitted.view.project_xy(p))
        .collect();
    let fitted = silhouette_iou(&mask("friend_mask.png"), &projected, &mesh.triangles);
    eprintln!(
        "the friend fitted by the joints found: IoU {fitted:.3}, {gap:.3} pixels off the floor"
    );
    assert!(friend.joints.is_some() && fitted > 0.95 && gap <= 1.0);
}
