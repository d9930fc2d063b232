//! The two triangular solves with a supernodal Cholesky factor (faer's symbolic layout,
//! the values packed our way), the independent branches of its elimination tree shared
//! between two threads.
//!
//! H = L·Lᴴ is solved by L·y = b, then Lᴴ·x = y. In the forward solve a supernode needs the
//! updates of all its descendants in the elimination tree, in the backward one the values of
//! all its ancestors, so subtrees of which none holds an ancestor of another are
//! independent (the tree parallelism of sparse triangular solves; Liu 1990, "The role of
//! elimination trees in sparse factorization"). Where the unknowns are numbered in a
//! postorder of the tree, each subtree is a run of consecutive supernodes and columns, and a
//! thread can be lent its subtrees' part of x. faer's approximate minimum degree ordering
//! postorders its own assembly tree, which is not always the elimination tree: it gave a
//! postorder on the project's subdivided mannequins (see docs/findings.md), and a tree out
//! of postorder is solved in order on one thread.
//!
//! Each supernode is a dense block: the triangle over its own columns, then the rows below.
//! The solves are bound by how fast the factor is read, so its values are kept in single
//! precision ([`NarrowFactor`]) and widened as they are read, in groups of four columns
//! packed in the order the solves read them: the forward solve reads the factor front to
//! back, the backward one back to front, in one stream each. A supernode's values are
//! gathered into a short buffer, a group's columns are applied to it in one pass
//! ([`dense`]: two rows in a register where the processor has AVX2), and its updates are
//! scattered back. A re-solve this way is faster than faer's own solve of its factor, and
//! than ours reading faer's column-major blocks directly (the times are in
//! docs/findings.md; `cargo bench --bench fit -- "one re-solve"` measures it).

mod dense;
mod narrow;

use dense::Kernels;
use faer::{c64, sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky};
use narrow::GROUP;
pub use narrow::NarrowFactor;
use std::ops::Range;

const ZERO: c64 = c64 { re: 0.0, im: 0.0 };

/// Ways of cutting the tree tried, each splitting the heaviest subtree of the last into its
/// children; the best set comes well before. On the project's subdivided mannequins it
/// leaves a small part of the work (the top) to one thread and deals the rest between the
/// two in shares that differ little (the sets found are in docs/findings.md).
const CUTS: usize = 64;

/// How the solves are shared: each thread's subtrees, then the rest (the top of the tree,
/// whose supernodes are the subtrees' ancestors) in order on one thread. Two threads: the
/// solves are partly bound by memory, which two threads read faster than one on the
/// two-core machine the solves were measured on (see docs/findings.md).
#[derive(Debug)]
pub struct SolvePlan {
    /// The subtrees, as runs of supernodes in order, each with the thread (0 or 1) that
    /// solves it.
    branches: Vec<(usize, Range<usize>)>,
    /// The runs of supernodes in no subtree, in order.
    top: Vec<Range<usize>>,
    /// The top's columns.
    top_columns: Vec<usize>,
    /// Each column's place among the top's (`u32::MAX` for the subtrees' columns).
    place: Vec<u32>,
    /// How many of each supernode's rows below are in its own subtree's part of x (all
    /// of them for the top's supernodes); the rest are in the top.
    own_below: Vec<u32>,
}

