//! Floating-base inverse dynamics: joint torques that realize a reference acceleration `q̈_ref` of
//! `M q̈ + h = Sᵀ τ + J_cᵀ λ`, with `S = [0 I_n]` selecting the `n` joints after the 6 base coordinates.
//!
//! **Force-measurement law.** Multiply by `S M⁻¹`: `S q̈ + S M⁻¹ (h − J_cᵀ λ) = (S M⁻¹ Sᵀ) τ`, so
//! `τ = (S M⁻¹ Sᵀ)⁻¹ S q̈_ref + S̄ᵀ (h − J_cᵀ λ)` with `S̄ = M⁻¹ Sᵀ (S M⁻¹ Sᵀ)⁻¹` (the lecture's slide
//! writes the first factor without its inverse). It needs the contact forces `λ`, measured.
//!
//! **QR law** (Mistry, Buchli & Schaal, ICRA 2010). With `J_cᵀ = Q [R; 0]` (`Q` orthonormal, `R` upper
//! triangular `k × k`), `Qᵀ` splits the dynamics into `k` rows that hold `λ`, `S_c Qᵀ (M q̈ + h − Sᵀτ) = R λ`,
//! and `n + 6 − k` rows free of it, `S_u Qᵀ (M q̈ + h) = S_u Qᵀ Sᵀ τ`, `S_u = [0 I]`. Hence
//! `τ = (S_u Qᵀ Sᵀ)⁺ S_u Qᵀ (M q̈_ref + h)` (the minimum-norm torque when the feet leave internal-force
//! freedom) and `λ = R⁻¹ S_c Qᵀ (M q̈_ref + h − Sᵀ τ)`, with no contact force measured. Both need a
//! consistent `q̈_ref`, `J_c q̈_ref + J̇_c v = 0`; [`project_consistent`] makes one.

use super::actuation::Reduction;
use super::householder::Householder;
use super::workspace::{cholesky_in_place, cholesky_solve_vec, resize_vector, Mat, Vector};
use crate::model::Model;
use nalgebra::{Cholesky, DMatrix, DVector};

/// `q̈ ← q̈ − J_c⁺ (J_c q̈ + J̇_c v)`: the nearest acceleration (Euclidean) that keeps the contacts.
pub fn project_consistent(jc: &DMatrix<f64>, drift: &DVector<f64>, qdd: &mut DVector<f64>) {
    if jc.nrows() > 0 {
        ContactQr::new(jc).project_in_place(jc, drift, qdd);
    }
}

/// The result of a floating-base inverse dynamics law: joint torques and the contact forces implied.
#[derive(Clone, Debug, PartialEq)]
pub struct IdSolution {
    /// Joint torques (`n = nv − 6`).
    pub tau: DVector<f64>,
    /// Contact wrenches `[f; n]` of the active contacts, world axes, moments about each contact frame.
    pub lambda: DVector<f64>,
}

/// The QR decomposition `J_cᵀ = Q [R; 0]` of a contact Jacobian, kept as Householder reflections (the full
/// `Q` is applied, never formed), with what the QR law needs from it and the scratch space of its solves
/// (reused: once warmed up on each contact set, factoring and solving allocate nothing).
#[derive(Clone, Debug, Default)]
pub struct ContactQr {
    h: Householder,
    k: usize,
    nv: usize,
    // Scratch.
    residual: Vector,
    full: DVector<f64>,
    b: DVector<f64>,
    qt_b: DVector<f64>,
    units: DMatrix<f64>,
    base_rows: Mat,
    gram: Mat,
    y: Vector,
    st_tau: DVector<f64>,
    lambda_parked: Vec<DVector<f64>>,
    /// The factored `J_c` and what the fast path keeps of it: `J_cᵀ`, the Cholesky factor of `J_c J_cᵀ`,
    /// the QR of the base columns `J_c,b` and the null-space basis `N` of `J_c,bᵀ`.
    jc: Mat,
    jc_t: Mat,
    jjt: Mat,
    jjt_ok: bool,
    h_ready: bool,
    hb: Householder,
    joints: Mat,
    null: Mat,
    g: Mat,
    gtg: Mat,
    lambda_p: Vector,
    r0: DVector<f64>,
    z: Vector,
    null_ok: bool,
}

impl ContactQr {
    pub fn new(jc: &DMatrix<f64>) -> ContactQr {
        let mut c = ContactQr::default();
        c.factor(jc);
        c
    }

    /// Factors `J_c` (reusing the buffers): `J_c J_cᵀ` for the projection; the Householder QR of `J_cᵀ`
    /// only when a solve needs it (the fallbacks).
    pub fn factor(&mut self, jc: &DMatrix<f64>) {
        let (k, nv) = jc.shape();
        self.k = k;
        self.nv = nv;
        self.jc.shaped(k, nv).copy_from(jc);
        self.h_ready = false;
        for buf in [&mut self.full, &mut self.b, &mut self.qt_b, &mut self.st_tau] {
            if buf.len() != nv {
                *buf = DVector::zeros(nv);
            }
        }
        if k > 0 {
            let jc_t = self.jc_t.shaped(nv, k);
            super::workspace::transpose_into(jc, jc_t);
            let jjt = self.jjt.shaped(k, k);
            super::workspace::gram_fma(jc, jjt);
            self.jjt_ok = cholesky_in_place(jjt);
        }
    }

