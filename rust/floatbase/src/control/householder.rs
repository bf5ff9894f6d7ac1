//! Householder QR `A = Q [R; 0]` of a tall matrix (Golub & Van Loan, §5.2), kept as its reflections so
//! both `Qᵀ x` and `Q x` are applied without forming `Q`. Written here because nalgebra's QR applies only
//! `Qᵀ` (its reflection signs are private) and allocates per factorization; this one reuses its buffers.

use super::workspace::Mat;
use nalgebra::DMatrix;

#[derive(Clone, Debug, Default)]
pub struct Householder {
    m: usize,
    k: usize,
    /// Reflection vectors `v_j` (column j of an `m × k` column-major array, rows j..m).
    v: Vec<f64>,
    beta: Vec<f64>,
    /// `R` (k × k, upper triangle).
    r: Mat,
    work: Vec<f64>,
}

impl Householder {
    /// Factors `a` (`m × k`, `m ≥ k`).
    pub fn factor(&mut self, a: &DMatrix<f64>) {
        let (m, k) = a.shape();
        self.start(m, k);
        self.work.copy_from_slice(a.as_slice());
        self.finish();
    }

    /// Factors `aᵀ` (`a` is `k × m`, `m ≥ k`) without forming it.
    pub fn factor_transposed(&mut self, a: &DMatrix<f64>) {
        let (k, m) = a.shape();
        self.start(m, k);
        for c in 0..k {
            for r in 0..m {
                self.work[c * m + r] = a[(c, r)];
            }
        }
        self.finish();
    }

    /// Factors the first `k` columns of `a` (`m × ≥k`).
    pub fn factor_columns(&mut self, a: &DMatrix<f64>, k: usize) {
        let m = a.nrows();
        self.start(m, k);
        self.work.copy_from_slice(&a.as_slice()[..m * k]);
        self.finish();
    }

    fn start(&mut self, m: usize, k: usize) {
        assert!(m >= k, "Householder QR needs a tall matrix");
        self.m = m;
        self.k = k;
        // Within the capacity of the largest factorization seen: no allocation.
        self.work.resize(m * k, 0.0);
        self.v.clear();
        self.v.resize(m * k, 0.0);
        self.beta.clear();
    }

    fn finish(&mut self) {
        let (m, k) = (self.m, self.k);
        // Column-major storage: column c is the slice [c m, (c + 1) m).
        let w = &mut self.work[..];
        let vs = &mut self.v[..];
        for j in 0..k {
            let col = &w[j * m + j..(j + 1) * m];
            let norm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
            let alpha = if col[0] >= 0.0 { -norm } else { norm };
            let v = &mut vs[j * m + j..(j + 1) * m];
            v.copy_from_slice(col);
            v[0] -= alpha;
            let vtv: f64 = v.iter().map(|x| x * x).sum();
            let beta = if vtv > 0.0 { 2.0 / vtv } else { 0.0 };
            self.beta.push(beta);
            // Columns j.. of the working matrix: A ← (I − β v vᵀ) A.
            reflect_columns(v, beta, &mut w[j * m..], m, j, k - j);
        }
        let r = self.r.shaped(k, k);
        r.as_mut_slice().fill(0.0);
        for c in 0..k {
            for i in 0..=c {
                r[(i, c)] = w[c * m + i];
            }
        }
    }

    pub fn rows(&self) -> usize {
        self.m
    }
    pub fn rank_rows(&self) -> usize {
        self.k
    }
    pub fn r(&self) -> &DMatrix<f64> {
        &self.r.m
    }

    #[inline]
    fn reflect(&self, j: usize, x: &mut [f64]) {
        let m = self.m;
        let v = &self.v[j * m + j..(j + 1) * m];
        reflect_columns(v, self.beta[j], x, m, j, 1);
    }

    /// `X ← Qᵀ X` for the `count` columns of `x` (column-major, `m` rows each), several at a time.
    pub fn apply_qt_columns(&self, x: &mut [f64], count: usize) {
        let m = self.m;
        for j in 0..self.k {
            reflect_columns(&self.v[j * m + j..(j + 1) * m], self.beta[j], x, m, j, count);
        }
    }

    /// `X ← Q X` for the `count` columns of `x` (column-major, `m` rows each).
    pub fn apply_q_columns(&self, x: &mut [f64], count: usize) {
        let m = self.m;
        for j in (0..self.k).rev() {
            reflect_columns(&self.v[j * m + j..(j + 1) * m], self.beta[j], x, m, j, count);
        }
    }

