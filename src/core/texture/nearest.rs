//! Over a crop's pixels, the nearest of some marked ones and the distance to it
//! (chessboard: a step to any of the eight neighbours is one).

use super::NEIGHBOURS;

/// Where no pixel is marked.
const NONE: u32 = u32::MAX;

/// For every pixel of a `width` × `height` grid, the nearest `marked` pixel, or `None` where
/// none is marked: a breadth-first search outward from all of them at once, each pixel
/// taking the marked pixel of the first pixel of the ring before to reach it. Between marked
/// pixels equally near, the order of the rings (the marked ones in index order) and then
/// [`NEIGHBOURS`]' order decide, and the texture's coordinates depend on it: keep both.
pub fn nearest_marked(width: u32, height: u32, marked: &[bool]) -> Vec<Option<u32>> {
    nearest_marked_to(width, height, marked, None)
}

/// [`nearest_marked`] for the `wanted` pixels: the search stops after the ring that reaches
/// the last of them (the pixels it has not reached are `None`). The texture asks for the
/// pixels under a few thousand vertices near the character, where the whole search would
/// cover the crop's background too.
pub fn nearest_marked_for(
    width: u32,
    height: u32,
    marked: &[bool],
    wanted: impl IntoIterator<Item = usize>,
) -> Vec<Option<u32>> {
    let mut is_wanted = vec![false; marked.len()];
    for i in wanted {
        is_wanted[i] = true;
    }
    nearest_marked_to(width, height, marked, Some(is_wanted))
}

/// The search of [`nearest_marked`], over the whole grid or until each `wanted` pixel is
/// reached.
fn nearest_marked_to(
    width: u32,
    height: u32,
    marked: &[bool],
    wanted: Option<Vec<bool>>,
) -> Vec<Option<u32>> {
    let (w, h) = (width as usize, height as usize);
    let mut nearest: Vec<u32> = (0..w * h)
        .map(|i| if marked[i] { i as u32 } else { NONE })
        .collect();
    let mut ring: Vec<u32> = (0..(w * h) as u32)
        .filter(|&i| marked[i as usize])
        .collect();
    let mut next = Vec::new();
    // Each neighbour's offset in the pixels, for pixels not on the grid's edge.
    let steps = NEIGHBOURS.map(|(dx, dy)| dy as isize * w as isize + dx as isize);
    let mut unreached = wanted.as_ref().map(|wanted| {
        (0..w * h)
            .filter(|&i| wanted[i] && nearest[i] == NONE)
            .count()
    });
    while !ring.is_empty() && unreached != Some(0) {
        for &i in &ring {
            let i = i as usize;
            let (x, y) = (i % w, i / w);
            let seed = nearest[i];
            let mut reach = |n: usize| {
                if nearest[n] == NONE {
                    nearest[n] = seed;
                    next.push(n as u32);
                    if let (Some(unreached), Some(wanted)) = (&mut unreached, &wanted) {
                        *unreached -= wanted[n] as usize;
                    }
                }
            };
            if x > 0 && y > 0 && x + 1 < w && y + 1 < h {
                for step in steps {
                    reach(i.wrapping_add_signed(step));
                }
            } else {
                for (dx, dy) in NEIGHBOURS {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64 {
                        reach(ny as usize * w + nx as usize);
                    }
                }
            }
        }
        std::mem::swap(&mut ring, &mut next);
        next.clear();
    }
    nearest
        .into_iter()
        .map(|n| (n != NONE).then_some(n))
        .collect()
}

/// For every pixel of a `width` × `height` grid, the chessboard distance to the nearest
/// `marked` pixel (`u32::MAX` where none is marked): the distance [`nearest_marked`]'s pixel
/// lies at, in two passes over the grid rather than a search (Rosenfeld and Pfaltz 1966,
/// "Sequential operations in digital picture processing": with the eight neighbours one
/// step each, a pass down taking the least over the four neighbours before and a pass back
/// up over the four after is exact).
pub fn chessboard_distance(width: u32, height: u32, marked: &[bool]) -> Vec<u32> {
    let (w, h) = (width as usize, height as usize);
    let mut distance: Vec<u32> = marked.iter().map(|&m| if m { 0 } else { NONE }).collect();
    if w == 0 {
        return distance;
    }
    // Down: each row from the row above it, then along itself from the left.
    for y in 0..h {
        if y > 0 {
            let (done, rest) = distance.split_at_mut(y * w);
            relax_from(&mut rest[..w], &done[(y - 1) * w..]);
        }
        let row = &mut distance[y * w..(y + 1) * w];
        for x in 1..w {
            row[x] = row[x].min(step(row[x - 1]));
        }
    }
    // Back up: each row from the row below it, then along itself from the right.
    for y in (0..h).rev() {
        if y + 1 < h {
            let (rest, done) = distance.split_at_mut((y + 1) * w);
            relax_from(&mut rest[y * w..], &done[..w]);
        }
        let row = &mut distance[y * w..(y + 1) * w];
        for x in (0..w - 1).rev() {
            row[x] = row[x].min(step(row[x + 1]));
        }
    }
    distance
}

