//! A quadratic energy over 2D vertex positions, assembled once for a set of pinned vertices,
//! factored for any set of held ones, then minimised for any pinned positions, held places
//! and linear term by one right-hand side and two triangular solves.
//!
//! Positions are complex numbers z = x + iy: the shape energies of the skin fit are sums of
//! |Σ c·z|² with complex coefficients (a rotation by 90° is a product by i), so the energy is
//! z^H·H·z − 2·Re(b^H·z) with H Hermitian over one unknown per vertex — half the work of the
//! equivalent real system over x and y apart, whose 2×2 blocks fill the factor four times as
//! densely. With the pinned vertices c and the free ones f, the minimiser solves
//! H_ff·z_f = b_f − H_fc·z_c; each hold adds w·|Σ c·z − (Σ c)·p|² (a vertex, or an edge's
//! middle, pulled with weight w toward a place p), to H_ff over its free vertices and to
//! the right-hand side with its pinned ones moved across.
//!
//! Holding a vertex only adds to the diagonal, which is always stored, and holding the middle
//! of an edge to the entries of two vertices that share a triangle, so a new set of holds
//! reuses the assembled matrix and its symbolic analysis (the elimination tree, and the
//! fill-reducing ordering, in which the unknowns are numbered so that no factorisation
//! permutes the matrix again) and repeats only the numeric Cholesky factorisation (faer,
//! its simplicial or supernodal kernel, whichever it judges faster for the fill; the
//! supernodal one reads the other triangle, so a copy is turned over first) — or, where a
//! few holds are added to a simplicial factor, updates the factor with them
//! ([`FactoredEnergy::with_holds`]). A supernodal factor is kept in single precision,
//! packed for our own triangular solves, which share the independent subtrees of its
//! elimination tree between two threads ([`super::supernodal`]); a simplicial one is solved
//! by faer's. Another
//! energy over the same mesh and pinned vertices (the as-rigid-as-possible scale
//! adjustment's) shares the pattern and its analysis too ([`EnergyMatrix::with_energy`]).

use super::supernodal::{NarrowFactor, SolvePlan};
use super::{HOLD_WEIGHT, REGULARISATION, SolveError};
use crate::core::buckets::Buckets;
use bevy::math::Vec2;
use faer::{
    Conj, MatMut, Par, Side, c64,
    dyn_stack::{MemBuffer, MemStack, StackReq},
    linalg::cholesky::llt::factor::LltRegularization,
    sparse::{
        SparseColMat, SparseColMatRef, SymbolicSparseColMat, Triplet,
        linalg::{
            SupernodalThreshold, amd,
            cholesky::{
                CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
                SymmetricOrdering, factorize_symbolic_cholesky,
            },
        },
    },
};
use rayon::prelude::*;
use std::sync::Arc;

/// The fewest vertices for which a right-hand side is built and positions are read back on
/// two threads: below that, handing work to another thread costs more than it saves.
const PARALLEL_FROM: usize = 65_536;

/// One triangle's share of H: a Hermitian 3×3 block over its corners.
pub type TriangleBlock = [[c64; 3]; 3];

/// Where each vertex sits in the unknowns.
#[derive(Clone, Copy, Debug)]
enum Slot {
    Free(usize),
    Pinned(usize),
}

/// What every energy over one mesh and one set of pinned vertices shares: where each vertex
/// sits in the unknowns, the sparsity of H_ff and its symbolic analysis.
struct Structure {
    slots: Vec<Slot>,
    /// Each free unknown's vertex.
    free: Vec<u32>,
    pinned_count: usize,
    /// Rest positions, for the regularisation's pull.
    rest: Vec<c64>,
    /// The upper triangle of H_ff, its unknowns numbered in the fill-reducing order.
    pattern: SymbolicSparseColMat<usize>,
    analysis: SymbolicCholesky<usize>,
    /// How a supernodal factor's solves are shared between two threads (none for a
    /// simplicial factor).
    plan: Option<SolvePlan>,
}

