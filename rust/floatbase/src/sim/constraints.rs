//! Constraint rows stored on their body's path, and the Delassus operator built from the sparse factor.
//!
//! A row acting on the body of joint `j` is non-zero only on the path of `j`: the coordinates of `j` and
//! its ancestors, ascending. A path is a chain, so `L` restricted to it is dense lower triangular and
//! `Z = L⁻ᵀ Jᵀ` stays on the path (a small triangular solve per row). Two paths share the path of the
//! bodies' deepest common ancestor, a prefix of both in depth-first order, so
//! `W[r, c] = Σ_prefix Z_r D⁻¹ Z_c` is one contiguous dot product.

use crate::model::{Data, Model};
use crate::spatial::Vec3;
use nalgebra::DMatrix;

/// The coordinates of every joint's path (the joint's and its ancestors', ascending).
pub fn joint_paths(model: &Model) -> Vec<Vec<usize>> {
    (0..model.njoints()).map(|i| (0..model.nv).filter(|&k| model.supports(model.dof_joint[k], i)).collect()).collect()
}

#[derive(Clone, Debug, Default)]
pub struct Rows {
    /// The body (joint) each row acts on.
    pub joint: Vec<usize>,
    /// Where each row's values start in `values` / `z`; a row has `paths[joint].len()` values.
    pub start: Vec<usize>,
    /// `J` on the path, then overwritten by `Z = L⁻ᵀ Jᵀ`.
    pub values: Vec<f64>,
    /// `D⁻¹ Z` on the path.
    scaled: Vec<f64>,
    /// `L` restricted to a path, packed by rows (row m holds its m entries left of the diagonal).
    l_path: Vec<f64>,
    /// Runs of rows on the same body.
    runs: Vec<(usize, usize)>,
}

impl Rows {
    pub fn clear(&mut self) {
        self.joint.clear();
        self.start.clear();
        self.values.clear();
    }
    pub fn len(&self) -> usize {
        self.joint.len()
    }
    /// The row `dᵀ J_p` of the velocity of world point `p` of joint `joint`'s body along `d`.
    pub fn push_point(&mut self, data: &Data, path: &[usize], joint: usize, p: &Vec3, d: &Vec3) {
        self.joint.push(joint);
        self.start.push(self.values.len());
        let pd = p.cross(d);
        for &k in path {
            let s = &data.o_s[k];
            self.values.push(d.dot(&s.lin) + pd.dot(&s.ang));
        }
    }
    /// The row `sign · e_k` of one coordinate of joint `joint`.
    pub fn push_coordinate(&mut self, path: &[usize], joint: usize, k: usize, sign: f64) {
        self.joint.push(joint);
        self.start.push(self.values.len());
        self.values.extend(path.iter().map(|&m| if m == k { sign } else { 0.0 }));
    }
    /// `J_r · x`.
    pub fn dot(&self, paths: &[Vec<usize>], r: usize, x: &[f64]) -> f64 {
        let p = &paths[self.joint[r]];
        self.values[self.start[r]..self.start[r] + p.len()].iter().zip(p).map(|(a, &k)| a * x[k]).sum()
    }

    /// Turns the rows into `Z = L⁻ᵀ Jᵀ` and writes `W = Zᵀ D⁻¹ Z` into `w` (resized to `len × len`), less
    /// `Σᵢ K[r, i] K[c, i]` for `correction = Some((K, k))` (`K` row-major, `k` columns: the couplings'
    /// `L_S⁻¹ (J A)ᵀ`), each entry `s − x` as the dot products `s` and `x` give them.
    pub fn delassus(&mut self, model: &Model, data: &Data, paths: &[Vec<usize>], correction: Option<(&[f64], usize)>, w: &mut DMatrix<f64>) {
        let nv = model.nv;
        let h = data.mass_factor.as_slice();
        let n = self.len();
        self.scaled.clear();
        // L on a path is dense lower triangular: gather it once per run of rows on the same body.
        let mut gathered = usize::MAX;
        for r in 0..n {
            let j = self.joint[r];
            let p = &paths[j];
            let len = p.len();
            if gathered != j {
                self.l_path.clear();
                for (m, &pm) in p.iter().enumerate() {
                    self.l_path.extend(p[..m].iter().map(|&pn| h[pn * nv + pm])); // L[p[m], p[n]], n < m
                }
                gathered = j;
            }
            let z = &mut self.values[self.start[r]..self.start[r] + len];
            for m in (1..len).rev() {
                let zm = z[m];
                if zm != 0.0 {
                    let row = &self.l_path[m * (m - 1) / 2..m * (m - 1) / 2 + m];
                    z[..m].iter_mut().zip(row).for_each(|(zn, l)| *zn -= l * zm);
                }
            }
            for (m, &k) in p.iter().enumerate() {
                self.scaled.push(z[m] / h[k * nv + k]);
            }
        }
        if w.shape() != (n, n) {
            // Reuse the buffer: it only grows (every entry is written below).
            let mut buf: Vec<f64> = std::mem::replace(w, DMatrix::zeros(0, 0)).data.into();
            buf.clear();
            buf.resize(n * n, 0.0);
            *w = DMatrix::from_vec(n, n, buf);
        }
        // Rows come in runs on the same body (a contact's three, a foot's corners): one common-ancestor
        // search per pair of runs.
        let mut runs = std::mem::take(&mut self.runs);
        runs.clear();
        for r in 0..n {
            match runs.last_mut() {
                Some((start, end)) if self.joint[*start] == self.joint[r] => *end = r + 1,
                _ => runs.push((r, r + 1)),
            }
        }
        let ws = w.as_mut_slice();
        for (a, &(ra, ea)) in runs.iter().enumerate() {
            for &(rb, eb) in &runs[a..] {
                let len = paths[common_ancestor(model, self.joint[ra], self.joint[rb])].len();
                for r in ra..ea {
                    let zr = &self.scaled[self.start[r]..self.start[r] + len];
                    for c in rb.max(r)..eb {
                        let zc = &self.values[self.start[c]..self.start[c] + len];
                        let mut s: f64 = zr.iter().zip(zc).map(|(a, b)| a * b).sum();
                        if let Some((ja, k)) = correction {
                            let x: f64 = (0..k).map(|i| ja[r * k + i] * ja[c * k + i]).sum();
                            s -= x;
                        }
                        ws[c * n + r] = s;
                        ws[r * n + c] = s;
                    }
                }
            }
        }
        self.runs = runs;
    }

    /// `out = D⁻¹ Z λ` (dense, `nv`), after [`Rows::delassus`]; `L⁻¹ out` is then `M⁻¹ Jᵀ λ`.
    pub fn scaled_impulse(&self, paths: &[Vec<usize>], lambda: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        for (r, &l) in lambda.iter().enumerate() {
            if l != 0.0 {
                let p = &paths[self.joint[r]];
                for (z, &k) in self.scaled[self.start[r]..self.start[r] + p.len()].iter().zip(p) {
                    out[k] += z * l;
                }
            }
        }
    }
}

/// The deepest joint supporting both `a` and `b` (depth-first order: a parent precedes its children).
#[inline]
pub fn common_ancestor(model: &Model, mut a: usize, mut b: usize) -> usize {
    while a != b {
        if a > b {
            a = model.joints[a].parent;
        } else {
            b = model.joints[b].parent;
        }
    }
    a
}
