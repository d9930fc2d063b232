//! The two generated characters, drawn front-on as a child might: outlined body parts with
//! clothes, patterns and a face. Each comes with its 2D joints, annotated as AnimatedDrawings
//! annotates its drawings, so the same importer reads both.

use super::canvas::{Colour, Layer, Paint, Shape, rgb};
use bevy::math::Vec2;

/// Canvas size of a character picture.
pub const WIDTH: u32 = 512;
pub const HEIGHT: u32 = 640;

/// A drawn character: its layers, back to front, and its annotated joints.
pub struct Character {
    pub layers: Vec<Layer>,
    /// Parts drawn in front of the rest (an arm across the body, §3), each named and drawn
    /// over `layers`: each gets a mask of its own.
    pub in_front: Vec<(&'static str, Vec<Layer>)>,
    /// `(name, parent, position)` in the AnimatedDrawings skeleton's order.
    pub joints: Vec<(&'static str, Option<&'static str>, Vec2)>,
}

const INK: Colour = rgb(46, 34, 40);
const OUTLINE: f32 = 3.0;

fn v(x: f32, y: f32) -> Vec2 {
    Vec2::new(x, y)
}

/// The same point on the other side of the character (the canvas's vertical mid-line).
fn mirrored(p: Vec2) -> Vec2 {
    Vec2::new(WIDTH as f32 - p.x, p.y)
}

fn capsule(a: Vec2, b: Vec2, ra: f32, rb: f32) -> Shape {
    Shape::Capsule { a, b, ra, rb }
}

fn ellipse(center: Vec2, rx: f32, ry: f32) -> Shape {
    Shape::Ellipse {
        center,
        radii: v(rx, ry),
        angle: 0.0,
    }
}

fn solid(shape: Shape, colour: Colour) -> Layer {
    Layer::new(shape, Paint::Solid(colour))
}

/// A part filled with `paint`, then inked around its outline.
fn inked(shape: Shape, paint: Paint) -> [Layer; 2] {
    [
        Layer::new(shape.clone(), paint),
        solid(Shape::Outline(Box::new(shape), OUTLINE), INK),
    ]
}

/// The part of `shape` below the horizontal line at `y`.
fn below(shape: Shape, y: f32) -> Shape {
    Shape::Intersection(vec![
        shape,
        Shape::RoundRect {
            center: v(WIDTH as f32 / 2.0, y + 500.0),
            half: v(WIDTH as f32, 500.0),
            radius: 0.0,
        },
    ])
}

/// Where a character's joints are, in the AnimatedDrawings skeleton's terms. The character's
/// right side is on the left of the picture.
struct Pose {
    hip: Vec2,
    torso: Vec2,
    neck: Vec2,
    right_arm: [Vec2; 3],
    left_arm: [Vec2; 3],
    right_leg: [Vec2; 3],
    left_leg: [Vec2; 3],
}

impl Pose {
    fn joints(&self) -> Vec<(&'static str, Option<&'static str>, Vec2)> {
        vec![
            ("root", None, self.hip),
            ("hip", Some("root"), self.hip),
            ("torso", Some("hip"), self.torso),
            ("neck", Some("torso"), self.neck),
            ("right_shoulder", Some("torso"), self.right_arm[0]),
            ("right_elbow", Some("right_shoulder"), self.right_arm[1]),
            ("right_hand", Some("right_elbow"), self.right_arm[2]),
            ("left_shoulder", Some("torso"), self.left_arm[0]),
            ("left_elbow", Some("left_shoulder"), self.left_arm[1]),
            ("left_hand", Some("left_elbow"), self.left_arm[2]),
            ("right_hip", Some("root"), self.right_leg[0]),
            ("right_knee", Some("right_hip"), self.right_leg[1]),
            ("right_foot", Some("right_knee"), self.right_leg[2]),
            ("left_hip", Some("root"), self.left_leg[0]),
            ("left_knee", Some("left_hip"), self.left_leg[1]),
            ("left_foot", Some("left_knee"), self.left_leg[2]),
        ]
    }
}

/// A face: eyes with pupils, brows, nose, cheeks and a smile, around `center`.
fn face(center: Vec2, scale: f32, iris: Colour, lips: Colour) -> Vec<Layer> {
    let at = |x: f32, y: f32| center + v(x, y) * scale;
    let mut layers = Vec::new();
    for side in [-1.0, 1.0] {
        layers.push(solid(
            ellipse(at(side * 21.0, 4.0), 9.0 * scale, 11.0 * scale),
            rgb(252, 252, 248),
        ));
        layers.push(solid(
            ellipse(at(side * 20.0, 6.0), 5.5 * scale, 6.5 * scale),
            iris,
        ));
        layers.push(solid(
            ellipse(at(side * 18.5, 4.0), 1.8 * scale, 1.8 * scale),
            rgb(255, 255, 255),
        ));
        layers.push(solid(
            Shape::Outline(
                Box::new(ellipse(at(side * 21.0, 4.0), 9.0 * scale, 11.0 * scale)),
                2.0,
            ),
            INK,
        ));
        layers.push(solid(
            capsule(
                at(side * 29.0, -14.0),
                at(side * 13.0, -17.0),
                2.2 * scale,
                2.2 * scale,
            ),
            INK,
        ));
        let mut blush = rgb(240, 120, 120);
        blush[3] = 0.45;
        layers.push(solid(
            ellipse(at(side * 33.0, 24.0), 9.0 * scale, 6.0 * scale),
            blush,
        ));
    }
    layers.push(solid(
        capsule(at(0.0, 10.0), at(-3.0, 20.0), 1.6 * scale, 2.4 * scale),
        rgb(170, 100, 80),
    ));
    let smile = below(
        Shape::Outline(
            Box::new(ellipse(at(0.0, 26.0), 16.0 * scale, 11.0 * scale)),
            3.5 * scale,
        ),
        center.y + 28.0 * scale,
    );
    layers.push(solid(smile, lips));
    layers
}

/// The arms-out character's right arm: shoulder, elbow, wrist.
const RIGHT_ARM_OUT: [Vec2; 3] = [
    Vec2::new(204.0, 216.0),
    Vec2::new(136.0, 234.0),
    Vec2::new(72.0, 252.0),
];

/// Arms out: a striped shirt with short sleeves, blue trousers, a belt, brown hair.
pub fn arms_out() -> Character {
    striped(RIGHT_ARM_OUT, false)
}

/// The arms-out character with its right arm bent across its belly and drawn in front of
/// the shirt: the character's outline hardly shows it, so it is marked as a part (§3).
pub fn arm_across() -> Character {
    striped([v(204.0, 216.0), v(198.0, 312.0), v(286.0, 296.0)], true)
}

/// A striped shirt with short sleeves, blue trousers, a belt, brown hair; the left arm out,
/// the right arm where `right_arm` puts it, drawn `right_arm_in_front` of the shirt.
fn striped(right_arm: [Vec2; 3], right_arm_in_front: bool) -> Character {
    let skin = rgb(247, 206, 170);
    let right_leg = [v(227.0, 362.0), v(213.0, 470.0), v(206.0, 566.0)];
    let pose = Pose {
        hip: v(256.0, 352.0),
        torso: v(256.0, 262.0),
        neck: v(256.0, 182.0),
        right_arm,
        left_arm: RIGHT_ARM_OUT.map(mirrored),
        right_leg,
        left_leg: right_leg.map(mirrored),
    };
    let stripes = Paint::Stripes {
        a: rgb(214, 48, 49),
        b: rgb(250, 244, 235),
        width: 13.0,
        across: v(0.0, 1.0),
    };
    let denim = Paint::Gradient {
        from: rgb(52, 86, 160),
        to: rgb(36, 60, 122),
        start: v(0.0, 340.0),
        end: v(0.0, 580.0),
    };

    let mut layers = Vec::new();
    // Legs and shoes, behind the shirt.
    let [hip_r, knee_r, ankle_r] = pose.right_leg;
    let [hip_l, knee_l, ankle_l] = pose.left_leg;
    let trousers = Shape::Union(vec![
        capsule(hip_r, knee_r, 28.0, 22.0),
        capsule(knee_r, ankle_r, 22.0, 18.0),
        capsule(hip_l, knee_l, 28.0, 22.0),
        capsule(knee_l, ankle_l, 22.0, 18.0),
        Shape::RoundRect {
            center: v(256.0, 348.0),
            half: v(56.0, 22.0),
            radius: 10.0,
        },
    ]);
    layers.extend(inked(trousers, denim));
    for ankle in [ankle_r, ankle_l] {
        let outward = if ankle.x < 256.0 { -7.0 } else { 7.0 };
        layers.extend(inked(
            ellipse(ankle + v(outward, 12.0), 31.0, 16.0),
            Paint::Solid(rgb(110, 62, 36)),
        ));
    }
    // Arms: skin, then the striped sleeves over them; an arm in front waits for the rest.
    let mut in_front = Vec::new();
    for (name, [shoulder, elbow, hand]) in
        [("right_arm", pose.right_arm), ("left_arm", pose.left_arm)]
    {
        let mut arm = Vec::new();
        arm.extend(inked(
            Shape::Union(vec![
                capsule(shoulder, elbow, 17.0, 14.0),
                capsule(elbow, hand, 14.0, 12.0),
            ]),
            Paint::Solid(skin),
        ));
        let beyond = hand + (hand - elbow).normalize() * 10.0;
        arm.extend(inked(
            Shape::Ellipse {
                center: beyond,
                radii: v(18.0, 14.0),
                angle: (hand - elbow).to_angle(),
            },
            Paint::Solid(skin),
        ));
        arm.extend(inked(
            capsule(shoulder, shoulder.lerp(elbow, 0.55), 26.0, 20.0),
            stripes.clone(),
        ));
        if right_arm_in_front && name == "right_arm" {
            in_front.push((name, arm));
        } else {
            layers.extend(arm);
        }
    }
    // Torso, belt and neck.
    let shirt = Shape::Union(vec![
        capsule(v(256.0, 220.0), v(256.0, 328.0), 58.0, 52.0),
        capsule(pose.right_arm[0], pose.left_arm[0], 25.0, 25.0),
    ]);
    layers.extend(inked(
        capsule(v(256.0, 168.0), v(256.0, 198.0), 19.0, 19.0),
        Paint::Solid(skin),
    ));
    layers.extend(inked(shirt, stripes.clone()));
    layers.extend(inked(
        Shape::RoundRect {
            center: v(256.0, 334.0),
            half: v(55.0, 7.0),
            radius: 3.0,
        },
        Paint::Solid(rgb(96, 56, 30)),
    ));
    layers.extend(inked(
        Shape::RoundRect {
            center: v(256.0, 334.0),
            half: v(9.0, 8.0),
            radius: 2.0,
        },
        Paint::Solid(rgb(230, 190, 60)),
    ));
    // Head: ears, face, hair.
    let head = v(256.0, 118.0);
    for side in [-1.0, 1.0] {
        layers.extend(inked(
            ellipse(head + v(side * 58.0, 8.0), 11.0, 16.0),
            Paint::Solid(skin),
        ));
    }
    layers.extend(inked(ellipse(head, 58.0, 64.0), Paint::Solid(skin)));
    layers.extend(face(
        head + v(0.0, 10.0),
        1.0,
        rgb(70, 110, 60),
        rgb(200, 60, 70),
    ));
    let hair = Shape::Union(vec![
        Shape::Intersection(vec![
            ellipse(head + v(0.0, -6.0), 63.0, 66.0),
            Shape::RoundRect {
                center: head + v(0.0, -50.0),
                half: v(70.0, 40.0),
                radius: 0.0,
            },
        ]),
        Shape::Ellipse {
            center: head + v(-26.0, -46.0),
            radii: v(30.0, 18.0),
            angle: -0.4,
        },
        Shape::Ellipse {
            center: head + v(22.0, -52.0),
            radii: v(26.0, 15.0),
            angle: 0.5,
        },
    ]);
    layers.extend(inked(
        hair,
        Paint::Gradient {
            from: rgb(120, 72, 36),
            to: rgb(82, 46, 22),
            start: head + v(0.0, -70.0),
            end: head + v(0.0, -20.0),
        },
    ));
    Character {
        layers,
        in_front,
        joints: pose.joints(),
    }
}

/// Arms down, one leg stepping forward: a teal dress with buttons, pigtails, red shoes.
pub fn step_forward() -> Character {
    let skin = rgb(176, 118, 84);
    let pose = Pose {
        hip: v(256.0, 396.0),
        torso: v(256.0, 292.0),
        neck: v(256.0, 176.0),
        right_arm: [v(207.0, 210.0), v(170.0, 300.0), v(158.0, 386.0)],
        left_arm: [v(305.0, 210.0), v(342.0, 300.0), v(354.0, 386.0)],
        right_leg: [v(233.0, 402.0), v(229.0, 490.0), v(225.0, 576.0)],
        left_leg: [v(280.0, 402.0), v(300.0, 484.0), v(320.0, 592.0)],
    };
    let dress_colour = Paint::Gradient {
        from: rgb(38, 152, 150),
        to: rgb(24, 112, 118),
        start: v(0.0, 200.0),
        end: v(0.0, 410.0),
    };
    let tights = Paint::Stripes {
        a: rgb(92, 84, 120),
        b: rgb(140, 130, 170),
        width: 9.0,
        across: v(0.0, 1.0),
    };

    let mut layers = Vec::new();
    // Pigtails behind the head.
    let head = v(256.0, 112.0);
    for side in [-1.0f32, 1.0] {
        layers.extend(inked(
            Shape::Ellipse {
                center: head + v(side * 66.0, 44.0),
                radii: v(17.0, 34.0),
                angle: side * -0.35,
            },
            Paint::Solid(rgb(34, 26, 30)),
        ));
    }
    // Legs: the right one straight, the left one stepping forward (lower on the page, nearer).
    for ([hip, knee, ankle], scale) in [(pose.right_leg, 1.0), (pose.left_leg, 1.08)] {
        layers.extend(inked(
            Shape::Union(vec![
                capsule(hip, knee, 20.0 * scale, 17.0 * scale),
                capsule(knee, ankle, 17.0 * scale, 14.0 * scale),
            ]),
            tights.clone(),
        ));
        layers.extend(inked(
            ellipse(ankle + v(0.0, 10.0 * scale), 25.0 * scale, 13.0 * scale),
            Paint::Solid(rgb(200, 40, 44)),
        ));
    }
    // Arms hanging beside the dress, short sleeves over them.
    for [shoulder, elbow, hand] in [pose.right_arm, pose.left_arm] {
        layers.extend(inked(
            Shape::Union(vec![
                capsule(shoulder, elbow, 15.0, 13.0),
                capsule(elbow, hand, 13.0, 11.0),
            ]),
            Paint::Solid(skin),
        ));
        layers.extend(inked(
            Shape::Ellipse {
                center: hand + (hand - elbow).normalize() * 9.0,
                radii: v(13.0, 16.0),
                angle: (hand - elbow).to_angle() - std::f32::consts::FRAC_PI_2,
            },
            Paint::Solid(skin),
        ));
        layers.extend(inked(
            capsule(shoulder, shoulder.lerp(elbow, 0.45), 21.0, 18.0),
            dress_colour.clone(),
        ));
    }
    layers.extend(inked(
        capsule(v(256.0, 160.0), v(256.0, 196.0), 17.0, 17.0),
        Paint::Solid(skin),
    ));
    // The dress: a flared body with a darker hem band, a collar and a row of buttons.
    let dress = Shape::Union(vec![
        Shape::Polygon(vec![
            v(212.0, 200.0),
            v(300.0, 200.0),
            v(334.0, 404.0),
            v(178.0, 404.0),
        ]),
        capsule(v(212.0, 208.0), v(300.0, 208.0), 16.0, 16.0),
    ]);
    layers.extend(inked(dress.clone(), dress_colour));
    layers.push(solid(
        Shape::Intersection(vec![
            dress,
            Shape::RoundRect {
                center: v(256.0, 392.0),
                half: v(100.0, 12.0),
                radius: 0.0,
            },
        ]),
        rgb(16, 78, 84),
    ));
    layers.extend(inked(
        below(ellipse(v(256.0, 196.0), 34.0, 22.0), 196.0),
        Paint::Solid(rgb(246, 244, 236)),
    ));
    for y in [236.0, 276.0, 316.0, 356.0] {
        layers.extend(inked(
            ellipse(v(256.0, y), 7.5, 7.5),
            Paint::Solid(rgb(244, 200, 50)),
        ));
    }
    // Head with a fringe, glasses and hair ties.
    layers.extend(inked(ellipse(head, 55.0, 61.0), Paint::Solid(skin)));
    layers.extend(face(
        head + v(0.0, 6.0),
        0.92,
        rgb(50, 30, 20),
        rgb(150, 30, 50),
    ));
    for side in [-1.0, 1.0] {
        layers.push(solid(
            Shape::Outline(
                Box::new(ellipse(head + v(side * 19.0, 10.0), 16.0, 14.0)),
                3.0,
            ),
            rgb(90, 40, 110),
        ));
        layers.extend(inked(
            ellipse(head + v(side * 58.0, 18.0), 7.0, 7.0),
            Paint::Solid(rgb(230, 60, 90)),
        ));
    }
    layers.push(solid(
        capsule(head + v(-4.0, 8.0), head + v(4.0, 8.0), 1.6, 1.6),
        rgb(90, 40, 110),
    ));
    layers.extend(inked(
        Shape::Intersection(vec![
            ellipse(head + v(0.0, -4.0), 60.0, 64.0),
            Shape::RoundRect {
                center: head + v(0.0, -48.0),
                half: v(70.0, 34.0),
                radius: 0.0,
            },
        ]),
        Paint::Solid(rgb(34, 26, 30)),
    ));
    Character {
        layers,
        in_front: Vec::new(),
        joints: pose.joints(),
    }
}
