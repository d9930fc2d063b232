//! The generated pictures: three characters (each as a cut-out with alpha, and as an opaque
//! drawing on paper with a separate mask, with AnimatedDrawings-style joint annotations; one
//! with an arm drawn across its body, which has a mask of its own) and a room scene with a
//! character standing on a stack of books, and the same room with a second character standing
//! on the floor in front of them.

mod canvas;
mod characters;
mod scene;

use super::GeneratedFile;
use canvas::{Canvas, Colour};
use characters::Character;
use image::{ExtendedColorType, ImageEncoder, codecs::png};
use std::fmt::Write;

/// Every picture file, with its path under `assets/`.
pub fn pictures() -> Vec<GeneratedFile> {
    let mut files = Vec::new();
    for (name, character) in [
        ("arms_out", characters::arms_out()),
        ("step_forward", characters::step_forward()),
        ("arm_across", characters::arm_across()),
    ] {
        let mut cutout = Canvas::transparent(characters::WIDTH, characters::HEIGHT);
        cutout.draw(&character.layers);
        let dir = format!("pictures/{name}");
        for (part, layers) in &character.in_front {
            cutout.draw(layers);
            let mut alone = Canvas::transparent(characters::WIDTH, characters::HEIGHT);
            alone.draw(layers);
            files.push(GeneratedFile::new(
                format!("{dir}/{part}_mask.png"),
                png_mask(&alone),
            ));
        }
        let drawing = cutout.over_background(&paper(characters::WIDTH, characters::HEIGHT));
        files.push(GeneratedFile::new(
            format!("{dir}/cutout.png"),
            png_rgba(&cutout),
        ));
        files.push(GeneratedFile::new(
            format!("{dir}/texture.png"),
            png_rgba(&drawing),
        ));
        files.push(GeneratedFile::new(
            format!("{dir}/mask.png"),
            png_mask(&cutout),
        ));
        files.push(GeneratedFile::new(
            format!("{dir}/char_cfg.yaml"),
            annotation(&character, cutout.width, cutout.height).into_bytes(),
        ));
    }

    let scene = scene::scene();
    let main = ("character", &scene.character, "char_cfg.yaml");
    files.extend(scene_files(super::paths::ROOM_SCENE, &scene, &[main]));
    let friend = ("friend", &scene.friend, "friend_cfg.yaml");
    files.extend(scene_files(
        super::paths::ROOM_PAIR,
        &scene,
        &[main, friend],
    ));
    files.extend(projects());
    files
}

/// The files of the room scene with `characters` in it (each with the name of its mask and
/// of its joints' file, drawn in that order, later ones in front) under `dir`: the picture,
/// a mask for the books and for each character, and each character's joints.
fn scene_files(
    dir: &str,
    scene: &scene::Scene,
    characters: &[(&str, &Character, &str)],
) -> Vec<GeneratedFile> {
    let mut picture = Canvas::transparent(scene::WIDTH, scene::HEIGHT);
    picture.draw(&scene.room);
    let mut files = Vec::new();
    let parts = std::iter::once(("books", &scene.books))
        .chain(characters.iter().map(|(name, c, _)| (*name, &c.layers)));
    for (part, layers) in parts {
        let mut alone = Canvas::transparent(scene::WIDTH, scene::HEIGHT);
        alone.draw(layers);
        picture.draw(layers);
        files.push(GeneratedFile::new(
            format!("{dir}/{part}_mask.png"),
            png_mask(&alone),
        ));
    }
    files.push(GeneratedFile::new(
        format!("{dir}/picture.png"),
        png_rgba(&picture),
    ));
    for (_, character, joints) in characters {
        files.push(GeneratedFile::new(
            format!("{dir}/{joints}"),
            annotation(character, scene::WIDTH, scene::HEIGHT).into_bytes(),
        ));
    }
    files
}