/// Each pixel of `row` no farther than a step past the nearest of its three neighbours in
/// the row `beside` it (above or below). The middle pixels go as whole slices, so that
/// the compiler can vectorise them.
fn relax_from(row: &mut [u32], beside: &[u32]) {
    let w = row.len();
    if w < 3 {
        let near = beside.iter().min().copied().unwrap_or(NONE);
        for d in row {
            *d = (*d).min(step(near));
        }
        return;
    }
    row[0] = row[0].min(step(beside[0].min(beside[1])));
    row[w - 1] = row[w - 1].min(step(beside[w - 2].min(beside[w - 1])));
    let (left, (middle, right)) = (&beside[..w - 2], (&beside[1..w - 1], &beside[2..]));
    for (d, ((&a, &b), &c)) in row[1..w - 1]
        .iter_mut()
        .zip(left.iter().zip(middle).zip(right))
    {
        *d = (*d).min(step(a.min(b).min(c)));
    }
}

/// A distance one step farther (none stays none).
fn step(d: u32) -> u32 {
    d.saturating_add(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_nearest_marked_pixel_is_found() {
        let nearest = nearest_marked(5, 1, &[false, false, true, false, false]);
        assert_eq!(nearest, vec![Some(2); 5]);
        assert_eq!(nearest_marked(2, 1, &[false, false]), vec![None, None]);
        // Wanting only the pixel next to the marked one, the search goes no farther.
        let marked = [false, false, false, true, false, false, false];
        let near = nearest_marked_for(7, 1, &marked, [2]);
        assert_eq!(near, [None, None, Some(3), Some(3), Some(3), None, None]);
    }

    #[test]
    fn wanted_pixels_marked_or_given_twice_stop_the_search_as_soon() {
        let marked = [false, false, false, true, false, false, false];
        let near = nearest_marked_for(7, 1, &marked, [3, 4, 4]);
        assert_eq!(near, [None, None, Some(3), Some(3), Some(3), None, None]);
        assert_eq!(
            nearest_marked_for(7, 1, &marked, [3]),
            marked.map(|m| m.then_some(3))
        );
    }

    #[test]
    fn an_empty_grid_has_no_distances() {
        assert_eq!(chessboard_distance(0, 4, &[]), Vec::<u32>::new());
        assert_eq!(chessboard_distance(4, 0, &[]), Vec::<u32>::new());
        assert_eq!(chessboard_distance(1, 1, &[false]), [u32::MAX]);
    }

    proptest! {
        #[test]
        fn the_distance_is_that_of_the_nearest_marked_pixel(
            width in 1u32..24,
            height in 1u32..24,
            bits in proptest::collection::vec(0u8..20, 576),
        ) {
            // About one pixel in twenty marked, so that distances grow past one.
            let marked: Vec<bool> = bits[..(width * height) as usize].iter().map(|&b| b == 0).collect();
            let nearest = nearest_marked(width, height, &marked);
            let distance = chessboard_distance(width, height, &marked);
            // Wanting every other pixel finds the same nearest ones for those.
            let wanted = (0..width * height).step_by(2).map(|i| i as usize);
            let near = nearest_marked_for(width, height, &marked, wanted.clone());
            for i in wanted {
                prop_assert_eq!(near[i], nearest[i]);
            }
            for i in 0..width * height {
                let expected = nearest[i as usize].map_or(u32::MAX, |j| {
                    (i % width).abs_diff(j % width).max((i / width).abs_diff(j / width))
                });
                prop_assert_eq!(distance[i as usize], expected);
                // And the nearest is as near as any marked pixel.
                let brute = (0..width * height)
                    .filter(|&j| marked[j as usize])
                    .map(|j| (i % width).abs_diff(j % width).max((i / width).abs_diff(j / width)))
                    .min()
                    .unwrap_or(u32::MAX);
                prop_assert_eq!(expected, brute);
            }
        }
    }
}