impl Structure {
    /// A hold's free unknowns and their coefficients; an error if two of them share no
    /// entry of the pattern (an edge whose ends share no triangle or bridge).
    fn free_terms(&self, hold: [u32; 2]) -> Result<Vec<(usize, f64)>, SolveError> {
        let terms: Vec<(usize, f64)> = hold_terms(hold)
            .into_iter()
            .filter_map(|(v, c)| match self.slots[v as usize] {
                Slot::Free(i) => Some((i, c)),
                Slot::Pinned(_) => None,
            })
            .collect();
        for &(r, _) in &terms {
            for &(c, _) in &terms {
                self.entry(r, c).ok_or(SolveError::HoldOffMesh(hold))?;
            }
        }
        Ok(terms)
    }

    /// Where entry (r, c) of the upper triangle is in the values, if it is in the pattern.
    fn entry(&self, r: usize, c: usize) -> Option<usize> {
        let (r, c) = (r.min(c), r.max(c));
        let range = self.pattern.col_range(c);
        let offset = self.pattern.row_idx()[range.clone()]
            .binary_search(&r)
            .ok()?;
        Some(range.start + offset)
    }
}

/// The assembled energy for one mesh and one set of pinned vertices.
pub struct EnergyMatrix {
    structure: Arc<Structure>,
    /// H_ff's upper triangle in the structure's pattern (with the regularisation on the
    /// diagonal).
    values: Vec<c64>,
    /// H_fc: free unknowns (rows) against pinned ones (columns).
    coupling: SparseColMat<usize, c64>,
}

impl EnergyMatrix {
    /// Assembles H from each triangle's block and the bridges (|z_a − z_b|², so touching
    /// pieces move together), for `pinned` vertices, and analyses its sparsity.
    pub fn assemble(
        rest: &[Vec2],
        triangles: &[[u32; 3]],
        block: impl Fn(usize) -> TriangleBlock,
        bridges: &[[u32; 2]],
        pinned: &[u32],
    ) -> Result<Arc<EnergyMatrix>, SolveError> {
        let kernel = SupernodalThreshold::AUTO;
        EnergyMatrix::assemble_with(rest, triangles, block, bridges, pinned, kernel)
    }

    /// [`EnergyMatrix::assemble`], with faer's choice of factor kernel set (the tests try
    /// both on meshes too small for the supernodal one to be chosen).
    fn assemble_with(
        rest: &[Vec2],
        triangles: &[[u32; 3]],
        block: impl Fn(usize) -> TriangleBlock,
        bridges: &[[u32; 2]],
        pinned: &[u32],
        kernel: SupernodalThreshold,
    ) -> Result<Arc<EnergyMatrix>, SolveError> {
        if pinned.is_empty() {
            return Err(SolveError::Unconstrained);
        }
        let mut slots = vec![Slot::Free(usize::MAX); rest.len()];
        for (k, &v) in pinned.iter().enumerate() {
            slots[v as usize] = Slot::Pinned(k);
        }
        let mut free = Vec::with_capacity(rest.len());
        for (v, slot) in slots.iter_mut().enumerate() {
            if let Slot::Free(index) = slot {
                *index = free.len();
                free.push(v as u32);
            }
        }
        let n = free.len();
        // Each pair of free unknowns that share a triangle or a bridge, and the diagonal.
        let mut links: Vec<(u32, u32)> =
            Vec::with_capacity(n + 3 * triangles.len() + bridges.len());
        links.extend((0..n as u32).map(|c| (c, c)));
        let mut link = |a: u32, b: u32| {
            if let (Slot::Free(r), Slot::Free(c)) = (slots[a as usize], slots[b as usize]) {
                links.push((r.max(c) as u32, r.min(c) as u32));
            }
        };
        for tri in triangles {
            for (i, j) in [(0, 1), (1, 2), (2, 0)] {
                link(tri[i], tri[j]);
            }
        }
        for &[a, b] in bridges {
            link(a, b);
        }
        // The unknowns are numbered in the fill-reducing order (approximate minimum degree)
        // once, so that no factorisation has to permute the matrix again.
        let (order, renumber) = fill_reducing_order(&upper_pattern(n, &links))?;
        let free: Vec<u32> = order.iter().map(|&old| free[old]).collect();
        for slot in &mut slots {
            if let Slot::Free(index) = slot {
                *index = renumber[*index];
            }
        }
        for (c, r) in &mut links {
            let (a, b) = (renumber[*c as usize] as u32, renumber[*r as usize] as u32);
            (*c, *r) = (a.max(b), a.min(b));
        }
        let pattern = upper_pattern(n, &links);
        drop(links);
        let analysis = factorize_symbolic_cholesky(
            pattern.as_ref(),
            Side::Upper,
            SymmetricOrdering::Identity,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: kernel,
                ..Default::default()
            },
        )
        .map_err(|e| SolveError::Factorisation(format!("{e:?}")))?;
        let plan = match analysis.raw() {
            SymbolicCholeskyRaw::Supernodal(symbolic) => Some(SolvePlan::new(symbolic)),
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        let structure = Structure {
            slots,
            free,
            pinned_count: pinned.len(),
            rest: rest
                .iter()
                .map(|p| c64::new(p.x as f64, p.y as f64))
                .collect(),
            pattern,
            analysis,
            plan,
        };
        EnergyMatrix::fill(Arc::new(structure), triangles, block, bridges)
    }

