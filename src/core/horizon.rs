//! The horizon of a picture's floor: the row where the floor's receding lines (boards, tiles,
//! a rug's sides) meet. Lines lying on a plane and parallel to each other meet, in a
//! perspective picture, at a vanishing point on that plane's horizon; a camera that sees the
//! floor as drawn has its eye at that height.
//!
//! Each strong edge of the floor (a pixel whose intensity gradient, by the Sobel operator,
//! is large) is a short piece of a line across it. Every such piece votes, weighted by its
//! gradient, for the points its line passes through above the floor: a Hough transform
//! (Duda and Hart 1972) over the vanishing point's place, as Barnard (1983, "Interpreting
//! perspective images") votes for vanishing points. The cell most voted for is the vanishing
//! point, if enough of the floor's lines agree on it. Edges nearly level are left out: they
//! run across the floor (the boards' ends, the skirting), not away from the viewer.

use super::mask::CoverageMask;
use bevy::math::Vec2;
use image::RgbaImage;

/// The least gradient (Sobel, over 0–255 intensities) of an edge that votes: a drawn line,
/// not the grain of the paper.
const EDGE_GRADIENT: f32 = 120.0;

/// Edges within this angle (radians) of level do not vote.
const LEVEL_EDGE: f32 = 15.0 * std::f32::consts::PI / 180.0;

/// The vote's cells, in pixels: columns, and rows of the vanishing point's place.
const CELL: f32 = 6.0;

/// How far above the picture (in picture heights) and beside it (in picture widths) the
/// vanishing point is looked for.
const ABOVE: f32 = 1.5;
const BESIDE: f32 = 1.0;

/// The least share of the votes the vanishing point's cell must have, with its neighbours, of
/// all the edges' weight (each edge votes once in each row of cells, so three rows of cells
/// may hold up to three times it), for the floor's lines to be taken to meet there.
const AGREEMENT: f32 = 0.12;

/// Rounds of narrowing the vote's cell down to a point, and how far (pixels per pixel of
/// distance) a line may pass from it and still be one of those meeting there.
const REFINE_ROUNDS: usize = 3;
const REACH_PER_PIXEL: f32 = 0.03;

/// The structure tensor's window: this many pixels each side.
const TENSOR_RADIUS: i64 = 2;

/// How far from the models' outlines (pixels) an edge must be to vote: their outlines are
/// not the floor's lines.
const OUTLINE_CLEARANCE: i64 = 3;

