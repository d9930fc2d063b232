//! The generated scene: a room with a window and a framed picture, a stack of books on the
//! wooden floor, and the arms-out character standing on the books; in its second version,
//! a second character stands on the floor in front of the books.

use super::canvas::{Layer, Paint, Shape, rgb};
use super::characters::{self, Character};
use bevy::math::Vec2;

pub const WIDTH: u32 = 960;
pub const HEIGHT: u32 = 720;

/// Where the wall meets the floor, and the floor's vanishing point.
const HORIZON: f32 = 470.0;
const VANISHING_POINT: Vec2 = Vec2::new(480.0, 300.0);

/// The scene's parts, each drawn separately so that each has its own mask.
pub struct Scene {
    pub room: Vec<Layer>,
    pub books: Vec<Layer>,
    pub character: Character,
    /// A second character, in the room with two characters only.
    pub friend: Character,
}

fn v(x: f32, y: f32) -> Vec2 {
    Vec2::new(x, y)
}

fn rect(center: Vec2, half: Vec2, radius: f32) -> Shape {
    Shape::RoundRect {
        center,
        half,
        radius,
    }
}

fn solid(shape: Shape, colour: super::canvas::Colour) -> Layer {
    Layer::new(shape, Paint::Solid(colour))
}

fn room() -> Vec<Layer> {
    let (w, h) = (WIDTH as f32, HEIGHT as f32);
    let mut layers = vec![
        Layer::new(
            rect(v(w / 2.0, HORIZON / 2.0), v(w, HORIZON / 2.0), 0.0),
            Paint::Stripes {
                a: rgb(232, 216, 184),
                b: rgb(222, 204, 170),
                width: 22.0,
                across: v(1.0, 0.0),
            },
        ),
        Layer::new(
            rect(
                v(w / 2.0, (HORIZON + h) / 2.0),
                v(w, (h - HORIZON) / 2.0),
                0.0,
            ),
            Paint::Gradient {
                from: rgb(138, 92, 56),
                to: rgb(168, 114, 70),
                start: v(0.0, HORIZON),
                end: v(0.0, h),
            },
        ),
    ];
    // Floorboards converge on the vanishing point.
    let mut seam = rgb(92, 58, 34);
    seam[3] = 0.7;
    for i in -6..=14 {
        let bottom = v(i as f32 * 90.0, h);
        let t = (HORIZON - VANISHING_POINT.y) / (bottom.y - VANISHING_POINT.y);
        let top = VANISHING_POINT + (bottom - VANISHING_POINT) * t;
        layers.push(solid(
            Shape::Capsule {
                a: top,
                b: bottom,
                ra: 0.8,
                rb: 1.6,
            },
            seam,
        ));
    }
    // Skirting board, window and a framed landscape.
    layers.push(solid(
        rect(v(w / 2.0, HORIZON - 6.0), v(w, 8.0), 0.0),
        rgb(246, 242, 232),
    ));
    layers.push(solid(
        rect(v(250.0, 210.0), v(110.0, 135.0), 6.0),
        rgb(250, 248, 242),
    ));
    layers.push(Layer::new(
        rect(v(250.0, 210.0), v(96.0, 121.0), 2.0),
        Paint::Gradient {
            from: rgb(120, 176, 232),
            to: rgb(206, 230, 248),
            start: v(0.0, 90.0),
            end: v(0.0, 330.0),
        },
    ));
    layers.push(solid(
        rect(v(250.0, 210.0), v(5.0, 121.0), 0.0),
        rgb(250, 248, 242),
    ));
    layers.push(solid(
        rect(v(250.0, 210.0), v(96.0, 5.0), 0.0),
        rgb(250, 248, 242),
    ));
    layers.push(solid(
        rect(v(760.0, 200.0), v(78.0, 60.0), 4.0),
        rgb(196, 150, 58),
    ));
    layers.push(Layer::new(
        rect(v(760.0, 200.0), v(64.0, 46.0), 0.0),
        Paint::Gradient {
            from: rgb(150, 200, 236),
            to: rgb(230, 240, 250),
            start: v(0.0, 154.0),
            end: v(0.0, 220.0),
        },
    ));
    layers.push(solid(
        Shape::Intersection(vec![
            Shape::Ellipse {
                center: v(740.0, 250.0),
                radii: v(80.0, 50.0),
                angle: 0.0,
            },
            rect(v(760.0, 200.0), v(64.0, 46.0), 0.0),
        ]),
        rgb(86, 150, 80),
    ));
    layers
}

