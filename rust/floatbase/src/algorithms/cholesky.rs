//! Sparse factorization `M = Lᵀ D L` of the joint-space inertia matrix exploiting branch-induced sparsity
//! (Featherstone, "Efficient factorization of the joint-space inertia matrix for branched kinematic
//! trees", IJRR 2005): `L` is unit lower triangular with `L[k, i] ≠ 0` only for `i` an ancestor of `k`
//! in the tree of coordinates, so factoring and solving cost O(n·depth) instead of O(n³).

use crate::model::{Data, Model};

/// Factors `data.mass_matrix` into `data.mass_factor` (call `crba` first).
pub fn decompose(model: &Model, data: &mut Data) {
    data.mass_factor.copy_from(&data.mass_matrix);
    factor(model, &mut data.mass_factor);
}

/// Factors a matrix with the sparsity of `model`'s mass matrix in place (`Lᵀ D L`, as [`decompose`]).
pub fn factor(model: &Model, h: &mut nalgebra::DMatrix<f64>) {
    let nv = model.nv;
    assert_eq!(h.shape(), (nv, nv), "the factored matrix must be nv × nv");
    let h = h.as_mut_slice();
    for k in (0..nv).rev() {
        let anc = &model.dof_ancestors[k];
        let dk = h[k * nv + k];
        for (m, &i) in anc.iter().enumerate() {
            let a = h[i * nv + k] / dk; // H[k, i]
            // H[i, j] -= a H[k, j] for j = i and its ancestors, kept symmetric in the lower triangle.
            for &j in &anc[m..] {
                debug_assert!(i < nv && j < nv && k < nv);
                // SAFETY: `dof_ancestors` holds coordinates < nv (built by `Model::add_joint`) and
                // `h` is nv × nv, so both indices are < nv².
                unsafe {
                    let hkj = *h.get_unchecked(j * nv + k);
                    *h.get_unchecked_mut(j * nv + i) -= a * hkj;
                }
            }
            h[i * nv + k] = a;
        }
    }
}

/// `b ← L⁻ᵀ b`.
#[inline]
pub fn solve_lt(model: &Model, data: &Data, b: &mut [f64]) {
    let nv = model.nv;
    let h = data.mass_factor.as_slice();
    let b = &mut b[..nv];
    assert_eq!(h.len(), nv * nv);
    for i in (0..nv).rev() {
        let bi = b[i];
        if bi != 0.0 {
            let li = &h[i..];
            for &j in &model.dof_ancestors[i] {
                debug_assert!(j < i);
                // SAFETY: `dof_ancestors[i]` holds coordinates j < i < nv (built by `Model::add_joint`),
                // so `j < b.len()` and `j nv < li.len() = nv² − i`.
                unsafe {
                    *b.get_unchecked_mut(j) -= *li.get_unchecked(j * nv) * bi;
                }
            }
        }
    }
}

/// `b ← L⁻¹ b`.
#[inline]
pub fn solve_l(model: &Model, data: &Data, b: &mut [f64]) {
    let nv = model.nv;
    let h = data.mass_factor.as_slice();
    let b = &mut b[..nv];
    assert_eq!(h.len(), nv * nv);
    for i in 0..nv {
        let mut s = b[i];
        let li = &h[i..];
        for &j in &model.dof_ancestors[i] {
            debug_assert!(j < i);
            // SAFETY: as in `solve_lt` (`L[i, j]` is `h[j nv + i]`).
            unsafe {
                s -= *li.get_unchecked(j * nv) * *b.get_unchecked(j);
            }
        }
        b[i] = s;
    }
}

/// `b ← D⁻¹ b`.
#[inline]
pub fn solve_d(model: &Model, data: &Data, b: &mut [f64]) {
    for i in 0..model.nv {
        b[i] /= data.mass_factor[(i, i)];
    }
}

/// `b ← M⁻¹ b = L⁻¹ D⁻¹ L⁻ᵀ b`.
pub fn solve(model: &Model, data: &Data, b: &mut [f64]) {
    solve_lt(model, data, b);
    solve_d(model, data, b);
    solve_l(model, data, b);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::crba;
    use crate::testing::{random_state, random_tree, Rng, RngExt};
    use nalgebra::DVector;

    #[test]
    fn solve_inverts_the_mass_matrix() {
        for (seed, floating) in [(61, true), (62, false)] {
            let model = random_tree(seed, 15, floating);
            let mut data = Data::new(&model);
            let mut rng = Rng::new(seed);
            for _ in 0..10 {
                let (q, _) = random_state(&model, &mut rng);
                crba(&model, &mut data, &q);
                decompose(&model, &mut data);
                let b = rng.vec(model.nv, -1.0, 1.0);
                let mut x = b.clone();
                solve(&model, &data, &mut x);
                let r = &data.mass_matrix * DVector::from_column_slice(&x) - DVector::from_column_slice(&b);
                assert!(r.amax() < 1e-10, "{}", r.amax());
            }
        }
    }
}