/// The row of the horizon the floor of `picture` (its rows from `floor_top` down) is drawn
/// to, where its receding lines agree on one; `holes` are the models, whose edges do not vote.
pub fn floor_horizon(picture: &RgbaImage, holes: &[&CoverageMask], floor_top: f32) -> Option<f32> {
    let (width, height) = picture.dimensions();
    let first = (floor_top.ceil().max(0.0) as u32).min(height);
    let edges = floor_edges(picture, holes, first);
    let columns = ((1.0 + 2.0 * BESIDE) * width as f32 / CELL).ceil() as usize;
    let top = -ABOVE * height as f32;
    let rows = ((first as f32 - top) / CELL).ceil().max(1.0) as usize;
    let mut votes = vec![0.0f32; columns * rows];
    for edge in &edges {
        // The edge runs across its normal.
        let (along_x, along_y) = (-edge.normal.y, edge.normal.x);
        for row in 0..rows {
            let vy = top + (row as f32 + 0.5) * CELL;
            let vx = edge.at.x + along_x * (vy - edge.at.y) / along_y;
            let column = ((vx + BESIDE * width as f32) / CELL).floor();
            if (0.0..columns as f32).contains(&column) {
                votes[row * columns + column as usize] += edge.weight;
            }
        }
    }
    // The best cell, with its eight neighbours: a vanishing point between cells splits its
    // votes.
    let around = |row: usize, column: usize| {
        let mut sum = 0.0;
        for r in row.saturating_sub(1)..(row + 2).min(rows) {
            for c in column.saturating_sub(1)..(column + 2).min(columns) {
                sum += votes[r * columns + c];
            }
        }
        sum
    };
    let ((row, column), share) = (0..rows)
        .flat_map(|row| (0..columns).map(move |column| (row, column)))
        .map(|cell| (cell, around(cell.0, cell.1)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let total: f32 = edges.iter().map(|e| e.weight).sum();
    if total <= 0.0 || share < AGREEMENT * total {
        return None;
    }
    let cell = Vec2::new(
        (column as f32 + 0.5) * CELL - BESIDE * width as f32,
        top + (row as f32 + 0.5) * CELL,
    );
    Some(refined(cell, &edges).y)
}

/// The floor's strong edges that recede (not nearly level), away from the models' outlines.
/// Each one's normal is the dominant direction of the gradients around it (the structure
/// tensor's first eigenvector over a small window), which a pixel's own gradient gives only
/// roughly where a line is drawn without smoothing, its steps aliased.
fn floor_edges(picture: &RgbaImage, holes: &[&CoverageMask], first: u32) -> Vec<Edge> {
    let (width, height) = picture.dimensions();
    if width < 3 || height < first + 3 {
        return Vec::new();
    }
    let intensity = |x: u32, y: u32| {
        let [r, g, b, _] = picture.get_pixel(x, y).0;
        0.299 * f32::from(r) + 0.587 * f32::from(g) + 0.114 * f32::from(b)
    };
    // The Sobel gradient of each floor pixel (zero on the picture's border).
    let rows = height - first;
    let mut gradients = vec![Vec2::ZERO; (width * rows) as usize];
    for y in first + 1..height - 1 {
        for x in 1..width - 1 {
            let at =
                |dx: i32, dy: i32| intensity(x.wrapping_add_signed(dx), y.wrapping_add_signed(dy));
            let gx =
                at(1, -1) + 2.0 * at(1, 0) + at(1, 1) - at(-1, -1) - 2.0 * at(-1, 0) - at(-1, 1);
            let gy =
                at(-1, 1) + 2.0 * at(0, 1) + at(1, 1) - at(-1, -1) - 2.0 * at(0, -1) - at(1, -1);
            gradients[((y - first) * width + x) as usize] = Vec2::new(gx, gy);
        }
    }
    let gradient = |x: i64, y: i64| {
        let inside = (0..i64::from(width)).contains(&x) && (0..i64::from(rows)).contains(&y);
        if inside {
            gradients[(y * i64::from(width) + x) as usize]
        } else {
            Vec2::ZERO
        }
    };
    let near_model = |x: i64, y: i64| {
        holes.iter().any(|hole| {
            (-OUTLINE_CLEARANCE..=OUTLINE_CLEARANCE).any(|dy| {
                (-OUTLINE_CLEARANCE..=OUTLINE_CLEARANCE).any(|dx| hole.get(x + dx, y + dy) > 0.0)
            })
        })
    };
    let mut edges = Vec::new();
    for y in 0..i64::from(rows) {
        for x in 0..i64::from(width) {
            let weight = gradient(x, y).length();
            if weight < EDGE_GRADIENT || near_model(x, y + i64::from(first)) {
                continue;
            }
            let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
            for dy in -TENSOR_RADIUS..=TENSOR_RADIUS {
                for dx in -TENSOR_RADIUS..=TENSOR_RADIUS {
                    let g = gradient(x + dx, y + dy);
                    (xx, xy, yy) = (xx + g.x * g.x, xy + g.x * g.y, yy + g.y * g.y);
                }
            }
            let angle = 0.5 * f32::atan2(2.0 * xy, xx - yy);
            let normal = Vec2::from_angle(angle);
            // Level edges have a normal near the vertical.
            if normal.x.abs() < LEVEL_EDGE.sin() {
                continue;
            }
            edges.push(Edge {
                at: Vec2::new(x as f32, (y + i64::from(first)) as f32),
                normal,
                weight,
            });
        }
    }
    edges
}

/// A piece of a line: where it is, its normal (the gradient's direction) and its weight.
struct Edge {
    at: Vec2,
    normal: Vec2,
    weight: f32,
}

/// The point nearest (in the weighted least squares of their distances) to the lines of the
/// `edges` that pass near `guess`: the vote's cell narrowed down to a point. A line's reach
/// grows with its distance from the point, as its direction's error moves it further there.
fn refined(guess: Vec2, edges: &[Edge]) -> Vec2 {
    let mut point = guess;
    for _ in 0..REFINE_ROUNDS {
        // Σ w n nᵀ · point = Σ w n nᵀ · at, over the lines near the point.
        let (mut normal_matrix, mut right) = ([0.0f32; 3], Vec2::ZERO);
        for edge in edges {
            let reach = 2.0 * CELL + REACH_PER_PIXEL * edge.at.distance(point);
            if edge.normal.dot(point - edge.at).abs() > reach {
                continue;
            }
            let (n, w) = (edge.normal, edge.weight);
            normal_matrix[0] += w * n.x * n.x;
            normal_matrix[1] += w * n.x * n.y;
            normal_matrix[2] += w * n.y * n.y;
            right += w * n * n.dot(edge.at);
        }
        let [a, b, c] = normal_matrix;
        let det = a * c - b * b;
        // Lines all parallel do not fix a point.
        if det.abs() <= 1e-6 * (a + c).powi(2) {
            break;
        }
        point = Vec2::new(c * right.x - b * right.y, a * right.y - b * right.x) / det;
    }
    point
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    /// A floor of boards below row 100 of a 300 × 200 picture, receding to a vanishing point
    /// at `vanishing` (boards 30 pixels wide at the picture's foot, in two shades), under a plain wall.
    fn boards(vanishing: Vec2) -> RgbaImage {
        RgbaImage::from_fn(300, 200, |x, y| {
            if y < 100 {
                return Rgba([225, 210, 175, 255]);
            }
            // Where this pixel's line through the vanishing point meets the picture's foot.
            let (x, y) = (x as f32, y as f32);
            let at_foot =
                vanishing.x + (x - vanishing.x) * (200.0 - vanishing.y) / (y - vanishing.y);
            if (at_foot / 30.0).floor().rem_euclid(2.0) < 1.0 {
                Rgba([110, 65, 35, 255])
            } else {
                Rgba([150, 95, 55, 255])
            }
        })
    }

    #[test]
    fn the_boards_meet_on_the_horizon() {
        for vanishing in [Vec2::new(150.0, 40.0), Vec2::new(90.0, -60.0)] {
            let horizon = floor_horizon(&boards(vanishing), &[], 100.0).expect("a horizon");
            assert!(
                (horizon - vanishing.y).abs() <= CELL,
                "{horizon} for {vanishing}"
            );
        }
    }

    #[test]
    fn a_floor_without_receding_lines_has_no_horizon() {
        let plain = RgbaImage::from_fn(300, 200, |_, y| match y {
            0..100 => Rgba([225, 210, 175, 255]),
            _ => Rgba([140, 85, 50, 255]),
        });
        assert_eq!(floor_horizon(&plain, &[], 100.0), None);
    }
}