    /// The Householder QR `J_cᵀ = Q [R; 0]` of the factored `J_c`, if not done yet.
    fn ensure_householder(&mut self) {
        if !self.h_ready {
            if self.k > 0 {
                self.h.factor_transposed(&self.jc.m);
            }
            self.h_ready = true;
        }
    }

    fn qt(h: &Householder, k: usize, x: &mut DVector<f64>) {
        if k > 0 {
            h.apply_qt(x.as_mut_slice());
        }
    }

    fn q(h: &Householder, k: usize, x: &mut DVector<f64>) {
        if k > 0 {
            h.apply_q(x.as_mut_slice());
        }
    }

    /// `q̈ ← q̈ − J_c⁺ (J_c q̈ + drift)`, with `J_c⁺ = J_cᵀ (J_c J_cᵀ)⁻¹` (`Q₁ R⁻ᵀ` from the thin factor
    /// `J_cᵀ = Q₁ R` when `J_c J_cᵀ` is not positive definite).
    pub fn project(&self, jc: &DMatrix<f64>, drift: &DVector<f64>, qdd: &mut DVector<f64>) {
        self.clone().project_in_place(jc, drift, qdd);
    }

    /// [`ContactQr::project`] in the factor's scratch space (no allocation).
    pub fn project_in_place(&mut self, jc: &DMatrix<f64>, drift: &DVector<f64>, qdd: &mut DVector<f64>) {
        if self.k == 0 {
            return;
        }
        let residual = self.residual.sized(self.k);
        super::workspace::gemv_into(residual.as_mut_slice(), jc, qdd.as_slice());
        *residual += drift;
        if self.jjt_ok {
            cholesky_solve_vec(&self.jjt.m, residual);
            super::workspace::gemv_sub(qdd.as_mut_slice(), &self.jc_t.m, residual.as_slice());
            return;
        }
        self.ensure_householder();
        let residual = &self.residual.v;
        let full = &mut self.full;
        full.as_mut_slice().fill(0.0);
        full.rows_mut(0, self.k).copy_from(residual);
        if self.h.solve_rt(full.as_mut_slice()) {
            Self::q(&self.h, self.k, full);
            *qdd -= &*full;
        }
    }

    /// The QR law for a consistent `q̈_ref`. With `Q_u` the last `nv − k` columns of `Q`,
    /// `S_u Qᵀ Sᵀ = Q_uᵀ Sᵀ` has Gram matrix `Q_uᵀ Sᵀ S Q_u = I − Bᵀ B` (`B`: the base rows of `Q_u`, as
    /// `Q_uᵀ Q_u = I`), so `τ = (Q_uᵀ Sᵀ)⁺ Q_uᵀ b = S Q_u (I − BᵀB)⁻¹ Q_uᵀ b` without forming `Q_uᵀ Sᵀ`.
    pub fn solve(&self, model: &Model, m: &DMatrix<f64>, h: &DVector<f64>, qdd_ref: &DVector<f64>) -> IdSolution {
        let mut out = IdSolution { tau: DVector::zeros(m.nrows() - base_dofs(model)), lambda: DVector::zeros(self.k) };
        self.clone().solve_into(model, m, h, qdd_ref, &mut out);
        out
    }

    /// [`ContactQr::solve`] into `out` (`out.tau` of `n` entries; `out.lambda` is resized, and allocates
    /// nothing once it has had each size).
    ///
    /// The same torque, computed in the contact forces (`k` unknowns rather than `nv`): the solutions of
    /// `b = Sᵀτ + J_cᵀλ` (`b = M q̈ + h`) are `λ` with `J_c,bᵀ λ = b_b` (the base rows) and
    /// `τ = b_j − J_c,jᵀ λ`. With `J_c,b = Q_b [R_b; 0]`, `λ = λ_p + N y`, `λ_p = Q_b [R_b⁻ᵀ b_b; 0]`, `N`
    /// the last `k − 6` columns of `Q_b`; the minimum-norm `τ` is `r₀ − G y` with `r₀ = b_j − J_c,jᵀ λ_p`,
    /// `G = J_c,jᵀ N` and `GᵀG y = Gᵀ r₀`. The Householder form above is the fallback (no contact, fewer
    /// contact rows than base coordinates, or a singular factor).
    pub fn solve_into(&mut self, model: &Model, m: &DMatrix<f64>, h: &DVector<f64>, qdd_ref: &DVector<f64>, out: &mut IdSolution) {
        let nv = m.nrows();
        let nb = base_dofs(model);
        let n = nv - nb;
        let k = self.k;
        if out.tau.len() != n {
            out.tau = DVector::zeros(n);
        }
        // b = M q̈ + h.
        super::workspace::gemv_into(self.b.as_mut_slice(), m, qdd_ref.as_slice());
        self.b += h;
        self.null_ok = false;
        if k == 0 || nb == 0 || k < nb || !self.solve_in_forces(nb, out) {
            self.solve_householder_into(model, out);
        }
    }

