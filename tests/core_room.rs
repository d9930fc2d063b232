//! The room read from the generated room scene: where its floor meets its wall and the
//! horizon its floorboards are drawn to, against the generator's own figures
//! (`src/defaults/pictures/scene.rs`: the boards converge on (480, 300), and the skirting
//! board's foot is at row 472).

use crate::common::asset_dir;
use bevy_picture_character::{
    core::{horizon::floor_horizon, mask::CoverageMask, room::find_ground_line},
    defaults::paths,
};

/// The generator's vanishing point's row and the skirting board's foot.
const DRAWN_HORIZON: f32 = 300.0;
const DRAWN_GROUND_LINE: f32 = 472.0;

fn mask(name: &str) -> CoverageMask {
    let path = asset_dir().join(paths::ROOM_SCENE).join(name);
    CoverageMask::from_gray(&image::open(path).unwrap().to_luma8())
}

#[test]
fn the_room_scene_floor_meets_its_wall_at_the_skirting_and_recedes_to_the_drawn_horizon() {
    let picture = image::open(asset_dir().join(paths::ROOM_SCENE).join("picture.png"))
        .unwrap()
        .to_rgba8();
    let (character, books) = (mask("character_mask.png"), mask("books_mask.png"));
    let holes = [&character, &books];
    // The models stand no lower than the books' foot.
    let feet = (0..picture.height())
        .rev()
        .find(|&y| (0..picture.width()).any(|x| books.get(x.into(), y.into()) > 0.5))
        .unwrap() as f32;
    let line = find_ground_line(&picture, &holes, feet).expect("a ground line");
    eprintln!("ground line at row {line}, drawn at {DRAWN_GROUND_LINE}");
    assert!((line - DRAWN_GROUND_LINE).abs() <= 1.0);
    let horizon = floor_horizon(&picture, &holes, line).expect("a horizon");
    eprintln!("horizon at row {horizon:.1}, drawn at {DRAWN_HORIZON}");
    assert!((horizon - DRAWN_HORIZON).abs() <= 6.0);
}