/// Books from the bottom of the stack: width, height, horizontal offset, cover colour.
const BOOKS: [(f32, f32, f32, [u8; 3]); 4] = [
    (270.0, 42.0, 0.0, [150, 40, 42]),
    (246.0, 34.0, 10.0, [40, 82, 146]),
    (256.0, 40.0, -8.0, [58, 122, 64]),
    (232.0, 30.0, 4.0, [206, 156, 42]),
];
const STACK_CENTRE_X: f32 = 560.0;
const STACK_BOTTOM: f32 = 622.0;
/// Depth of the top cover as seen from above (pixels).
const TOP_DEPTH: f32 = 24.0;

/// The y coordinate of the front edge of the stack's top.
fn stack_top() -> f32 {
    STACK_BOTTOM - BOOKS.iter().map(|b| b.1).sum::<f32>()
}

fn books() -> Vec<Layer> {
    let ink = rgb(40, 30, 30);
    let mut shadow = rgb(40, 24, 14);
    shadow[3] = 0.35;
    let mut layers = vec![solid(
        Shape::Ellipse {
            center: v(STACK_CENTRE_X + 24.0, STACK_BOTTOM),
            radii: v(170.0, 16.0),
            angle: 0.0,
        },
        shadow,
    )];
    let mut bottom = STACK_BOTTOM;
    for (width, height, offset, [r, g, b]) in BOOKS {
        let center = v(STACK_CENTRE_X + offset, bottom - height / 2.0);
        let half = v(width / 2.0, height / 2.0);
        let cover = rect(center, half, 4.0);
        layers.push(solid(cover.clone(), rgb(r, g, b)));
        // Cream page edges inset on the right, a gold title band on the spine.
        layers.push(Layer::new(
            rect(center + v(half.x - 20.0, 0.0), v(16.0, half.y - 5.0), 1.0),
            Paint::Stripes {
                a: rgb(244, 236, 214),
                b: rgb(222, 212, 186),
                width: 2.0,
                across: v(0.0, 1.0),
            },
        ));
        layers.push(solid(
            rect(center - v(half.x * 0.35, 0.0), v(half.x * 0.3, 3.0), 1.0),
            rgb(230, 196, 90),
        ));
        layers.push(solid(Shape::Outline(Box::new(cover), 2.5), ink));
        bottom -= height;
    }
    // The top cover, seen from above.
    let (width, _, offset, [r, g, b]) = BOOKS[BOOKS.len() - 1];
    let front = stack_top();
    let (left, right) = (
        STACK_CENTRE_X + offset - width / 2.0,
        STACK_CENTRE_X + offset + width / 2.0,
    );
    let top = Shape::Polygon(vec![
        v(left, front),
        v(right, front),
        v(right - 14.0, front - TOP_DEPTH),
        v(left + 14.0, front - TOP_DEPTH),
    ]);
    let lighter = |c: u8| c.saturating_add(30);
    layers.push(solid(top.clone(), rgb(lighter(r), lighter(g), lighter(b))));
    layers.push(solid(Shape::Outline(Box::new(top), 2.5), ink));
    layers
}

/// `character` scaled by `scale` and moved by `offset` (pixels), joints and all.
fn placed(mut character: Character, scale: f32, offset: Vec2) -> Character {
    character.layers = character
        .layers
        .iter()
        .map(|l| l.placed(scale, offset))
        .collect();
    for (_, _, p) in &mut character.joints {
        *p = *p * scale + offset;
    }
    character
}

/// The arms-out character, scaled to stand with its soles on the middle of the stack's top.
fn character() -> Character {
    let scale = 0.55;
    let soles = 594.0;
    let offset = v(
        STACK_CENTRE_X - characters::WIDTH as f32 / 2.0 * scale,
        stack_top() - TOP_DEPTH / 2.0 - soles * scale,
    );
    placed(characters::arms_out(), scale, offset)
}

/// The stepping character, standing on the floor in front of the stack and to its left:
/// lower in the picture, so nearer, and drawn over the stack's left end.
fn friend() -> Character {
    let scale = 0.6;
    // The soles of the foot stepping forward, and where they stand in the picture.
    let soles = 617.0;
    let standing = v(390.0, 700.0);
    let offset = standing - v(characters::WIDTH as f32 / 2.0, soles) * scale;
    placed(characters::step_forward(), scale, offset)
}

pub fn scene() -> Scene {
    Scene {
        room: room(),
        books: books(),
        character: character(),
        friend: friend(),
    }
}