impl SolvePlan {
    /// Starting from the roots, the heaviest subtree is cut into its children again and
    /// again; each set of subtrees is dealt to the threads heaviest first, to the one with
    /// less work (Graham's longest-processing-time rule), and the set that leaves the
    /// least work to the busier thread, the top's included, is kept. A tree that is not
    /// postordered is solved in order on one thread.
    pub fn new(symbolic: &SymbolicSupernodalCholesky<usize>) -> SolvePlan {
        let count = symbolic.n_supernodes();
        let tree = Tree::of(symbolic);
        let mut branches = Vec::new();
        if tree.is_postordered() {
            // The work before each supernode: the entries read.
            let mut before = Vec::with_capacity(count + 1);
            before.push(0);
            for s in 0..count {
                let (width, below) = supernode_shape(symbolic, s);
                before.push(before[s] + width * (width + 1) / 2 + width * below);
            }
            let subtree = |s: usize| tree.first[s]..s + 1;
            let work = |s: usize| before[s + 1] - before[tree.first[s]];
            let deal = |roots: &[usize]| {
                let mut roots = roots.to_vec();
                roots.sort_by_key(|&s| std::cmp::Reverse(work(s)));
                let (mut dealt, mut loads) = ([Vec::new(), Vec::new()], [0, 0]);
                for s in roots {
                    let thread = usize::from(loads[1] < loads[0]);
                    loads[thread] += work(s);
                    dealt[thread].push(subtree(s));
                }
                (dealt, loads[0].max(loads[1]))
            };
            let (mut roots, mut top_work) = (tree.roots.clone(), 0);
            let mut best = (before[count], None);
            for _ in 0..CUTS {
                let (dealt, busier) = deal(&roots);
                if top_work + busier < best.0 {
                    best = (top_work + busier, Some(dealt));
                }
                let Some((k, &heaviest)) = roots.iter().enumerate().max_by_key(|(_, s)| work(**s))
                else {
                    break;
                };
                if tree.children[heaviest].is_empty() {
                    break;
                }
                roots.swap_remove(k);
                roots.extend(&tree.children[heaviest]);
                top_work += before[heaviest + 1] - before[heaviest];
            }
            if let (_, Some(dealt)) = best {
                branches = (0..2)
                    .flat_map(|thread| dealt[thread].iter().map(move |run| (thread, run.clone())))
                    .collect();
            }
        }
        branches.sort_by_key(|(_, run)| run.start);
        // The top: the gaps between the subtrees.
        let mut top = Vec::new();
        let mut next = 0;
        for (_, run) in &branches {
            if next < run.start {
                top.push(next..run.start);
            }
            next = run.end;
        }
        if next < count {
            top.push(next..count);
        }
        let column = |s: usize| column_of(symbolic, s);
        let top_columns: Vec<usize> = top
            .iter()
            .flat_map(|run| column(run.start)..column(run.end))
            .collect();
        let mut place = vec![u32::MAX; symbolic.nrows()];
        for (k, &c) in top_columns.iter().enumerate() {
            place[c] = k as u32;
        }
        // A top supernode's rows below are all the top's. A subtree's supernode lists its
        // rows below ascending (faer finds them walking up the tree), so its subtree's come
        // before the top's.
        let mut own_below: Vec<u32> = (0..count)
            .map(|s| supernode_shape(symbolic, s).1 as u32)
            .collect();
        for (_, run) in &branches {
            let end = column(run.end);
            for s in run.clone() {
                let below = rows_below(symbolic, s);
                own_below[s] = below.partition_point(|&row| row < end) as u32;
            }
        }
        SolvePlan {
            branches,
            top,
            top_columns,
            place,
            own_below,
        }
    }

