//! The dense products the supernodal solves spend their time in: a group of a supernode's
//! columns (single precision, packed two rows at a time as [`super::narrow`] lays them out)
//! times their values, subtracted from a vector, and the group's conjugate dot products with
//! a vector, subtracted from the values. The arithmetic is in double precision. Where the
//! processor has AVX2 and FMA (looked up once for each solve) a pair of rows is widened and
//! multiplied in one register; elsewhere, one value at a time.

use super::narrow::GROUP;
use faer::{c32, c64};

/// The kernels this processor runs.
#[derive(Clone, Copy, Debug)]
pub struct Kernels {
    /// Whether the processor has AVX2 and FMA: only [`Kernels::detect`] says so.
    avx2: bool,
}

impl Kernels {
    pub fn detect() -> Kernels {
        #[cfg(target_arch = "x86_64")]
        let avx2 = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        Kernels { avx2 }
    }

    /// `target[p][r] −= Σₖ pairs[p·n + k][r]·values[k]` over the pairs of rows p (r = 0, 1),
    /// for a group of n = `values.len()` columns.
    pub fn sub_times(self, target: &mut [[c64; 2]], pairs: &[[c32; 2]], values: &[c64]) {
        match values.len() {
            1 => self.times::<1>(target, pairs, values),
            2 => self.times::<2>(target, pairs, values),
            3 => self.times::<3>(target, pairs, values),
            4 => self.times::<4>(target, pairs, values),
            n => unreachable!("a group holds one to {GROUP} columns, not {n}"),
        }
    }

    /// `values[k] −= Σₚ Σᵣ conj(pairs[p·n + k][r])·vector[p][r]` over the pairs of rows p
    /// (r = 0, 1), for a group of n = `values.len()` columns.
    pub fn sub_dots(self, values: &mut [c64], pairs: &[[c32; 2]], vector: &[[c64; 2]]) {
        match values.len() {
            1 => self.dots::<1>(values, pairs, vector),
            2 => self.dots::<2>(values, pairs, vector),
            3 => self.dots::<3>(values, pairs, vector),
            4 => self.dots::<4>(values, pairs, vector),
            n => unreachable!("a group holds one to {GROUP} columns, not {n}"),
        }
    }

    fn times<const N: usize>(self, target: &mut [[c64; 2]], pairs: &[[c32; 2]], values: &[c64]) {
        let (pairs, values) = (pairs.as_chunks::<N>().0, std::array::from_fn(|k| values[k]));
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `detect` found AVX2 and FMA.
            return unsafe { avx2::sub_times(target, pairs, values) };
        }
        portable::sub_times(target, pairs, values)
    }

    fn dots<const N: usize>(self, values: &mut [c64], pairs: &[[c32; 2]], vector: &[[c64; 2]]) {
        let (pairs, values) = (pairs.as_chunks::<N>().0, values.first_chunk_mut::<N>());
        let values = values.expect("a value for each column");
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `detect` found AVX2 and FMA.
            return unsafe { avx2::sub_dots(values, pairs, vector) };
        }
        portable::sub_dots(values, pairs, vector)
    }
}

/// A single-precision value widened for arithmetic.
#[inline(always)]
pub fn wide(z: c32) -> c64 {
    c64::new(z.re as f64, z.im as f64)
}

/// One value at a time.
mod portable {
    use super::{c32, c64, wide};

    pub fn sub_times<const N: usize>(
        target: &mut [[c64; 2]],
        pairs: &[[[c32; 2]; N]],
        values: [c64; N],
    ) {
        for (rows, columns) in target.iter_mut().zip(pairs) {
            for (column, value) in columns.iter().zip(values) {
                for (t, &l) in rows.iter_mut().zip(column) {
                    *t -= wide(l) * value;
                }
            }
        }
    }

    pub fn sub_dots<const N: usize>(
        values: &mut [c64; N],
        pairs: &[[[c32; 2]; N]],
        vector: &[[c64; 2]],
    ) {
        for (columns, rows) in pairs.iter().zip(vector).rev() {
            for (value, column) in values.iter_mut().zip(columns) {
                for (&l, v) in column.iter().zip(rows) {
                    *value -= wide(l).conj() * v;
                }
            }
        }
    }
}