    /// The basis of `null(J_c,bᵀ)` the last solve used (when it solved in the forces with internal
    /// forces free).
    pub(crate) fn null_basis(&self) -> Option<&DMatrix<f64>> {
        if self.null_ok { Some(&self.null.m) } else { None }
    }

    /// The force-space solve; false (nothing written) when a factor is singular.
    fn solve_in_forces(&mut self, nb: usize, out: &mut IdSolution) -> bool {
        self.null_ok = false;
        let (k, nv) = (self.k, self.nv);
        let n = nv - nb;
        let free = k - nb;
        let jc = &self.jc.m;
        self.hb.factor_columns(jc, nb);
        let lp = self.lambda_p.sized(k);
        lp.as_mut_slice().fill(0.0);
        lp.rows_mut(0, nb).copy_from(&self.b.rows(0, nb));
        if !self.hb.solve_rt(lp.as_mut_slice()) {
            return false;
        }
        self.hb.apply_q(lp.as_mut_slice());
        // r₀ = b_j − J_c,jᵀ λ_p.
        let joints = self.joints.shaped(k, n);
        joints.as_mut_slice().copy_from_slice(&jc.as_slice()[k * nb..]);
        if self.r0.len() != n {
            self.r0 = DVector::zeros(n);
        }
        self.r0.copy_from(&self.b.rows(nb, n));
        self.r0.gemv_tr(-1.0, joints, lp, 1.0);
        resize_vector(&mut out.lambda, &mut self.lambda_parked, k);
        if free == 0 {
            out.lambda.copy_from(lp);
            out.tau.copy_from(&self.r0);
            return true;
        }
        let null = self.null.shaped(k, free);
        null.as_mut_slice().fill(0.0);
        for c in 0..free {
            null[(nb + c, c)] = 1.0;
        }
        self.hb.apply_q_columns(null.as_mut_slice(), free);
        self.null_ok = true;
        // G = J_c,jᵀ N, a column at a time from the contiguous columns of J_cᵀ.
        let g = self.g.shaped(n, free);
        let jt = self.jc_t.m.as_slice();
        let ns = null.as_slice();
        for c in 0..free {
            let gc = &mut g.as_mut_slice()[c * n..(c + 1) * n];
            // gc = 0 + Σ_r J_cᵀ[nb.., r] N[r, c], in order of r.
            super::workspace::lincomb(gc, jt, nv, nb, |r| ns[c * k + r], k, true);
        }
        let gtg = self.gtg.shaped(free, free);
        super::workspace::tr_mul_fma(g, g, gtg, true);
        if !cholesky_in_place(gtg) {
            return false;
        }
        let z = self.z.sized(free);
        z.gemv_tr(1.0, g, &self.r0, 0.0);
        cholesky_solve_vec(gtg, z);
        out.lambda.copy_from(lp);
        out.lambda.gemv(1.0, null, z, 1.0);
        out.tau.copy_from(&self.r0);
        super::workspace::gemv_sub(out.tau.as_mut_slice(), g, z.as_slice());
        true
    }

    /// The QR law from the Householder QR of `J_cᵀ`, `b` in `self.b`.
    fn solve_householder_into(&mut self, model: &Model, out: &mut IdSolution) {
        self.ensure_householder();
        let nv = self.nv;
        let nb = base_dofs(model);
        let k = self.k;
        self.qt_b.copy_from(&self.b);
        Self::qt(&self.h, k, &mut self.qt_b);
        let nu = nv - k; // rows free of λ
        if nu > nv - nb {
            let sol = self.solve_dense(model);
            out.tau.copy_from(&sol.tau);
            out.lambda = sol.lambda;
            return;
        }
        // B = rows 0..nb of Q_u: (Qᵀ e_r)[k..] for the base coordinates r.
        let base_rows = self.base_rows.shaped(nb, nu);
        if self.units.shape() != (nv, nb) {
            self.units = DMatrix::zeros(nv, nb);
        }
        self.units.as_mut_slice().fill(0.0);
        for r in 0..nb {
            self.units[(r, r)] = 1.0;
        }
        if k > 0 {
            self.h.apply_qt_columns(self.units.as_mut_slice(), nb);
        }
        for r in 0..nb {
            for c in 0..nu {
                base_rows[(r, c)] = self.units[(k + c, r)];
            }
        }
        let gram = self.gram.shaped(nu, nu);
        super::workspace::tr_mul_fma(base_rows, base_rows, gram, true);
        for c in 0..nu {
            for r in 0..nu {
                gram[(r, c)] = if r == c { 1.0 - gram[(r, c)] } else { 0.0 - gram[(r, c)] };
            }
        }
        if cholesky_in_place(gram) {
            let y = self.y.sized(nu);
            y.copy_from(&self.qt_b.rows(k, nu));
            cholesky_solve_vec(gram, y);
            self.full.as_mut_slice().fill(0.0);
            self.full.rows_mut(k, nu).copy_from(y);
            Self::q(&self.h, k, &mut self.full);
            out.tau.copy_from(&self.full.rows(nb, nv - nb));
            resize_vector(&mut out.lambda, &mut self.lambda_parked, k);
            self.recover_lambda_into(nb, &out.tau, &mut out.lambda);
        } else {
            let sol = self.solve_dense(model);
            out.tau.copy_from(&sol.tau);
            out.lambda = sol.lambda;
        }
    }

