//! The actuation matrix `B` (`nv × nu`, `τ = B u`) of a model with joint couplings, and the coupled
//! (reduced) coordinates the inverse-dynamics laws run in.
//!
//! Without couplings `B = Sᵀ = [0; I_n]`. A coupling `q_s = m q_p + o` (the NAO's one hip yaw-pitch motor)
//! has one actuator, on the primary: `B`'s columns are the unit vectors of the actuated coordinates
//! (`Model::actuated_dofs`), none for the secondary `s`. The robot's equations of motion are then
//! `M q̈ + h = B u + J_cᵀ λ + gᵀ μ`, `g = e_sᵀ − m e_pᵀ` the coupling's row and `μ` the linkage's internal
//! force, with `g q̈ = 0`. Coupled velocities are `q̇ = G ν`, `ν` all coordinates but the secondaries
//! (`G`'s column of `p` is `e_p + m e_s`, the others unit columns), and `Gᵀ gᵀ = 0`, so multiplying by `Gᵀ`
//! removes `μ`:
//!
//! `M_r ν̈ + h_r = B_r u + J_rᵀ λ`, `M_r = Gᵀ M G`, `h_r = Gᵀ h`, `J_r = J_c G`, `B_r = Gᵀ B = [0; I_nu]`,
//!
//! the unconstrained floating-base form again, with `S_r = [0 I_nu]`: the QR and force laws of
//! `inverse_dynamics` apply to it unchanged and give the motor commands `u` directly (and the contact
//! forces `λ` with the same rows). A `q̈_ref` that keeps the coupling (`g q̈_ref = 0`, which the COG IK's
//! coupling row guarantees) is `G ν̈_ref` with `ν̈_ref` its entries at `ν`'s coordinates.

use crate::model::Model;
use nalgebra::DMatrix;

/// `G` of a model's couplings, applied without forming it.
#[derive(Clone, Debug, PartialEq)]
pub struct Reduction {
    pub nv: usize,
    /// The full coordinate of each reduced one (ascending; `nr` entries).
    pub kept: Vec<usize>,
    /// `(primary's reduced index, secondary's full coordinate, multiplier)` per coupling.
    pub pairs: Vec<(usize, usize, f64)>,
    /// The runs of consecutive full coordinates in `kept`: `(first reduced index, first full coordinate,
    /// length)`.
    runs: Vec<(usize, usize, usize)>,
}