    /// `x ← Qᵀ x`.
    pub fn apply_qt(&self, x: &mut [f64]) {
        for j in 0..self.k {
            self.reflect(j, x);
        }
    }

    /// `x ← Q x`.
    pub fn apply_q(&self, x: &mut [f64]) {
        for j in (0..self.k).rev() {
            self.reflect(j, x);
        }
    }

    /// `x ← R⁻¹ x` (first `k` entries); false if `R` is singular.
    pub fn solve_r(&self, x: &mut [f64]) -> bool {
        for i in (0..self.k).rev() {
            let mut s = x[i];
            for c in i + 1..self.k {
                s -= self.r.m[(i, c)] * x[c];
            }
            let d = self.r.m[(i, i)];
            if d.abs() < 1e-14 {
                return false;
            }
            x[i] = s / d;
        }
        true
    }

    /// `x ← R⁻ᵀ x` (first `k` entries); false if `R` is singular.
    pub fn solve_rt(&self, x: &mut [f64]) -> bool {
        for i in 0..self.k {
            let mut s = x[i];
            for c in 0..i {
                s -= self.r.m[(c, i)] * x[c];
            }
            let d = self.r.m[(i, i)];
            if d.abs() < 1e-14 {
                return false;
            }
            x[i] = s / d;
        }
        true
    }
}

/// `x_c ← x_c − β v (vᵀ x_c)` on rows `j..m` of the `count` columns `x_c` of `x` (column-major, `m` rows
/// each). Each column's dot product is summed in order, as `Iterator::sum` does, four columns at a time
/// (independent chains the CPU overlaps), so every column gets the bits of the one-at-a-time loop.
#[inline]
fn reflect_columns(v: &[f64], beta: f64, x: &mut [f64], m: usize, j: usize, count: usize) {
    let len = m - j;
    debug_assert_eq!(v.len(), len);
    let mut c = 0;
    while c + 4 <= count {
        let block = &mut x[c * m..(c + 4) * m];
        let (x0, rest) = block.split_at_mut(m);
        let (x1, rest) = rest.split_at_mut(m);
        let (x2, x3) = rest.split_at_mut(m);
        let (x0, x1, x2, x3) = (&mut x0[j..], &mut x1[j..], &mut x2[j..], &mut x3[j..m]);
        let (mut s0, mut s1, mut s2, mut s3) = (-0.0f64, -0.0f64, -0.0f64, -0.0f64);
        for i in 0..len {
            let vi = v[i];
            s0 += vi * x0[i];
            s1 += vi * x1[i];
            s2 += vi * x2[i];
            s3 += vi * x3[i];
        }
        let (f0, f1, f2, f3) = (beta * s0, beta * s1, beta * s2, beta * s3);
        for i in 0..len {
            let vi = v[i];
            x0[i] -= f0 * vi;
            x1[i] -= f1 * vi;
            x2[i] -= f2 * vi;
            x3[i] -= f3 * vi;
        }
        c += 4;
    }
    while c < count {
        let xc = &mut x[c * m + j..(c + 1) * m];
        let mut s = -0.0f64;
        for i in 0..len {
            s += v[i] * xc[i];
        }
        let f = beta * s;
        for i in 0..len {
            xc[i] -= f * v[i];
        }
        c += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use nalgebra::DVector;

    #[test]
    fn q_is_orthogonal_and_reconstructs_the_matrix() {
        let mut rng = Rng::new(5);
        let a = DMatrix::from_fn(9, 4, |_, _| rng.range(-1.0, 1.0));
        let mut h = Householder::default();
        h.factor(&a);
        // Q [R; 0] column by column.
        for c in 0..4 {
            let mut x = vec![0.0; 9];
            for r in 0..=c {
                x[r] = h.r()[(r, c)];
            }
            h.apply_q(&mut x);
            let col = DVector::from_column_slice(&x);
            assert!((col - a.column(c)).amax() < 1e-12);
        }
        let mut y: Vec<f64> = (0..9).map(|_| rng.range(-1.0, 1.0)).collect();
        let y0 = y.clone();
        h.apply_qt(&mut y);
        h.apply_q(&mut y);
        assert!(y.iter().zip(&y0).all(|(a, b)| (a - b).abs() < 1e-12));
    }
}