    /// `λ = R⁻¹ S_c Qᵀ (b − Sᵀ τ)` into `lambda` (`k` entries), from `Qᵀ b` in `self.qt_b`.
    fn recover_lambda_into(&mut self, nb: usize, tau: &DVector<f64>, lambda: &mut DVector<f64>) {
        if self.k == 0 {
            return;
        }
        let st_tau = &mut self.st_tau;
        st_tau.as_mut_slice().fill(0.0);
        st_tau.rows_mut(nb, self.nv - nb).copy_from(tau);
        Self::qt(&self.h, self.k, st_tau);
        for i in 0..self.k {
            lambda[i] = self.qt_b[i] - st_tau[i];
        }
        if !self.h.solve_r(lambda.as_mut_slice()) {
            lambda.as_mut_slice().fill(0.0);
        }
    }

    /// The law with `Q_uᵀ Sᵀ` formed, for what the Gram shortcut does not cover (no contact: more
    /// λ-free rows than joints, least squares; or a rank-deficient contact set). Allocates.
    fn solve_dense(&mut self, model: &Model) -> IdSolution {
        let nv = self.nv;
        let nb = base_dofs(model);
        let k = self.k;
        let mut qt_st = DMatrix::zeros(nv, nv - nb);
        let mut col = DVector::zeros(nv);
        for c in 0..nv - nb {
            col.as_mut_slice().fill(0.0);
            col[nb + c] = 1.0;
            Self::qt(&self.h, k, &mut col);
            qt_st.set_column(c, &col);
        }
        let a_u = qt_st.rows(k, nv - k).into_owned();
        let tau = pinv_solve(&a_u, &self.qt_b.rows(k, nv - k).into_owned());
        let mut lambda = DVector::zeros(k);
        self.recover_lambda_into(nb, &tau, &mut lambda);
        IdSolution { tau, lambda }
    }
}

/// `x = A⁺ b` for a full-rank `A` (rows ≤ cols: `Aᵀ (A Aᵀ)⁻¹ b`; else `(AᵀA)⁻¹ Aᵀ b`), with the SVD
/// pseudo-inverse as the fallback when `A` is rank deficient.
fn pinv_solve(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let solved = if a.nrows() <= a.ncols() {
        Cholesky::new(a * a.transpose()).map(|ch| a.transpose() * ch.solve(b))
    } else {
        Cholesky::new(a.transpose() * a).map(|ch| ch.solve(&(a.transpose() * b)))
    };
    solved.unwrap_or_else(|| a.clone().svd(true, true).solve(b, 1e-10).unwrap_or_else(|_| DVector::zeros(a.ncols())))
}

/// The QR law: motor commands `u` (`nu`) from `M`, `h`, the contact Jacobian `J_c` (`k × nv`) and a
/// consistent `q̈_ref` (that keeps the model's couplings too; `project_keeping_couplings`). With couplings
/// it runs in the coupled coordinates (`actuation`): `τ = B u`.
pub fn qr_law(model: &Model, m: &DMatrix<f64>, h: &DVector<f64>, jc: &DMatrix<f64>, qdd_ref: &DVector<f64>) -> IdSolution {
    let red = Reduction::new(model);
    if red.is_identity() {
        return ContactQr::new(jc).solve(model, m, h, qdd_ref);
    }
    let r = Reduced::of(&red, m, h, jc, qdd_ref);
    ContactQr::new(&r.jc).solve(model, &r.m, &r.h, &r.qdd)
}

/// The force-measurement law: motor commands `u` from `M`, `h`, `J_c`, the measured contact wrenches `λ`
/// and `q̈_ref` (in the coupled coordinates when the model has couplings).
pub fn force_law(model: &Model, m: &DMatrix<f64>, h: &DVector<f64>, jc: &DMatrix<f64>, lambda: &DVector<f64>, qdd_ref: &DVector<f64>) -> DVector<f64> {
    let mut tau = DVector::zeros(actuated(model));
    let red = Reduction::new(model);
    if red.is_identity() {
        ForceLaw::default().solve(model, m, h, jc, lambda, qdd_ref, &mut tau);
    } else {
        let r = Reduced::of(&red, m, h, jc, qdd_ref);
        ForceLaw::default().solve(model, &r.m, &r.h, &r.jc, lambda, &r.qdd, &mut tau);
    }
    tau
}