    /// Another energy over the mesh and pinned vertices this one was assembled for (the
    /// same `triangles` and `bridges`): the pattern and its analysis are shared, so only the
    /// values are summed.
    pub fn with_energy(
        &self,
        triangles: &[[u32; 3]],
        block: impl Fn(usize) -> TriangleBlock,
        bridges: &[[u32; 2]],
    ) -> Result<Arc<EnergyMatrix>, SolveError> {
        EnergyMatrix::fill(Arc::clone(&self.structure), triangles, block, bridges)
    }

    /// Sums each triangle's block and the bridges into the structure's pattern and H_fc.
    fn fill(
        structure: Arc<Structure>,
        triangles: &[[u32; 3]],
        block: impl Fn(usize) -> TriangleBlock,
        bridges: &[[u32; 2]],
    ) -> Result<Arc<EnergyMatrix>, SolveError> {
        let slots = &structure.slots;
        let mut values = vec![c64::new(0.0, 0.0); structure.pattern.row_idx().len()];
        let mut coupling: Vec<Triplet<usize, usize, c64>> = Vec::new();
        let mut add = |a: u32, b: u32, value: c64| match (slots[a as usize], slots[b as usize]) {
            // Only the upper triangle of the Hermitian H_ff.
            (Slot::Free(r), Slot::Free(c)) if r <= c => {
                let at = structure
                    .entry(r, c)
                    .expect("the pattern was made from these triangles and bridges");
                values[at] += value;
            }
            (Slot::Free(r), Slot::Pinned(c)) => coupling.push(Triplet::new(r, c, value)),
            _ => {}
        };
        for (t, tri) in triangles.iter().enumerate() {
            let local = block(t);
            for (i, &a) in tri.iter().enumerate() {
                for (j, &b) in tri.iter().enumerate() {
                    if local[i][j] != c64::new(0.0, 0.0) {
                        add(a, b, local[i][j]);
                    }
                }
            }
        }
        let one = c64::new(1.0, 0.0);
        for &[a, b] in bridges {
            add(a, a, one);
            add(b, b, one);
            add(a, b, -one);
            add(b, a, -one);
        }
        for c in 0..structure.free.len() {
            let at = structure
                .entry(c, c)
                .expect("the diagonal is in the pattern");
            values[at] += c64::new(REGULARISATION, 0.0);
        }
        let coupling = SparseColMat::try_new_from_triplets(
            structure.free.len(),
            structure.pinned_count,
            &coupling,
        )
        .map_err(|e| SolveError::Factorisation(format!("{e:?}")))?;
        Ok(Arc::new(EnergyMatrix {
            structure,
            values,
            coupling,
        }))
    }