    /// Solves L·Lᴴ·x = b in place, for the factor `l` packed from values in `symbolic`'s
    /// layout.
    pub fn solve_in_place(
        &self,
        symbolic: &SymbolicSupernodalCholesky<usize>,
        l: &NarrowFactor,
        x: &mut [c64],
    ) {
        let factor = Factor {
            symbolic,
            l,
            own_below: &self.own_below,
            kernels: Kernels::detect(),
        };
        let mut scratch = Vec::new();
        // Forward: the subtrees side by side, their updates to the top kept apart and then
        // added, then the top in order.
        {
            let [left, right] = self.pieces(symbolic, x);
            let top = self.top_columns.len();
            let (mut left_top, mut right_top) = (vec![ZERO; top], vec![ZERO; top]);
            let forward = |pieces: Vec<Piece>, far: &mut [c64]| {
                let mut scratch = Vec::new();
                for piece in pieces {
                    let rows = Rows::apart(piece.own, piece.start, &mut *far, &self.place);
                    factor.forward(piece.run, rows, &mut scratch);
                }
            };
            rayon::join(
                || forward(left, &mut left_top),
                || forward(right, &mut right_top),
            );
            for ((&c, a), b) in self.top_columns.iter().zip(&left_top).zip(&right_top) {
                x[c] += a + b;
            }
        }
        for run in &self.top {
            factor.forward(run.clone(), Rows::all(x), &mut scratch);
        }
        // Backward: the top the other way round, then the subtrees side by side reading it.
        for run in self.top.iter().rev() {
            factor.backward(run.clone(), Rows::all(x), &mut scratch);
        }
        let top: Vec<c64> = self.top_columns.iter().map(|&c| x[c]).collect();
        let [left, right] = self.pieces(symbolic, x);
        let backward = |pieces: Vec<Piece>| {
            let mut scratch = Vec::new();
            for piece in pieces {
                let rows = Rows::apart(piece.own, piece.start, &top[..], &self.place);
                factor.backward(piece.run, rows, &mut scratch);
            }
        };
        rayon::join(|| backward(left), || backward(right));
    }

    /// Each thread's subtrees with their parts of x.
    fn pieces<'x>(
        &self,
        symbolic: &SymbolicSupernodalCholesky<usize>,
        x: &'x mut [c64],
    ) -> [Vec<Piece<'x>>; 2] {
        let (mut pieces, mut rest, mut at) = ([Vec::new(), Vec::new()], x, 0);
        for &(thread, ref run) in &self.branches {
            let (start, end) = (column_of(symbolic, run.start), column_of(symbolic, run.end));
            let (own, after) = std::mem::take(&mut rest)[start - at..].split_at_mut(end - start);
            pieces[thread].push(Piece {
                run: run.clone(),
                start,
                own,
            });
            (rest, at) = (after, end);
        }
        pieces
    }
}

/// A subtree and its part of x.
struct Piece<'x> {
    run: Range<usize>,
    /// Its first column.
    start: usize,
    own: &'x mut [c64],
}

/// The first column of supernode s, or past the last for s at the end.
fn column_of(symbolic: &SymbolicSupernodalCholesky<usize>, s: usize) -> usize {
    symbolic
        .supernode_begin()
        .get(s)
        .copied()
        .unwrap_or(symbolic.nrows())
}

/// Each supernode's width (its columns) and the count of its rows below them.
pub(super) fn supernode_shape(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    s: usize,
) -> (usize, usize) {
    let width = symbolic.supernode_end()[s] - symbolic.supernode_begin()[s];
    (width, rows_below(symbolic, s).len())
}

/// Supernode s's rows below its columns, ascending.
fn rows_below(symbolic: &SymbolicSupernodalCholesky<usize>, s: usize) -> &[usize] {
    let rows = symbolic.col_ptr_for_row_idx();
    &symbolic.row_idx()[rows[s]..rows[s + 1]]
}

/// The supernodal elimination tree.
struct Tree {
    /// Each supernode's parent: the supernode of its first row below its columns.
    parent: Vec<Option<usize>>,
    /// The first supernode of each one's subtree.
    first: Vec<usize>,
    roots: Vec<usize>,
    /// Each supernode's children, in order.
    children: Vec<Vec<usize>>,
}

impl Tree {
    fn of(symbolic: &SymbolicSupernodalCholesky<usize>) -> Tree {
        let count = symbolic.n_supernodes();
        let mut supernode_of = vec![0; symbolic.nrows()];
        for s in 0..count {
            supernode_of[symbolic.supernode_begin()[s]..symbolic.supernode_end()[s]].fill(s);
        }
        let parent: Vec<Option<usize>> = (0..count)
            .map(|s| {
                rows_below(symbolic, s)
                    .first()
                    .map(|&row| supernode_of[row])
            })
            .collect();
        let mut first: Vec<usize> = (0..count).collect();
        let (mut roots, mut children) = (Vec::new(), vec![Vec::new(); count]);
        for s in 0..count {
            match parent[s] {
                Some(p) => {
                    first[p] = first[p].min(first[s]);
                    children[p].push(s);
                }
                None => roots.push(s),
            }
        }
        Tree {
            parent,
            first,
            roots,
            children,
        }
    }

