//! Pieces of a set of pixels, 4-connected: each labelled, the largest, and what of the
//! rest the picture's border reaches. The background estimate and the stick figure's grid
//! both take the character as the largest piece of what they find.

/// The 4-neighbours of pixel `i` inside the picture.
fn neighbours(i: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (i % w, i / w);
    [
        (x > 0).then(|| i - 1),
        (x + 1 < w).then(|| i + 1),
        (y > 0).then(|| i - w),
        (y + 1 < h).then(|| i + w),
    ]
    .into_iter()
    .flatten()
}

/// The pixels outside `walls` that can be reached from the picture's border (4-connected).
pub(crate) fn reached_from_border(walls: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut reached = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w * h)
        .filter(|&i| {
            let (x, y) = (i % w, i / w);
            (x == 0 || y == 0 || x == w - 1 || y == h - 1) && !walls[i]
        })
        .collect();
    for &i in &stack {
        reached[i] = true;
    }
    while let Some(i) = stack.pop() {
        for j in neighbours(i, w, h) {
            if !walls[j] && !reached[j] {
                reached[j] = true;
                stack.push(j);
            }
        }
    }
    reached
}

/// The label of a pixel in no piece.
pub(crate) const NO_PIECE: u32 = u32::MAX;

/// The 4-connected pieces of `set`: each pixel's piece (or [`NO_PIECE`]) and each piece's
/// size.
pub(crate) fn pieces(set: &[bool], w: usize, h: usize) -> (Vec<u32>, Vec<usize>) {
    let mut label = vec![NO_PIECE; w * h];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..w * h {
        if !set[start] || label[start] != NO_PIECE {
            continue;
        }
        let id = sizes.len() as u32;
        let mut size = 0;
        label[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            for j in neighbours(i, w, h) {
                if set[j] && label[j] == NO_PIECE {
                    label[j] = id;
                    stack.push(j);
                }
            }
        }
        sizes.push(size);
    }
    (label, sizes)
}

/// The largest 4-connected piece of `set`.
pub(crate) fn largest_piece(set: &[bool], w: usize, h: usize) -> Vec<bool> {
    let (labels, sizes) = pieces(set, w, h);
    let largest = (0..sizes.len()).max_by_key(|&p| sizes[p]).map(|p| p as u32);
    labels.iter().map(|&l| Some(l) == largest).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holes_are_filled_and_only_the_largest_piece_kept() {
        // A ring with a hole, and a lone cell apart from it.
        let (width, height) = (8, 7);
        let mut covered = vec![false; width * height];
        for y in 1..5 {
            for x in 1..5 {
                covered[y * width + x] = true;
            }
        }
        covered[2 * width + 2] = false;
        covered[5 * width + 6] = true;
        let piece = largest_piece(&covered, width, height);
        assert!(!piece[5 * width + 6]);
        let filled: Vec<bool> = reached_from_border(&piece, width, height)
            .into_iter()
            .map(|outside| !outside)
            .collect();
        assert!(filled[2 * width + 2]);
        assert_eq!(filled.iter().filter(|&&i| i).count(), 16);
    }
}