/// [`project_consistent`] that also keeps the model's couplings (`g q̈ = 0`): the nearest acceleration in
/// the coupled coordinates `ν` (Euclidean there) with `J_c G ν̈ + J̇_c v = 0`, returned as `G ν̈`.
/// `qdd` must keep the couplings already (the projection moves it within them).
pub fn project_keeping_couplings(model: &Model, jc: &DMatrix<f64>, drift: &DVector<f64>, qdd: &mut DVector<f64>) {
    let red = Reduction::new(model);
    if red.is_identity() {
        return project_consistent(jc, drift, qdd);
    }
    let mut jr = DMatrix::zeros(jc.nrows(), red.nr());
    red.reduce_columns(jc, &mut jr);
    let mut nu = DVector::zeros(red.nr());
    red.reduce_motion(qdd.as_slice(), nu.as_mut_slice());
    project_consistent(&jr, drift, &mut nu);
    red.expand_motion(nu.as_slice(), qdd.as_mut_slice());
}

/// `M_r, h_r, J_r, ν̈` of the coupled coordinates (allocating; the controllers keep buffers instead).
struct Reduced {
    m: DMatrix<f64>,
    h: DVector<f64>,
    jc: DMatrix<f64>,
    qdd: DVector<f64>,
}

impl Reduced {
    fn of(red: &Reduction, m: &DMatrix<f64>, h: &DVector<f64>, jc: &DMatrix<f64>, qdd: &DVector<f64>) -> Reduced {
        let nr = red.nr();
        let mut out = Reduced { m: DMatrix::zeros(nr, nr), h: DVector::zeros(nr), jc: DMatrix::zeros(jc.nrows(), nr), qdd: DVector::zeros(nr) };
        red.reduce_matrix(m, &mut out.m);
        red.reduce_force(h.as_slice(), out.h.as_mut_slice());
        red.reduce_columns(jc, &mut out.jc);
        red.reduce_motion(qdd.as_slice(), out.qdd.as_mut_slice());
        out
    }
}

/// The force-measurement law with its scratch space (no allocation once sized).
///
/// `τ = (S M⁻¹ Sᵀ)⁻¹ [S q̈ + S M⁻¹ (h − J_cᵀ λ)]` needs no inverse of `M`: with `M = [A B; Bᵀ C]`
/// (`A` the base block), `S M⁻¹ Sᵀ = P⁻¹` for the Schur complement `P = C − Bᵀ A⁻¹ B`, and
/// `S M⁻¹ x = P⁻¹ (x_j − Bᵀ A⁻¹ x_b)`, so `τ = P q̈_j + x_j − Bᵀ A⁻¹ x_b`
/// `= C q̈_j + x_j + Bᵀ y` with `y = −A⁻¹ (B q̈_j + x_b)`: the base acceleration the base rows of the
/// dynamics imply, `x = h − J_cᵀ λ`.
#[derive(Clone, Debug, Default)]
pub(crate) struct ForceLaw {
    bias: DVector<f64>,
    a: DMatrix<f64>,
    y: DVector<f64>,
}

impl ForceLaw {
    #[allow(clippy::too_many_arguments)]
    pub fn solve(&mut self, model: &Model, m: &DMatrix<f64>, h: &DVector<f64>, jc: &DMatrix<f64>, lambda: &DVector<f64>, qdd_ref: &DVector<f64>, tau: &mut DVector<f64>) {
        let nv = m.nrows();
        let nb = base_dofs(model);
        let n = nv - nb;
        if self.bias.len() != nv {
            self.bias = DVector::zeros(nv);
            self.a = DMatrix::zeros(nb, nb);
            self.y = DVector::zeros(nb);
        }
        self.bias.copy_from(h);
        if jc.nrows() > 0 {
            self.bias.gemv_tr(-1.0, jc, lambda, 1.0);
        }
        let qj = qdd_ref.rows(nb, n);
        // τ = C q̈_j + x_j (+ Bᵀ y).
        tau.copy_from(&self.bias.rows(nb, n));
        tau.gemv(1.0, &m.view((nb, nb), (n, n)), &qj, 1.0);
        if nb == 0 {
            return;
        }
        self.a.copy_from(&m.view((0, 0), (nb, nb)));
        if !cholesky_in_place(&mut self.a) {
            tau.as_mut_slice().fill(0.0);
            return;
        }
        self.y.copy_from(&self.bias.rows(0, nb));
        self.y.gemv(1.0, &m.view((0, nb), (nb, n)), &qj, 1.0);
        cholesky_solve_vec(&self.a, &mut self.y);
        tau.gemv_tr(-1.0, &m.view((0, nb), (nb, n)), &self.y, 1.0);
    }
}

/// Number of actuators (`Model::nu`: all coordinates but a free-flyer root's six and the couplings'
/// secondaries).
pub fn actuated(model: &Model) -> usize {
    model.nu()
}

