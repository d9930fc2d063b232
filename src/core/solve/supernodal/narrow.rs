//! A supernodal factor's values as our solves read them: in single precision, and each
//! supernode's columns in groups of up to four, packed so that a solve reads a group in one
//! pass and the groups one after another, the backward solve back to front: each solve
//! reads one stream, which the processor fetches ahead, where over faer's column-major
//! blocks a group's four columns are four short streams a column apart. On the project's
//! subdivided mannequin this packing re-solved faster than faer's blocks did, and reading
//! the backward solve back to front faster than front to back (see docs/findings.md).

use super::{dense::wide, supernode_shape};
use faer::{c32, c64, sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky};
use std::ops::Range;

/// The most columns in a group: a group's broadcast values or sums, with a pair of rows
/// and a pair of the factor's, fit in the sixteen AVX2 registers (11 or 12 of them).
pub const GROUP: usize = 4;

const ZERO: c32 = c32 { re: 0.0, im: 0.0 };

/// A supernodal factor's values, narrowed to single precision: the solves read half the
/// bytes, and their positions stay far within a pixel of faer's double-precision solve on
/// the project's subdivided mannequins (the error grows with the system's condition; see
/// docs/findings.md). A supernodal factor is never updated, only factored again, so nothing
/// is lost by keeping it this way. (Storing each group's diagonal block inverted, so that no
/// triangle is solved column by column, saved little time and put the positions much
/// farther off: the products with the inverse cancel, and lose what single precision
/// keeps.)
#[derive(Clone)]
pub struct NarrowFactor {
    /// Each supernode's width: its columns.
    widths: Vec<usize>,
    /// Each supernode's first group, and past the last.
    first_group: Vec<usize>,
    /// Where each group starts in `values`, and past the last.
    group_start: Vec<usize>,
    /// Each group's triangle and then its pairs of rows (see [`Group`]).
    values: Vec<[c32; 2]>,
}

/// A group of a supernode's columns: their triangle, and the rows below it.
pub struct Group<'a> {
    /// Its columns, counted from the supernode's first.
    pub columns: Range<usize>,
    /// The triangle over its own columns, column by column from the diagonal down (see
    /// [`Group::entry`]), with a zero after it if its length is odd.
    triangle: &'a [c32],
    /// The rows below the triangle, two at a time from [`Group::first_pair`]: for each
    /// pair, the group's columns in turn. The rows of the triangle that fall in the first
    /// pair (its last one, where the width is odd) and the row past the supernode's last
    /// (where its height is odd) are zeros.
    pub pairs: &'a [[c32; 2]],
}

impl Group<'_> {
    /// The first pair of the supernode's rows that [`Group::pairs`] covers.
    pub fn first_pair(&self) -> usize {
        first_row_below(&self.columns) / 2
    }

    /// Solves T·y = b in place for the group's triangle T (the factor's lower one).
    pub fn solve_triangle(&self, values: &mut [c64]) {
        for k in 0..values.len() {
            values[k] *= self.entry(k, k).re as f64;
            for i in k + 1..values.len() {
                values[i] -= wide(self.entry(i, k)) * values[k];
            }
        }
    }

    /// Solves Tᴴ·x = y in place.
    pub fn solve_triangle_transposed(&self, values: &mut [c64]) {
        for k in (0..values.len()).rev() {
            for i in k + 1..values.len() {
                values[k] -= wide(self.entry(i, k)).conj() * values[i];
            }
            values[k] *= self.entry(k, k).re as f64;
        }
    }

    /// The entry in the triangle's row i of column k, counted from the group's first: for
    /// i > k the factor's, for i = k the reciprocal of its diagonal (real).
    fn entry(&self, i: usize, k: usize) -> c32 {
        let n = self.columns.len();
        // Columns 0 to k − 1 hold n, n − 1, …, n − k + 1 entries.
        self.triangle[k * (2 * n + 1 - k) / 2 + i - k]
    }
}

impl NarrowFactor {
    /// The values `l` of a factor laid out as `symbolic` says (faer's: each supernode a
    /// column-major block, its own columns' rows and then the rows below).
    pub fn of(symbolic: &SymbolicSupernodalCholesky<usize>, l: &[c64]) -> NarrowFactor {
        let narrow = |z: c64| c32::new(z.re as f32, z.im as f32);
        let (mut first_group, mut group_start, mut values) = (Vec::new(), vec![0], Vec::new());
        let mut widths = Vec::with_capacity(symbolic.n_supernodes());
        for s in 0..symbolic.n_supernodes() {
            first_group.push(group_start.len() - 1);
            let (width, below) = supernode_shape(symbolic, s);
            widths.push(width);
            let height = width + below;
            let block = &l[symbolic.col_ptr_for_val()[s]..symbolic.col_ptr_for_val()[s + 1]];
            for start in (0..width).step_by(GROUP) {
                let columns = start..(start + GROUP).min(width);
                // The diagonal's reciprocal: the solves multiply instead of waiting on a
                // division at each column.
                let entry = |i: usize, j: usize| match block[j * height + i] {
                    d if i == j => c32::new((1.0 / d.re) as f32, 0.0),
                    l => narrow(l),
                };
                let mut triangle: Vec<c32> = columns
                    .clone()
                    .flat_map(|j| (j..columns.end).map(move |i| entry(i, j)))
                    .collect();
                triangle.resize(triangle.len().next_multiple_of(2), ZERO);
                values.extend(triangle.as_chunks::<2>().0);
                // A row of the group's own columns (the triangle's) or past the last is zero.
                let value = |i: usize, j: usize| match i {
                    i if i < columns.end || i >= height => ZERO,
                    i => narrow(block[j * height + i]),
                };
                for pair in (first_row_below(&columns)..height).step_by(2) {
                    values.extend(
                        columns
                            .clone()
                            .map(|j| [value(pair, j), value(pair + 1, j)]),
                    );
                }
                group_start.push(values.len());
            }
        }
        first_group.push(group_start.len() - 1);
        NarrowFactor {
            widths,
            first_group,
            group_start,
            values,
        }
    }

    /// The bytes of its values: what each solve reads, once forward and once back.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.values.as_slice())
    }

    /// The groups of supernode s, in order.
    pub fn groups(&self, s: usize) -> impl DoubleEndedIterator<Item = Group<'_>> {
        let (first, width) = (self.first_group[s], self.widths[s]);
        (first..self.first_group[s + 1]).map(move |g| {
            let start = (g - first) * GROUP;
            let columns = start..(start + GROUP).min(width);
            let values = &self.values[self.group_start[g]..self.group_start[g + 1]];
            let (triangle, pairs) = values.split_at(triangle_length(columns.len()).div_ceil(2));
            Group {
                columns,
                triangle: triangle.as_flattened(),
                pairs,
            }
        })
    }
}

/// The first row of a group's pairs below its triangle: the pairs of rows start every
/// other row from the supernode's first, and a group's first column is even (groups start
/// every four columns), so the pair holding the triangle's last row where the width is odd.
fn first_row_below(columns: &Range<usize>) -> usize {
    columns.start + columns.len() / 2 * 2
}

/// The entries in the triangle of a group n columns wide.
fn triangle_length(n: usize) -> usize {
    n * (n + 1) / 2
}