    /// Whether every parent comes after its children and every subtree is a run: then the
    /// subtree of s is `first[s]..=s`, and holds s − first[s] + 1 supernodes.
    fn is_postordered(&self) -> bool {
        let mut size = vec![1usize; self.parent.len()];
        for s in 0..self.parent.len() {
            if let Some(p) = self.parent[s] {
                if p <= s {
                    return false;
                }
                size[p] += size[s];
            }
        }
        (0..size.len()).all(|s| s + 1 - self.first[s] == size[s])
    }
}

/// The part of x a run of supernodes reads and writes: its own columns, from `start`, and
/// its ancestors' in the top (in `far`, each column at its `place`).
struct Rows<'a, Far> {
    own: &'a mut [c64],
    start: usize,
    far: Far,
    place: &'a [u32],
}

impl<'a, Far: Default> Rows<'a, Far> {
    /// All of x as its own, for the top's supernodes: every row below them is the top's, so
    /// [`SolvePlan::own_below`] counts them all and `far` is never read.
    fn all(x: &'a mut [c64]) -> Self {
        Rows::apart(x, 0, Far::default(), &[])
    }

    fn apart(own: &'a mut [c64], start: usize, far: Far, place: &'a [u32]) -> Self {
        Rows {
            own,
            start,
            far,
            place,
        }
    }
}

/// A narrowed factor with its symbolic layout (the supernodes' columns and rows below), how
/// many of each supernode's rows below are in its own part of x, and the kernels to solve
/// with.
struct Factor<'a> {
    symbolic: &'a SymbolicSupernodalCholesky<usize>,
    l: &'a NarrowFactor,
    /// [`SolvePlan::own_below`].
    own_below: &'a [u32],
    kernels: Kernels,
}