    /// Factors the energy with `held` places pulled toward places the solve will be given:
    /// a vertex `[v, v]`, or the middle of an edge `[a, b]` (the mean of two vertices that
    /// share a triangle or a bridge; checked where both are free). Pinned vertices in a hold
    /// keep where they must be; a hold given twice pulls twice as hard.
    pub fn factor(self: &Arc<Self>, held: &[[u32; 2]]) -> Result<FactoredEnergy, SolveError> {
        let structure = &self.structure;
        let mut values = self.values.clone();
        for hold in held {
            let terms = structure.free_terms(*hold)?;
            for &(r, cr) in &terms {
                for &(c, cc) in &terms {
                    if r <= c {
                        let at = structure.entry(r, c).expect("checked by free_terms");
                        values[at] += c64::new(HOLD_WEIGHT * cr * cc, 0.0);
                    }
                }
            }
        }
        let analysis = &structure.analysis;
        let mut factor = vec![c64::new(0.0, 0.0); analysis.len_val()];
        let mut scratch =
            scratch(analysis.factorize_numeric_llt_scratch::<c64>(Par::Seq, Default::default()))?;
        analysis
            .factorize_numeric_llt(
                &mut factor,
                SparseColMatRef::new(structure.pattern.as_ref(), &values),
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .map_err(|e| SolveError::Factorisation(format!("{e:?}")))?;
        let factor = match analysis.raw() {
            SymbolicCholeskyRaw::Simplicial(_) => FactorValues::Simplicial(factor),
            SymbolicCholeskyRaw::Supernodal(symbolic) => {
                FactorValues::Supernodal(NarrowFactor::of(symbolic, &factor))
            }
        };
        Ok(FactoredEnergy {
            matrix: Arc::clone(self),
            held: held.to_vec(),
            factor,
        })
    }
}

/// Holds added to a factor by updates rather than a new factorisation, at most. An update
/// walks the elimination tree from its unknowns to the root (an edge's walks two paths), so
/// a round's updates cost in proportion to its holds, where a numeric factorisation costs
/// the same however many there are: the bound comes from the time an update took per hold
/// against a factorisation on the project's test drawings (see docs/findings.md).
pub const UPDATED_HOLDS: usize = 150;

/// L·Lᴴ + w·wᴴ in place, for the lower triangular factor L (columns `col_ptr`, rows
/// `row_idx`, each column's diagonal first, real and positive) and w with the real
/// `entries` (unknown, value): the rank-one Cholesky update in its rotation form (a plane
/// rotation per column, as LINPACK's xCHUD; Gill, Golub, Murray and Saunders 1974, "Methods
/// for modifying matrix factorizations", give it and the LDLᴴ forms), sparse as in Davis
/// and Hager (1999, "Modifying a sparse Cholesky factorization"): only
/// the columns on the paths from w's unknowns up the elimination tree (each column's parent
/// is its first row below the diagonal) change, and L keeps its pattern. `w` is scratch, all
/// zero, and left so.
fn add_rank_one(
    l: &mut [c64],
    col_ptr: &[usize],
    row_idx: &[usize],
    w: &mut [c64],
    entries: &[(usize, f64)],
) {
    // The columns still to visit: the start of each path, then each visited one's parent;
    // paths that meet give the same column twice in a row.
    let mut next: Vec<usize> = Vec::with_capacity(entries.len());
    for &(i, value) in entries {
        w[i] += c64::new(value, 0.0);
        next.push(i);
    }
    let mut last = usize::MAX;
    while let Some(k) = (0..next.len()).min_by_key(|&k| next[k]) {
        let j = next.swap_remove(k);
        if j == last {
            continue;
        }
        last = j;
        let (start, end) = (col_ptr[j], col_ptr[j + 1]);
        let wj = std::mem::replace(&mut w[j], c64::new(0.0, 0.0));
        let d = l[start].re;
        let r = (d * d + wj.norm_sqr()).sqrt();
        // The rotation's cosine is d/r (kept as its reciprocal c), its sine s/c.
        let (c, s) = (r / d, wj / d);
        let cosine = 1.0 / c;
        l[start] = c64::new(r, 0.0);
        for at in start + 1..end {
            let (i, old) = (row_idx[at], l[at]);
            l[at] = (old + s.conj() * w[i]) * cosine;
            w[i] = (w[i] - s * old) * cosine;
        }
        if end - start > 1 {
            next.push(row_idx[start + 1]);
        }
    }
}

/// The upper triangle's pattern over `n` unknowns from (column, row) links with the row at
/// most the column, each given any number of times.
fn upper_pattern(n: usize, links: &[(u32, u32)]) -> SymbolicSparseColMat<usize> {
    let columns = Buckets::of(n, links);
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(links.len() / 2 + n);
    col_ptr.push(0);
    for c in 0..n {
        // Two triangles share each edge: each link once.
        row_idx.extend(columns.distinct(c).map(|r| r as usize));
        col_ptr.push(row_idx.len());
    }
    SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx)
}

/// Working memory for one of faer's steps.
fn scratch(size: StackReq) -> Result<MemBuffer, SolveError> {
    MemBuffer::try_new(size).map_err(|e| SolveError::Factorisation(format!("{e:?}")))
}

