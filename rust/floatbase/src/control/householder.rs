//! Householder QR `A = Q [R; 0]` of a tall matrix (Golub & Van Loan, §5.2), kept as its reflections so
//! both `Qᵀ x` and `Q x` are applied without forming `Q`. Written here because nalgebra's QR applies only
//! `Qᵀ` (its reflection signs are private) and allocates per factorization; this one reuses its buffers.

use nalgebra::DMatrix;

#[derive(Clone, Debug, Default)]
pub struct Householder {
    m: usize,
    k: usize,
    /// Reflection vectors `v_j` (column j, rows j..m), unit first entry implied by storage of all rows.
    v: DMatrix<f64>,
    beta: Vec<f64>,
    /// `R` (k × k, upper triangle).
    r: DMatrix<f64>,
    work: DMatrix<f64>,
}

impl Householder {
    /// Factors `a` (`m × k`, `m ≥ k`).
    pub fn factor(&mut self, a: &DMatrix<f64>) {
        let (m, k) = a.shape();
        assert!(m >= k, "Householder QR needs a tall matrix");
        self.m = m;
        self.k = k;
        if self.work.shape() != (m, k) {
            self.work = DMatrix::zeros(m, k);
            self.v = DMatrix::zeros(m, k);
            self.r = DMatrix::zeros(k, k);
        }
        self.work.copy_from(a);
        self.v.fill(0.0);
        self.beta.clear();
        // Column-major storage: column c is the slice [c m, (c + 1) m).
        let w = self.work.as_mut_slice();
        let vs = self.v.as_mut_slice();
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
            for c in j..k {
                let wc = &mut w[c * m + j..(c + 1) * m];
                let f = beta * v.iter().zip(wc.iter()).map(|(a, b)| a * b).sum::<f64>();
                wc.iter_mut().zip(v.iter()).for_each(|(x, vi)| *x -= f * vi);
            }
        }
        self.r.fill(0.0);
        for c in 0..k {
            for r in 0..=c {
                self.r[(r, c)] = self.work[(r, c)];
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
        &self.r
    }

    #[inline]
    fn reflect(&self, j: usize, x: &mut [f64]) {
        let m = self.m;
        let v = &self.v.as_slice()[j * m + j..(j + 1) * m];
        let x = &mut x[j..m];
        let f = self.beta[j] * v.iter().zip(x.iter()).map(|(a, b)| a * b).sum::<f64>();
        x.iter_mut().zip(v).for_each(|(xi, vi)| *xi -= f * vi);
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
                s -= self.r[(i, c)] * x[c];
            }
            let d = self.r[(i, i)];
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
                s -= self.r[(c, i)] * x[c];
            }
            let d = self.r[(i, i)];
            if d.abs() < 1e-14 {
                return false;
            }
            x[i] = s / d;
        }
        true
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