impl Reduction {
    pub fn new(model: &Model) -> Reduction {
        let secondary: Vec<usize> = model.declarations.couplings.iter().map(|c| c.dofs(model).1).collect();
        let kept: Vec<usize> = (0..model.nv).filter(|k| !secondary.contains(k)).collect();
        let pairs = model
            .declarations
            .couplings
            .iter()
            .map(|c| {
                let (p, s) = c.dofs(model);
                (kept.iter().position(|&k| k == p).expect("a primary is kept"), s, c.multiplier)
            })
            .collect();
        let mut runs: Vec<(usize, usize, usize)> = Vec::new();
        for (r, &k) in kept.iter().enumerate() {
            match runs.last_mut() {
                Some((r0, k0, len)) if *k0 + *len == k && *r0 + *len == r => *len += 1,
                _ => runs.push((r, k, 1)),
            }
        }
        Reduction { nv: model.nv, kept, pairs, runs }
    }
    /// Number of reduced coordinates.
    pub fn nr(&self) -> usize {
        self.kept.len()
    }
    /// Whether `G = I` (no coupling).
    pub fn is_identity(&self) -> bool {
        self.pairs.is_empty()
    }
    /// `out = Gᵀ M G` (`nr × nr`, `m` symmetric `nv × nv`).
    pub fn reduce_matrix(&self, m: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        let (nr, nv) = (self.nr(), m.nrows());
        assert!(out.shape() == (nr, nr) && m.ncols() == nv);
        let (ms, os) = (m.as_slice(), out.as_mut_slice());
        // Runs of consecutive coordinates, copied as slices.
        for (c, &kc) in self.kept.iter().enumerate() {
            let src = &ms[kc * nv..(kc + 1) * nv];
            let dst = &mut os[c * nr..(c + 1) * nr];
            for &(r, k, len) in &self.runs {
                dst[r..r + len].copy_from_slice(&src[k..k + len]);
            }
        }
        for &(pr, s, mult) in &self.pairs {
            // Columns: (M G)[:, p] = M[:, p] + m M[:, s]; then rows: Gᵀ (M G)[p, :] += m (M G)[s, :].
            for (r, &kr) in self.kept.iter().enumerate() {
                out[(r, pr)] += mult * m[(kr, s)];
            }
            for (c, &kc) in self.kept.iter().enumerate() {
                out[(pr, c)] += mult * m[(s, kc)];
            }
            out[(pr, pr)] += mult * mult * m[(s, s)];
        }
    }
    /// `out = J G` (`k × nr`, `j` is `k × nv`).
    pub fn reduce_columns(&self, j: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        debug_assert_eq!(out.shape(), (j.nrows(), self.nr()));
        for (c, &kc) in self.kept.iter().enumerate() {
            out.column_mut(c).copy_from(&j.column(kc));
        }
        for &(pr, s, mult) in &self.pairs {
            for r in 0..j.nrows() {
                out[(r, pr)] += mult * j[(r, s)];
            }
        }
    }
    /// `out = Gᵀ f` for a generalized force `f` (`nv`).
    pub fn reduce_force(&self, f: &[f64], out: &mut [f64]) {
        for (r, &k) in self.kept.iter().enumerate() {
            out[r] = f[k];
        }
        for &(pr, s, mult) in &self.pairs {
            out[pr] += mult * f[s];
        }
    }
    /// The reduced coordinates of a coupled velocity or acceleration `x = G ν` (`nv` → `nr`).
    pub fn reduce_motion(&self, x: &[f64], out: &mut [f64]) {
        for (r, &k) in self.kept.iter().enumerate() {
            out[r] = x[k];
        }
    }
    /// `out = G ν` (`nr` → `nv`).
    pub fn expand_motion(&self, nu: &[f64], out: &mut [f64]) {
        for (r, &k) in self.kept.iter().enumerate() {
            out[k] = nu[r];
        }
        for &(pr, s, mult) in &self.pairs {
            out[s] = mult * nu[pr];
        }
    }
    /// `B` (`nv × nu`) of a model: the unit columns of its actuated coordinates.
    pub fn actuation_matrix(model: &Model) -> DMatrix<f64> {
        let dofs = model.actuated_dofs();
        let mut b = DMatrix::zeros(model.nv, dofs.len());
        for (i, &k) in dofs.iter().enumerate() {
            b[(k, i)] = 1.0;
        }
        b
    }
    /// `G` (`nv × nr`), formed (for tests and documentation).
    pub fn matrix(&self) -> DMatrix<f64> {
        let mut g = DMatrix::zeros(self.nv, self.nr());
        for (r, &k) in self.kept.iter().enumerate() {
            g[(k, r)] = 1.0;
        }
        for &(pr, s, mult) in &self.pairs {
            g[(s, pr)] = mult;
        }
        g
    }
    /// `‖g x‖∞` over the couplings: how far `x` (`nv`) is from a coupled motion.
    pub fn violation(&self, x: &[f64]) -> f64 {
        self.pairs.iter().map(|&(pr, s, mult)| (x[s] - mult * x[self.kept[pr]]).abs()).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;
    use crate::model::nao::{nao, nao_with};
    use crate::rng::Rng;

    #[test]
    fn the_reductions_equal_products_with_the_formed_g() {
        let model = nao();
        let red = Reduction::new(&model);
        assert_eq!((red.nv, red.nr()), (32, 31));
        let g = red.matrix();
        let mut rng = Rng::new(4);
        let a = DMatrix::from_fn(32, 32, |_, _| rng.range(-1.0, 1.0));
        let m = &a * a.transpose();
        let mut mr = DMatrix::zeros(31, 31);
        red.reduce_matrix(&m, &mut mr);
        assert!((&mr - g.transpose() * &m * &g).amax() < 1e-12);
        let j = DMatrix::from_fn(12, 32, |_, _| rng.range(-1.0, 1.0));
        let mut jr = DMatrix::zeros(12, 31);
        red.reduce_columns(&j, &mut jr);
        assert!((&jr - &j * &g).amax() < 1e-12);
        let f = DVector::from_fn(32, |_, _| rng.range(-1.0, 1.0));
        let mut gf = DVector::zeros(31);
        red.reduce_force(f.as_slice(), gf.as_mut_slice());
        assert!((gf - g.transpose() * &f).amax() < 1e-12);
        let nu = DVector::from_fn(31, |_, _| rng.range(-1.0, 1.0));
        let mut x = vec![0.0; 32];
        red.expand_motion(nu.as_slice(), &mut x);
        assert!((DVector::from_vec(x.clone()) - &g * &nu).amax() < 1e-15);
        assert_eq!(red.violation(&x), 0.0);
        // Gᵀ B = [0; I]: one actuator per reduced joint coordinate.
        let b = Reduction::actuation_matrix(&model);
        let gtb = g.transpose() * b;
        let mut expected = DMatrix::zeros(31, 25);
        expected.view_mut((6, 0), (25, 25)).fill_with_identity();
        assert_eq!(gtb, expected);
        assert!(Reduction::new(&nao_with(false)).is_identity());
    }
}