/// The approximate minimum degree ordering of a pattern (faer's): each new number's old
/// unknown, and each old unknown's new number.
fn fill_reducing_order(
    pattern: &SymbolicSparseColMat<usize>,
) -> Result<(Vec<usize>, Vec<usize>), SolveError> {
    let n = pattern.ncols();
    let (mut order, mut renumber) = (vec![0usize; n], vec![0usize; n]);
    let mut scratch = scratch(amd::order_scratch::<usize>(n, pattern.compute_nnz()))?;
    amd::order(
        &mut order,
        &mut renumber,
        pattern.as_ref(),
        amd::Control::default(),
        MemStack::new(&mut scratch),
    )
    .map_err(|e| SolveError::Factorisation(format!("{e:?}")))?;
    Ok((order, renumber))
}

/// A hold's vertices and their coefficients: its residual is Σ c·z − (Σ c)·p, one vertex
/// whole or an edge's two halves (its middle's distance from the place). Held twice as
/// hard, edges kept a low-poly template's fits a little more inside the outline but folded
/// more of their triangles (see docs/findings.md).
fn hold_terms([a, b]: [u32; 2]) -> Vec<(u32, f64)> {
    if a == b {
        vec![(a, 1.0)]
    } else {
        vec![(a, 0.5), (b, 0.5)]
    }
}

/// The energy factored for one set of held places.
#[derive(Clone)]
pub struct FactoredEnergy {
    matrix: Arc<EnergyMatrix>,
    held: Vec<[u32; 2]>,
    /// The values of the Cholesky factor L (H_ff = L·Lᴴ) in the structure's analysis.
    factor: FactorValues,
}

/// A factor's values: faer's simplicial ones, or its supernodal ones narrowed for our
/// solves (a supernodal factor is never updated, only factored again).
#[derive(Clone)]
enum FactorValues {
    Simplicial(Vec<c64>),
    Supernodal(NarrowFactor),
}

impl FactoredEnergy {
    /// The energy these factors came from, to factor again with other held places.
    pub fn matrix(&self) -> &Arc<EnergyMatrix> {
        &self.matrix
    }

    /// The bytes of the factor's values: what each solve reads, once forward and once back.
    pub fn factor_bytes(&self) -> usize {
        match &self.factor {
            FactorValues::Simplicial(l) => std::mem::size_of_val(l.as_slice()),
            FactorValues::Supernodal(l) => l.bytes(),
        }
    }

    /// The energy factored with `held` places: where they are these factors' holds and at
    /// most `UPDATED_HOLDS` after them, and the factor is faer's simplicial one (the
    /// supernodal, chosen for large meshes, is factored again), the factor is updated with
    /// each added hold (a rank-one change, w·|Σ c·z|²) rather than computed again.
    pub fn with_holds(&self, held: &[[u32; 2]]) -> Result<FactoredEnergy, SolveError> {
        if self.updatable_with(held).is_some() {
            self.clone().into_holds(held)
        } else {
            self.matrix.factor(held)
        }
    }

    /// [`FactoredEnergy::with_holds`], updating this factor where it is rather than a copy
    /// of it (a fit's holding rounds have no use for the factor before).
    pub fn into_holds(mut self, held: &[[u32; 2]]) -> Result<FactoredEnergy, SolveError> {
        let structure = &self.matrix.structure;
        let (Some(added), SymbolicCholeskyRaw::Simplicial(analysis), FactorValues::Simplicial(l)) = (
            self.updatable_with(held),
            structure.analysis.raw(),
            &mut self.factor,
        ) else {
            return self.matrix.factor(held);
        };
        let pattern = analysis.factor();
        let mut w = vec![c64::new(0.0, 0.0); structure.free.len()];
        for hold in added {
            let terms = structure.free_terms(*hold)?;
            let entries: Vec<(usize, f64)> = terms
                .iter()
                .map(|&(i, c)| (i, HOLD_WEIGHT.sqrt() * c))
                .collect();
            add_rank_one(l, pattern.col_ptr(), pattern.row_idx(), &mut w, &entries);
        }
        self.held = held.to_vec();
        Ok(self)
    }