impl Factor<'_> {
    /// Supernode s: its first column, its width and its rows below.
    fn supernode(&self, s: usize) -> (usize, usize, &[usize]) {
        let symbolic = self.symbolic;
        let (width, _) = supernode_shape(symbolic, s);
        (
            symbolic.supernode_begin()[s],
            width,
            rows_below(symbolic, s),
        )
    }

    /// L·y = b over a run of supernodes, in order. Each supernode's values are worked on in
    /// `work`, two rows to a pair: its own columns' and then (negated) the updates to the
    /// rows below, which are added to them at the end.
    fn forward(&self, run: Range<usize>, rows: Rows<&mut [c64]>, work: &mut Vec<[c64; 2]>) {
        for s in run {
            let (start, width, below) = self.supernode(s);
            let height = width + below.len();
            work.clear();
            work.resize(height.div_ceil(2), [ZERO; 2]);
            let own = &mut rows.own[start - rows.start..][..width];
            work.as_flattened_mut()[..width].copy_from_slice(own);
            for group in self.l.groups(s) {
                let n = group.columns.len();
                let mut values = [ZERO; GROUP];
                values[..n].copy_from_slice(&work.as_flattened()[group.columns.clone()]);
                group.solve_triangle(&mut values[..n]);
                work.as_flattened_mut()[group.columns.clone()].copy_from_slice(&values[..n]);
                let first = group.first_pair();
                self.kernels
                    .sub_times(&mut work[first..], group.pairs, &values[..n]);
            }
            let work = work.as_flattened();
            own.copy_from_slice(&work[..width]);
            let updates = &work[width..height];
            let own_rows = self.own_below[s] as usize;
            for (&row, &u) in below[..own_rows].iter().zip(&updates[..own_rows]) {
                rows.own[row - rows.start] += u;
            }
            for (&row, &u) in below[own_rows..].iter().zip(&updates[own_rows..]) {
                rows.far[rows.place[row] as usize] += u;
            }
        }
    }

    /// Lᴴ·x = y over a run of supernodes, in reverse order. Each supernode's values are
    /// worked on in `work`, two rows to a pair: its own columns' and then the rows below.
    fn backward(&self, run: Range<usize>, rows: Rows<&[c64]>, work: &mut Vec<[c64; 2]>) {
        for s in run.rev() {
            let (start, width, below) = self.supernode(s);
            let height = width + below.len();
            let own_rows = self.own_below[s] as usize;
            work.clear();
            work.resize(height.div_ceil(2), [ZERO; 2]);
            {
                let work = work.as_flattened_mut();
                work[..width].copy_from_slice(&rows.own[start - rows.start..][..width]);
                let (near, far) = work[width..height].split_at_mut(own_rows);
                for (w, &row) in near.iter_mut().zip(&below[..own_rows]) {
                    *w = rows.own[row - rows.start];
                }
                for (w, &row) in far.iter_mut().zip(&below[own_rows..]) {
                    *w = rows.far[rows.place[row] as usize];
                }
            }
            for group in self.l.groups(s).rev() {
                let n = group.columns.len();
                let mut values = [ZERO; GROUP];
                values[..n].copy_from_slice(&work.as_flattened()[group.columns.clone()]);
                self.kernels
                    .sub_dots(&mut values[..n], group.pairs, &work[group.first_pair()..]);
                group.solve_triangle_transposed(&mut values[..n]);
                work.as_flattened_mut()[group.columns.clone()].copy_from_slice(&values[..n]);
            }
            rows.own[start - rows.start..][..width].copy_from_slice(&work.as_flattened()[..width]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::solve::test_grid::{complex_block, grid};
    use faer::{
        Conj, Mat, Par, Side,
        dyn_stack::{MemBuffer, MemStack},
        sparse::{
            SparseColMat, Triplet,
            linalg::{
                SupernodalThreshold,
                cholesky::{
                    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
                    SymmetricOrdering, factorize_symbolic_cholesky,
                },
            },
        },
    };

    /// The upper triangle of a Hermitian positive definite matrix over `copies` separate
    /// 40 × 40 grids, vertex v numbered `number(v)`: each triangle's complex block and a
    /// small shift.
    fn grid_matrix(copies: usize, number: impl Fn(usize) -> usize) -> SparseColMat<usize, c64> {
        let (positions, triangles) = grid(40);
        let n = copies * positions.len();
        let mut triplets: Vec<Triplet<usize, usize, c64>> = (0..n)
            .map(|v| Triplet::new(v, v, c64::new(0.1, 0.0)))
            .collect();
        for copy in 0..copies {
            let offset = copy * positions.len();
            for (t, tri) in triangles.iter().enumerate() {
                let block = complex_block(t);
                for a in 0..3 {
                    for b in 0..3 {
                        let [r, c] = [tri[a], tri[b]].map(|v| number(offset + v as usize));
                        if r <= c {
                            triplets.push(Triplet::new(r, c, block[a][b]));
                        }
                    }
                }
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &triplets).unwrap()
    }

    /// Solves with faer and with the plan (in the analysis' numbering) and gives the
    /// largest difference between them, relative to the largest value, the plan, and each
    /// supernode's width and height.
    fn compare(
        matrix: &SparseColMat<usize, c64>,
        ordering: SymmetricOrdering<'_, usize>,
    ) -> (f64, SolvePlan, Vec<(usize, usize)>) {
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let analysis: SymbolicCholesky<usize> =
            factorize_symbolic_cholesky(matrix.symbolic(), Side::Upper, ordering, params).unwrap();
        let mut values = vec![ZERO; analysis.len_val()];
        let mut scratch = MemBuffer::new(
            analysis.factorize_numeric_llt_scratch::<c64>(Par::Seq, Default::default()),
        );
        let llt = analysis
            .factorize_numeric_llt(
                &mut values,
                matrix.as_ref(),
                Side::Upper,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .unwrap();
        let n = matrix.nrows();
        let b = Mat::<c64>::from_fn(n, 1, |i, _| c64::new((i % 13) as f64 - 6.0, (i % 5) as f64));
        let mut expected = b.clone();
        let mut scratch = MemBuffer::new(analysis.solve_in_place_scratch::<c64>(1, Par::Seq));
        llt.solve_in_place_with_conj(
            Conj::No,
            expected.as_mut(),
            Par::Seq,
            MemStack::new(&mut scratch),
        );
        let SymbolicCholeskyRaw::Supernodal(supernodal) = analysis.raw() else {
            panic!("forced supernodal");
        };
        let plan = SolvePlan::new(supernodal);
        // The plan works in the analysis' numbering: new unknown i is old unknown order[i].
        let order: Vec<usize> = match analysis.perm() {
            Some(perm) => perm.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        let mut x: Vec<c64> = order.iter().map(|&old| b[(old, 0)]).collect();
        plan.solve_in_place(supernodal, &NarrowFactor::of(supernodal, &values), &mut x);
        let worst = order
            .iter()
            .zip(&x)
            .map(|(&old, z)| (z - expected[(old, 0)]).norm())
            .fold(0.0, f64::max);
        let largest = (0..n).map(|i| expected[(i, 0)].norm()).fold(0.0, f64::max);
        let shapes = (0..supernodal.n_supernodes())
            .map(|s| supernode_shape(supernodal, s))
            .map(|(width, below)| (width, width + below))
            .collect();
        (worst / largest, plan, shapes)
    }

    #[test]
    fn solves_as_faer_does_with_the_subtrees_on_two_threads() {
        let (worst, plan, shapes) = compare(&grid_matrix(1, |v| v), SymmetricOrdering::Amd);
        assert!(worst < 1e-6, "{worst}");
        // The packing's cases are all there: supernodes of one group of 1, 2 or 3 columns,
        // supernodes of several groups whose last holds 1, 2, 3 or 4, and odd and even
        // heights.
        for (part, last) in [(1, 1), (2, 2), (3, 3), (5, 1), (6, 2), (7, 3), (8, 4)] {
            assert!(
                shapes
                    .iter()
                    .any(|&(w, _)| w >= part && (w - 1) % GROUP + 1 == last),
                "no supernode of {part}+ columns ending in a group of {last}: {shapes:?}"
            );
        }
        assert!((0..2).all(|odd| shapes.iter().any(|&(_, h)| h % 2 == odd)));
        // The minimum degree ordering's tree is postordered and branches: both threads
        // have subtrees, and the top is a small part.
        assert!(
            (0..2).all(|thread| plan.branches.iter().any(|(t, _)| *t == thread)),
            "{plan:?}"
        );
        assert!(
            plan.top_columns.len() < 1600 / 4,
            "{}",
            plan.top_columns.len()
        );
    }

    #[test]
    fn a_tree_out_of_postorder_is_solved_in_order() {
        // Vertices numbered by a stride through the grid: the tree's subtrees are not runs.
        let matrix = grid_matrix(1, |v| v * 7 % 1600);
        let (worst, plan, _) = compare(&matrix, SymmetricOrdering::Identity);
        assert!(worst < 1e-6, "{worst}");
        assert!(plan.branches.is_empty(), "{plan:?}");
    }

    #[test]
    fn a_forest_is_dealt_tree_by_tree() {
        // Two separate grids: two trees, one for each thread, and no top.
        let (worst, plan, _) = compare(&grid_matrix(2, |v| v), SymmetricOrdering::Amd);
        assert!(worst < 1e-6, "{worst}");
        assert!(
            (0..2).all(|thread| plan.branches.iter().any(|(t, _)| *t == thread)),
            "{plan:?}"
        );
        assert!(plan.top_columns.is_empty(), "{plan:?}");
    }
}