/// A pair of rows in a 256-bit register: [re₀, im₀, re₁, im₁].
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{c32, c64};
    use std::arch::x86_64::*;

    #[target_feature(enable = "avx2,fma")]
    pub fn sub_times<const N: usize>(
        target: &mut [[c64; 2]],
        pairs: &[[[c32; 2]; N]],
        values: [c64; N],
    ) {
        let mut re = [_mm256_setzero_pd(); N];
        let mut im = [_mm256_setzero_pd(); N];
        for k in 0..N {
            re[k] = _mm256_set1_pd(values[k].re);
            im[k] = _mm256_set1_pd(values[k].im);
        }
        for (rows, columns) in target.iter_mut().zip(pairs) {
            // For l = a + ib and x = c + id, l·x = (a·c − b·d) + i(b·c + a·d): by_re sums
            // [a·c, b·c], by_im sums [a·d, b·d], whose halves are then swapped.
            let (mut by_re, mut by_im) = (_mm256_setzero_pd(), _mm256_setzero_pd());
            for k in 0..N {
                let l = widen(&columns[k]);
                by_re = _mm256_fmadd_pd(l, re[k], by_re);
                by_im = _mm256_fmadd_pd(l, im[k], by_im);
            }
            let product = _mm256_addsub_pd(by_re, _mm256_permute_pd::<0b0101>(by_im));
            store(rows, _mm256_sub_pd(load(rows), product));
        }
    }

    #[target_feature(enable = "avx2,fma")]
    pub fn sub_dots<const N: usize>(
        values: &mut [c64; N],
        pairs: &[[[c32; 2]; N]],
        vector: &[[c64; 2]],
    ) {
        let mut straight = [_mm256_setzero_pd(); N];
        let mut crossed = [_mm256_setzero_pd(); N];
        for (columns, rows) in pairs.iter().zip(vector).rev() {
            let v = load(rows);
            let swapped = _mm256_permute_pd::<0b0101>(v);
            for k in 0..N {
                let l = widen(&columns[k]);
                straight[k] = _mm256_fmadd_pd(l, v, straight[k]);
                crossed[k] = _mm256_fmadd_pd(l, swapped, crossed[k]);
            }
        }
        for k in 0..N {
            // For l = a + ib and v = c + id, conj(l)·v = (a·c + b·d) + i(a·d − b·c):
            // straight sums [a·c, b·d], crossed [a·d, b·c].
            let ([s0, s1, s2, s3], [c0, c1, c2, c3]) = (spill(straight[k]), spill(crossed[k]));
            values[k] -= c64::new(s0 + s1 + s2 + s3, c0 - c1 + c2 - c3);
        }
    }

    /// A pair of single-precision values widened.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn widen(pair: &[c32; 2]) -> __m256d {
        // SAFETY: the pair is four f32 in a row (`Complex` is `repr(C)`), read unaligned.
        _mm256_cvtps_pd(unsafe { _mm_loadu_ps(pair.as_ptr().cast()) })
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn load(pair: &[c64; 2]) -> __m256d {
        // SAFETY: the pair is four f64 in a row, read unaligned.
        unsafe { _mm256_loadu_pd(pair.as_ptr().cast()) }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn store(pair: &mut [c64; 2], value: __m256d) {
        // SAFETY: the pair is four f64 in a row, written unaligned.
        unsafe { _mm256_storeu_pd(pair.as_mut_ptr().cast(), value) }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn spill(value: __m256d) -> [f64; 4] {
        let mut lanes = [0.0; 4];
        // SAFETY: four f64, written unaligned.
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), value) };
        lanes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_group_products_and_dots_are_the_plain_sums() {
        let kernels = [Kernels { avx2: false }, Kernels::detect()];
        for (count, width) in [0, 1, 7, 16]
            .into_iter()
            .flat_map(|c| (1..=GROUP).map(move |w| (c, w)))
        {
            // Pair p, column k, row r.
            let entry = |p: usize, k: usize, r: usize| {
                let t = (p * 31 + k * 7 + r * 3) as f32;
                c32::new((t * 0.37).sin(), (t * 0.11).cos() - 0.5)
            };
            let pairs: Vec<[c32; 2]> = (0..count)
                .flat_map(|p| (0..width).map(move |k| [entry(p, k, 0), entry(p, k, 1)]))
                .collect();
            let vector: Vec<[c64; 2]> = (0..count)
                .map(|p| [0, 1].map(|r| c64::new(p as f64 * 0.25 - 3.0, r as f64 - 0.5)))
                .collect();
            let values: Vec<c64> = (0..width)
                .map(|k| c64::new(1.5 - k as f64, 0.5 * k as f64))
                .collect();
            for kernels in kernels {
                let mut target = vector.clone();
                kernels.sub_times(&mut target, &pairs, &values);
                for (p, rows) in target.iter().enumerate() {
                    for r in 0..2 {
                        let sum: c64 = (0..width).map(|k| wide(entry(p, k, r)) * values[k]).sum();
                        let off = (rows[r] - (vector[p][r] - sum)).norm();
                        assert!(off < 1e-12, "{kernels:?}, {count} × {width}, {p}, {r}");
                    }
                }

                let mut dots = values.clone();
                kernels.sub_dots(&mut dots, &pairs, &vector);
                for (k, dot) in dots.iter().enumerate() {
                    let sum: c64 = (0..count)
                        .flat_map(|p| [0, 1].map(|r| wide(entry(p, k, r)).conj() * vector[p][r]))
                        .sum();
                    let off = (dot - (values[k] - sum)).norm();
                    assert!(off < 1e-12, "{kernels:?}, {count} × {width}, column {k}");
                }
            }
        }
    }
}