    /// The holds `held` adds to this factor's, where the factor can be updated with them:
    /// it is simplicial, `held` starts with its holds, and adds at most `UPDATED_HOLDS`.
    fn updatable_with<'h>(&self, held: &'h [[u32; 2]]) -> Option<&'h [[u32; 2]]> {
        let added = held.strip_prefix(self.held.as_slice())?;
        let simplicial = matches!(self.factor, FactorValues::Simplicial(_));
        (simplicial && added.len() <= UPDATED_HOLDS).then_some(added)
    }

    /// Every vertex's position at the minimum, given the pinned vertices' positions, the held
    /// places (each in the order given) and the linear term b, one value per vertex (or
    /// none, for b = 0).
    pub fn solve(
        &self,
        pinned_positions: &[Vec2],
        held_places: &[Vec2],
        linear: &[c64],
    ) -> Result<Vec<Vec2>, SolveError> {
        let m = &self.matrix.structure;
        for (given, expected) in [
            (pinned_positions.len(), m.pinned_count),
            (held_places.len(), self.held.len()),
        ] {
            if given != expected {
                return Err(SolveError::TargetCount { given, expected });
            }
        }
        let complex = |p: Vec2| c64::new(p.x as f64, p.y as f64);
        let mut rhs: Vec<c64> = gather(&m.free, |&v| {
            let mut pull = m.rest[v as usize] * REGULARISATION;
            if let Some(b) = linear.get(v as usize) {
                pull += *b;
            }
            pull
        });
        // Each hold w·|Σ c·z − (Σ c)·p|² pulls its free vertices by w·c·((Σ c)·p − Σ c·z
        // over the pinned ones).
        for (hold, &place) in self.held.iter().zip(held_places) {
            let terms = hold_terms(*hold);
            let weight: f64 = terms.iter().map(|&(_, c)| c).sum();
            let mut target = complex(place) * weight;
            for &(v, c) in &terms {
                if let Slot::Pinned(k) = m.slots[v as usize] {
                    target -= complex(pinned_positions[k]) * c;
                }
            }
            for &(v, c) in &terms {
                if let Slot::Free(i) = m.slots[v as usize] {
                    rhs[i] += target * (HOLD_WEIGHT * c);
                }
            }
        }
        let symbolic = self.matrix.coupling.symbolic();
        let values = self.matrix.coupling.val();
        for (column, &p) in pinned_positions.iter().enumerate() {
            let z = complex(p);
            let range = symbolic.col_range(column);
            for (&row, &h) in symbolic.row_idx()[range.clone()].iter().zip(&values[range]) {
                rhs[row] -= h * z;
            }
        }
        let analysis = &m.analysis;
        match (&self.factor, analysis.raw(), &m.plan) {
            (FactorValues::Simplicial(l), _, _) => {
                let mut scratch = scratch(analysis.solve_in_place_scratch::<c64>(1, Par::Seq))?;
                LltRef::new(analysis, l).solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(&mut rhs, m.free.len(), 1),
                    Par::Seq,
                    MemStack::new(&mut scratch),
                );
            }
            (
                FactorValues::Supernodal(l),
                SymbolicCholeskyRaw::Supernodal(symbolic),
                Some(plan),
            ) => plan.solve_in_place(symbolic, l, &mut rhs),
            (FactorValues::Supernodal(_), ..) => {
                return Err(SolveError::Factorisation(
                    "a supernodal factor without its solve plan".into(),
                ));
            }
        }
        Ok(gather(&m.slots, |slot| match *slot {
            Slot::Free(i) => Vec2::new(rhs[i].re as f32, rhs[i].im as f32),
            Slot::Pinned(k) => pinned_positions[k],
        }))
    }
}