/// Project files for the plugin: the arms-out cut-out walking, the character with its arm
/// across its body waving, the room scene's character walking on the stack of books in
/// front of the completed picture, and the room with two characters.
fn projects() -> Vec<GeneratedFile> {
    let arms_out = r#"// The arms-out cut-out (its alpha is the mask), fitted by its joints, walking.
(
    picture: "cutout.png",
    template: "../../templates/mannequin.glb",
    correspondences: Joints("char_cfg.yaml"),
    motions: ["../../motions/walk.bvh", "../../motions/wave.bvh"],
)
"#;
    let arm_across = r#"// The cut-out with its right arm across its body: the arm is fitted to a mask of
// its own (a part drawn in front, §3), the rest to the character's outline.
(
    picture: "cutout.png",
    template: "../../templates/mannequin.glb",
    correspondences: Joints("char_cfg.yaml"),
    parts: [(limb: Arm(Right), mask: "right_arm_mask.png")],
    motions: ["../../motions/wave.bvh", "../../motions/walk.bvh"],
)
"#;
    let room = r#"// The room scene: the character fitted by its joints, the stack of books by the box
// template, and the picture completed behind them.
(
    picture: "picture.png",
    mask: Image("character_mask.png"),
    template: "../../templates/mannequin.glb",
    correspondences: Joints("char_cfg.yaml"),
    motions: ["../../motions/walk.bvh"],
    props: [(mask: "books_mask.png", template: "../../templates/box.glb")],
    backdrop: true,
)
"#;
    let pair = r#"// The room scene with two characters: the one on the books walking, its friend in
// front of them on the floor waving, each fitted by its own joints to its own mask.
(
    picture: "picture.png",
    mask: Image("character_mask.png"),
    template: "../../templates/mannequin.glb",
    correspondences: Joints("char_cfg.yaml"),
    motions: ["../../motions/walk.bvh"],
    companions: [(
        mask: "friend_mask.png",
        template: "../../templates/mannequin.glb",
        correspondences: Joints("friend_cfg.yaml"),
        motions: ["../../motions/wave.bvh"],
    )],
    props: [(mask: "books_mask.png", template: "../../templates/box.glb")],
    backdrop: true,
)
"#;
    vec![
        GeneratedFile::new(
            super::paths::ROOM_PAIR_PROJECT.into(),
            pair.as_bytes().to_vec(),
        ),
        GeneratedFile::new(
            super::paths::ARMS_OUT_PROJECT.into(),
            arms_out.as_bytes().to_vec(),
        ),
        GeneratedFile::new(
            super::paths::ARM_ACROSS_PROJECT.into(),
            arm_across.as_bytes().to_vec(),
        ),
        GeneratedFile::new(
            super::paths::ROOM_SCENE_PROJECT.into(),
            room.as_bytes().to_vec(),
        ),
    ]
}

/// The room scene without its character (room and books only): what completing the scene's
/// picture should give back where the character stood.
pub fn room_background() -> image::RgbaImage {
    let scene = scene::scene();
    let mut picture = Canvas::transparent(scene::WIDTH, scene::HEIGHT);
    picture.draw(&scene.room);
    picture.draw(&scene.books);
    picture.to_rgba()
}

/// Off-white drawing paper with a faint grain, lit a little from the top left.
fn paper(width: u32, height: u32) -> Canvas {
    Canvas::from_fn(width, height, |x, y| {
        // A small integer hash gives the same grain on every run.
        let mut h = x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77);
        h ^= h >> 15;
        h = h.wrapping_mul(0x2C1B_3C6D);
        h ^= h >> 12;
        let grain = (h & 0xFF) as f32 / 255.0 - 0.5;
        let light = 1.0 - 0.05 * (x + y) as f32 / (width + height) as f32;
        let base: Colour = [0.96, 0.94, 0.89, 1.0];
        [
            base[0] * light + grain * 0.02,
            base[1] * light + grain * 0.02,
            base[2] * light + grain * 0.02,
            1.0,
        ]
    })
}

fn png_rgba(canvas: &Canvas) -> Vec<u8> {
    encode_png(canvas.to_rgba().as_raw(), canvas, ExtendedColorType::Rgba8)
}

fn png_mask(canvas: &Canvas) -> Vec<u8> {
    encode_png(canvas.alpha_mask().as_raw(), canvas, ExtendedColorType::L8)
}

fn encode_png(raw: &[u8], canvas: &Canvas, colour: ExtendedColorType) -> Vec<u8> {
    let mut bytes = Vec::new();
    png::PngEncoder::new_with_quality(
        &mut bytes,
        png::CompressionType::Best,
        png::FilterType::Adaptive,
    )
    .write_image(raw, canvas.width, canvas.height, colour)
    .expect("encoding a PNG into memory cannot fail");
    bytes
}

/// The joints in the YAML layout of AnimatedDrawings' `char_cfg.yaml`.
fn annotation(character: &Character, width: u32, height: u32) -> String {
    let mut yaml = format!("height: {height}\nskeleton:\n");
    for (name, parent, p) in &character.joints {
        let parent = parent.unwrap_or("null");
        let (x, y) = (p.x.round() as i32, p.y.round() as i32);
        writeln!(
            yaml,
            "- loc:\n  - {x}\n  - {y}\n  name: {name}\n  parent: {parent}"
        )
        .expect("writing to a String cannot fail");
    }
    writeln!(yaml, "width: {width}").expect("writing to a String cannot fail");
    yaml
}