/// Number of unactuated base coordinates (a free-flyer root's six, else none).
pub fn base_dofs(model: &Model) -> usize {
    if model.has_floating_base() {
        6
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{crba, nonlinear_effects};
    use crate::control::ContactSet;
    use crate::model::nao::nao;
    use crate::model::Data;
    use crate::rng::Rng;
    use crate::sim::{ActuatorOptions, Sim, SimOptions};
    use crate::spatial::Vec3;

    fn dynamics(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
        crba(model, data, q);
        let m = data.mass_matrix.clone();
        nonlinear_effects(model, data, q, v);
        (m, DVector::from_column_slice(&data.tau))
    }

    fn random_qdd(rng: &mut Rng, nv: usize, scale: f64) -> DVector<f64> {
        DVector::from_fn(nv, |_, _| rng.range(-scale, scale))
    }

    /// A random acceleration that keeps the model's couplings (`G ν̈`).
    fn coupled_qdd(rng: &mut Rng, red: &Reduction, scale: f64) -> DVector<f64> {
        let nu = random_qdd(rng, red.nr(), scale);
        let mut x = DVector::zeros(red.nv);
        red.expand_motion(nu.as_slice(), x.as_mut_slice());
        x
    }

    /// The NAO as the URDF describes it (26 independent joints, `B = Sᵀ`) and as the robot is (one hip
    /// yaw-pitch motor, 25 actuators).
    fn both_naos() -> [Model; 2] {
        [crate::model::nao::nao_with(false), nao()]
    }

    #[test]
    fn qr_law_satisfies_the_equations_of_motion_and_matches_the_force_law() {
        for model in both_naos() {
        let (red, b) = (Reduction::new(&model), Reduction::actuation_matrix(&model));
        let g = red.matrix();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(1);
        let mut feet = ContactSet::nao_feet(&model).unwrap();
        for one_foot in [false, true] {
            feet.active[1] = !one_foot;
            for _ in 0..10 {
                let mut q = crate::model::nao::standing_configuration(&model);
                for x in q[7..].iter_mut() {
                    *x += rng.range(-0.2, 0.2);
                }
                let v: Vec<f64> = (0..model.nv).map(|_| rng.range(-0.5, 0.5)).collect();
                let (m, h) = dynamics(&model, &mut data, &q, &v);
                let mut jc = DMatrix::zeros(0, 0);
                let mut drift = DVector::zeros(0);
                feet.jacobian(&model, &mut data, &q, &mut jc);
                feet.drift(&model, &mut data, &q, &v, &mut drift);
                let mut qdd = coupled_qdd(&mut rng, &red, 2.0);
                project_keeping_couplings(&model, &jc, &drift, &mut qdd);
                assert!((&jc * &qdd + &drift).amax() < 1e-9);
                assert!(red.violation(qdd.as_slice()) < 1e-15);
                let sol = qr_law(&model, &m, &h, &jc, &qdd);
                assert_eq!(sol.tau.len(), model.nu());
                // M q̈ + h = B u + J_cᵀ λ + gᵀ μ: every row along the coupled motions (Gᵀ removes the
                // linkage's μ; G = I without couplings).
                let residual = g.transpose() * (&m * &qdd + &h - &b * &sol.tau - jc.transpose() * &sol.lambda);
                assert!(residual.amax() < 1e-9, "{}", residual.amax());
                let tau_f = force_law(&model, &m, &h, &jc, &sol.lambda, &qdd);
                assert!((&tau_f - &sol.tau).amax() < 1e-8, "{}", (&tau_f - &sol.tau).amax());
                // Redistributing the internal forces keeps the equations of motion and moves λ toward λ_des.
                let desired = DVector::from_fn(jc.nrows(), |_, _| rng.range(-5.0, 5.0));
                let weights = DVector::from_element(jc.nrows(), 1.0);
                let mut moved = sol.clone();
                distribute_internal_forces(&model, &jc, &desired, &weights, &mut moved);
                let residual = g.transpose() * (&m * &qdd + &h - &b * &moved.tau - jc.transpose() * &moved.lambda);
                assert!(residual.amax() < 1e-9, "{}", residual.amax());
                assert!((&moved.lambda - &desired).norm() <= (&sol.lambda - &desired).norm() + 1e-12);
            }
        }
        }
    }

    #[test]
    fn the_schur_force_law_equals_the_dense_inverse_one() {
        // τ = (S M⁻¹ Sᵀ)⁻¹ [S q̈ + S M⁻¹ (h − J_cᵀ λ)] with M⁻¹ formed, the law as first written (in the
        // coupled coordinates, M_r = Gᵀ M G etc., for the coupled NAO).
        for model in both_naos() {
        let g = Reduction::new(&model).matrix();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(3);
        let feet = ContactSet::nao_feet(&model).unwrap();
        let n = model.nu();
        let mut worst: f64 = 0.0;
        for _ in 0..20 {
            let mut q = crate::model::nao::standing_configuration(&model);
            for x in q[7..].iter_mut() {
                *x += rng.range(-0.3, 0.3);
            }
            let v: Vec<f64> = (0..model.nv).map(|_| rng.range(-0.5, 0.5)).collect();
            let (mut m, h) = dynamics(&model, &mut data, &q, &v);
            for k in model.actuated_dofs() {
                m[(k, k)] += 0.005;
            }
            let mut jc = DMatrix::zeros(0, 0);
            feet.jacobian(&model, &mut data, &q, &mut jc);
            let lambda = DVector::from_fn(12, |_, _| rng.range(-20.0, 20.0));
            let qdd = coupled_qdd(&mut rng, &Reduction::new(&model), 2.0);
            let (mr, hr, jr) = (g.transpose() * &m * &g, g.transpose() * &h, &jc * &g);
            // ν̈: q̈ = G ν̈, so ν̈ = (GᵀG)⁻¹ Gᵀ q̈.
            let gtg = g.transpose() * &g;
            let qdd_r = gtg.cholesky().unwrap().solve(&(g.transpose() * &qdd));
            let minv = mr.clone().cholesky().unwrap().inverse();
            let smst = minv.view((6, 6), (n, n)).into_owned();
            let rhs = qdd_r.rows(6, n) + minv.rows(6, n) * (&hr - jr.transpose() * &lambda);
            let dense = smst.cholesky().unwrap().solve(&rhs);
            let tau = force_law(&model, &m, &h, &jc, &lambda, &qdd);
            worst = worst.max((&tau - &dense).amax() / dense.amax());
        }
        eprintln!("{} actuators: Schur vs dense force law: relative difference {worst:.2e}", model.nu());
        assert!(worst < 1e-10, "{worst}");
        }
    }

    /// The wrench `[f; n]` the ground exerts on a sole, moments about the sole frame origin.
    fn sole_wrench(sim: &Sim, geometry: &str, origin: &Vec3) -> DVector<f64> {
        let g = sim.model().geometries.iter().position(|x| x.name == geometry).unwrap();
        let (mut f, mut n) = (Vec3::zeros(), Vec3::zeros());
        for c in sim.contacts().iter().filter(|c| c.contact.geometry == g) {
            f += c.force;
            n += (c.contact.point - origin).cross(&c.force);
        }
        DVector::from_column_slice(&[f.x, f.y, f.z, n.x, n.y, n.z])
    }

    #[test]
    fn qr_torques_realize_the_reference_in_the_simulator_and_predict_its_contact_forces() {
        // Passive drive effects off so the simulator's dynamics are exactly M q̈ + h = Sᵀτ + J_cᵀλ.
        let actuators = ActuatorOptions { damping: 0.0, coulomb: 0.0, armature: 0.0, torque_limits: false, ..ActuatorOptions::default() };
        let options = SimOptions { actuators, joint_stops: false, ..SimOptions::default() };
        for nao in both_naos() {
        let mut sim = Sim::new(nao, options).unwrap();
        let model = sim.model().clone();
        let mut data = Data::new(&model);
        let feet = ContactSet::nao_feet(&model).unwrap();
        let mut rng = Rng::new(2);
        let mut worst = (0.0f64, 0.0f64);
        for _ in 0..10 {
            sim.reset_standing().unwrap();
            // Settle so the contacts carry the weight.
            for _ in 0..5 {
                let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
                let (m, h) = dynamics(&model, &mut data, &q, &v);
                let mut jc = DMatrix::zeros(0, 0);
                feet.jacobian(&model, &mut data, &q, &mut jc);
                let mut qdd = DVector::zeros(model.nv);
                let mut drift = DVector::zeros(0);
                feet.drift(&model, &mut data, &q, &v, &mut drift);
                project_consistent(&jc, &drift, &mut qdd);
                let sol = qr_law(&model, &m, &h, &jc, &qdd);
                sim.step(sol.tau.as_slice()).unwrap();
            }
            let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
            let (m, h) = dynamics(&model, &mut data, &q, &v);
            let mut jc = DMatrix::zeros(0, 0);
            let mut drift = DVector::zeros(0);
            feet.jacobian(&model, &mut data, &q, &mut jc);
            feet.drift(&model, &mut data, &q, &v, &mut drift);
            let mut qdd = coupled_qdd(&mut rng, &Reduction::new(&model), 1.0);
            project_keeping_couplings(&model, &jc, &drift, &mut qdd);
            let sol = qr_law(&model, &m, &h, &jc, &qdd);
            sim.step(sol.tau.as_slice()).unwrap();
            let qdd_sim = (DVector::from_column_slice(sim.v()) - DVector::from_column_slice(&v)) / sim.options().dt;
            let err = (&qdd_sim - &qdd).amax() / qdd.amax();
            let origins: Vec<Vec3> = feet.frames.iter().map(|&f| crate::algorithms::frame_placement(&model, &mut data, &q, f).trans).collect();
            let mut wrench = sole_wrench(&sim, "l_sole", &origins[0]);
            wrench = DVector::from_iterator(12, wrench.iter().copied().chain(sole_wrench(&sim, "r_sole", &origins[1]).iter().copied()));
            let ferr = (&wrench - &sol.lambda).amax() / sol.lambda.amax();
            worst = (worst.0.max(err), worst.1.max(ferr));
            // The force law fed the simulator's forces gives the QR torques back.
            let tau_f = force_law(&model, &m, &h, &jc, &wrench, &qdd);
            assert!((&tau_f - &sol.tau).amax() < 1e-3 * sol.tau.amax().max(1.0), "{}", (&tau_f - &sol.tau).amax());
        }
        eprintln!("{} actuators: qdd relative error {:.2e}, contact wrench relative error {:.2e}", model.nu(), worst.0, worst.1);
        assert!(worst.0 < 1e-3 && worst.1 < 1e-3);
        }
    }
}

/// Moves a solution along its internal forces, toward a desired contact-force distribution.
///
/// Torque changes `Δτ = −J_c,jᵀ Δλ` with `J_c,bᵀ Δλ = 0` (`J_c = [J_c,b J_c,j]`, base and joint
/// columns) leave `M q̈ + h = Sᵀ τ + J_cᵀ λ` satisfied at the same `q̈` and change the contact forces by
/// exactly `Δλ`: they are the internal forces between the contacts (six with two soles, none with one),
/// which the minimum-norm QR solution fixes arbitrarily. With `B` a basis of `null(J_c,bᵀ)` this picks
/// `Δλ = B y`, `y = argmin ‖W^½ (λ + B y − λ_des)‖²` (Righetti, Buchli, Mistry & Schaal, ICRA 2011,
/// optimize the same freedom).
pub fn distribute_internal_forces(model: &Model, jc: &DMatrix<f64>, desired: &DVector<f64>, weights: &DVector<f64>, sol: &mut IdSolution) {
    let red = Reduction::new(model);
    if red.is_identity() {
        return InternalForces::default().distribute(model, jc, desired, weights, sol);
    }
    let mut jr = DMatrix::zeros(jc.nrows(), red.nr());
    red.reduce_columns(jc, &mut jr);
    InternalForces::default().distribute(model, &jr, desired, weights, sol);
}

/// [`distribute_internal_forces`] with its scratch space (no allocation once sized).
#[derive(Clone, Debug, Default)]
pub(crate) struct InternalForces {
    qr: Householder,
    basis: Mat,
    wb: Mat,
    wb_t: Mat,
    lhs: Mat,
    diff: Vector,
    rhs: Vector,
    dl: Vector,
    dtau: DVector<f64>,
}

impl InternalForces {
    pub fn distribute(&mut self, model: &Model, jc: &DMatrix<f64>, desired: &DVector<f64>, weights: &DVector<f64>, sol: &mut IdSolution) {
        self.distribute_with_basis(model, jc, None, desired, weights, sol);
    }

    /// [`InternalForces::distribute`], given the basis of `null(J_c,bᵀ)` when it is at hand (the QR law's,
    /// computed the same way: the same bits).
    pub fn distribute_with_basis(&mut self, model: &Model, jc: &DMatrix<f64>, known: Option<&DMatrix<f64>>, desired: &DVector<f64>, weights: &DVector<f64>, sol: &mut IdSolution) {
        let k = jc.nrows();
        let nv = jc.ncols();
        let nb = base_dofs(model);
        if k <= nb || nb == 0 {
            return;
        }
        let free = k - nb;
        let basis = self.basis.shaped(k, free);
        match known {
            Some(b) if b.shape() == (k, free) => basis.as_mut_slice().copy_from_slice(b.as_slice()),
            _ => {
                // With J_c,b = Q [R; 0], the last k − 6 columns of Q span null(J_c,bᵀ).
                self.qr.factor_columns(jc, nb);
                basis.as_mut_slice().fill(0.0);
                for c in 0..free {
                    basis[(nb + c, c)] = 1.0;
                }
                self.qr.apply_q_columns(basis.as_mut_slice(), free);
            }
        }
        let wb = self.wb.shaped(k, free);
        wb.as_mut_slice().copy_from_slice(basis.as_slice());
        // Row r scaled by its weight (column by column: the same products).
        for col in wb.as_mut_slice().chunks_exact_mut(k) {
            for (x, w) in col.iter_mut().zip(weights.as_slice()) {
                *x *= *w;
            }
        }
        let lhs = self.lhs.shaped(free, free);
        super::workspace::tr_mul_fma(basis, wb, lhs, false);
        let diff = self.diff.sized(k);
        diff.copy_from(&sol.lambda);
        *diff -= desired;
        let wb_t = self.wb_t.shaped(free, k);
        super::workspace::transpose_into(wb, wb_t);
        let rhs = self.rhs.sized(free);
        super::workspace::gemv_into(rhs.as_mut_slice(), wb_t, diff.as_slice());
        rhs.neg_mut();
        if cholesky_in_place(lhs) {
            cholesky_solve_vec(lhs, rhs);
            let dl = self.dl.sized(k);
            super::workspace::gemv_into(dl.as_mut_slice(), basis, rhs.as_slice());
            if self.dtau.len() != nv - nb {
                self.dtau = DVector::zeros(nv - nb);
            }
            // Δτ = J_c,jᵀ Δλ: column by column of J_c,j, as the product with its transpose.
            let cols = &jc.as_slice()[k * nb..];
            for (t, col) in self.dtau.iter_mut().zip(cols.chunks_exact(k)) {
                let mut s = 0.0;
                for (a, d) in col.iter().zip(dl.as_slice()) {
                    s += a * d;
                }
                *t = s;
            }
            sol.tau -= &self.dtau;
            sol.lambda += &*dl;
        }
    }
}