/// `f` of each item, in two halves on two threads for many: each reads from places spread
/// over memory, and two threads wait on them together.
fn gather<T: Sync, U: Send>(items: &[T], f: impl Fn(&T) -> U + Sync + Send) -> Vec<U> {
    if items.len() < PARALLEL_FROM {
        items.iter().map(f).collect()
    } else {
        items
            .par_iter()
            .with_min_len(items.len().div_ceil(2))
            .map(f)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::solve::test_grid::{border, complex_block, grid};

    /// The largest distance between two fits' positions of one vertex.
    fn farthest_apart(a: &[Vec2], b: &[Vec2]) -> f32 {
        a.iter()
            .zip(b)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f32::max)
    }

    #[test]
    fn the_supernodal_factor_solves_as_the_simplicial_one() {
        // A 30 × 30 grid, its border pinned and moved, two vertices and an edge held.
        let (positions, triangles) = grid(30);
        let rest: Vec<Vec2> = positions.iter().map(|p| p.truncate()).collect();
        let pinned = border(30);
        let held = [[100, 100], [455, 455], [310, 311]];
        let places = [
            Vec2::new(50.0, 60.0),
            Vec2::new(120.0, 200.0),
            Vec2::new(90.0, 80.0),
        ];
        let targets: Vec<Vec2> = pinned
            .iter()
            .map(|&v| rest[v as usize] * Vec2::new(1.3, 0.8) + Vec2::new(5.0, -7.0))
            .collect();
        let solve = |kernel| {
            let energy =
                EnergyMatrix::assemble_with(&rest, &triangles, complex_block, &[], &pinned, kernel)
                    .unwrap();
            let factored = energy.factor(&held).unwrap();
            let supernodal = matches!(factored.factor, FactorValues::Supernodal(_));
            (supernodal, factored.solve(&targets, &places, &[]).unwrap())
        };
        let (simplicial, expected) = solve(SupernodalThreshold::FORCE_SIMPLICIAL);
        let (supernodal, found) = solve(SupernodalThreshold::FORCE_SUPERNODAL);
        assert!(!simplicial && supernodal);
        let worst = farthest_apart(&found, &expected);
        // The single-precision factor: about 6·10⁻⁵ px apart here.
        assert!(worst < 1e-3, "{worst}");
        assert!(
            expected
                .iter()
                .zip(&rest)
                .any(|(p, q)| p.distance(*q) > 1.0)
        );
    }

    #[test]
    fn a_factor_updated_with_more_holds_is_the_factor_of_them_all() {
        // A 6 × 6 grid, 10 px apart, its border pinned; each triangle's energy the complex
        // block.
        let (positions, triangles) = grid(6);
        let rest: Vec<Vec2> = positions.iter().map(|p| p.truncate()).collect();
        let pinned = border(6);
        let energy =
            EnergyMatrix::assemble(&rest, &triangles, complex_block, &[], &pinned).unwrap();
        // Updates are made on faer's simplicial factor.
        assert!(matches!(
            energy.structure.analysis.raw(),
            SymbolicCholeskyRaw::Simplicial(_)
        ));
        // Vertex holds, an edge between free vertices and one from a free to a pinned one.
        let first = [[7, 7], [14, 15]];
        let all = [[7, 7], [14, 15], [21, 21], [8, 2], [27, 28]];
        let held_first = energy.factor(&first).unwrap();
        let updated = held_first.with_holds(&all).unwrap();
        let factored = energy.factor(&all).unwrap();
        // Updated where it is, the factor is the copy's to the last bit.
        let (FactorValues::Simplicial(copied), FactorValues::Simplicial(in_place)) = (
            &updated.factor,
            &held_first.into_holds(&all).unwrap().factor,
        ) else {
            panic!("simplicial factors");
        };
        assert_eq!(copied, in_place);
        let (FactorValues::Simplicial(a), FactorValues::Simplicial(b)) =
            (&updated.factor, &factored.factor)
        else {
            panic!("simplicial factors");
        };
        let worst = a
            .iter()
            .zip(b)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst}");
        // And they solve alike.
        let targets: Vec<Vec2> = pinned.iter().map(|&v| rest[v as usize] * 1.5).collect();
        let places: Vec<Vec2> = (0..all.len())
            .map(|k| Vec2::new(20.0, 5.0 * k as f32))
            .collect();
        let (a, b) = (
            updated.solve(&targets, &places, &[]).unwrap(),
            factored.solve(&targets, &places, &[]).unwrap(),
        );
        let moved = farthest_apart(&a, &b);
        assert!(moved < 1e-4, "{moved}");
        // Holds that do not start with these factors' are factored afresh, and a hold whose
        // ends share no triangle is refused either way.
        assert!(updated.with_holds(&[[21, 21]]).is_ok());
        assert!(matches!(
            updated.with_holds(&[[7, 7], [14, 15], [21, 21], [8, 2], [27, 28], [7, 28]]),
            Err(SolveError::HoldOffMesh([7, 28]))
        ));
        assert!(matches!(
            energy.factor(&[[7, 28]]),
            Err(SolveError::HoldOffMesh([7, 28]))
        ));
    }
}
