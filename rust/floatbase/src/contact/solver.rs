//! Projected Gauss–Seidel on the Delassus operator `W = J M⁻¹ Jᵀ` (velocity level, impulses `λ`):
//! find `λ` with `u = W λ + b` such that, per block,
//! - friction contact `[n, t₁, t₂]`: `λₙ ≥ 0 ⟂ uₙ ≥ 0` and `‖λₜ‖ ≤ μ λₙ`, opposing `uₜ` when sliding
//!   (stiction `uₜ = 0` inside the cone);
//! - unilateral row (joint stop): `λ ≥ 0 ⟂ u ≥ 0`.
//!
//! Each sweep solves every block against the others' latest impulses, normal before tangent, and
//! projects (Moreau; Jean's non-smooth contact dynamics). `u` is kept up to date column by column.

use nalgebra::DMatrix;

/// The kind of a block of rows of the constraint problem, starting at row `start`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Block {
    /// Three rows `[n, t₁, t₂]` with friction coefficient `mu`.
    Friction { start: usize, mu: f64 },
    /// One row, `λ ≥ 0`.
    Unilateral { start: usize },
}

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub max_iterations: usize,
    /// Stop when no impulse changes by more than this in a sweep (N·s).
    pub tolerance: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { max_iterations: 100, tolerance: 1e-10 }
    }
}

/// Solves the problem in place: `lambda` holds the warm start and returns the impulses, `u` returns
/// `W λ + b`. Returns the number of sweeps made.
pub fn solve(w: &DMatrix<f64>, b: &[f64], blocks: &[Block], settings: &Settings, lambda: &mut [f64], u: &mut [f64]) -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { solve_avx(w, b, blocks, settings, lambda, u) };
        }
    }
    solve_kernel(w, b, blocks, settings, lambda, u)
}

/// [`solve_kernel`] compiled with AVX: the column updates of `u` four entries an instruction rather than
/// two. The same IEEE operations on every entry (no FMA: products and sums stay separate), so the same
/// bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn solve_avx(w: &DMatrix<f64>, b: &[f64], blocks: &[Block], settings: &Settings, lambda: &mut [f64], u: &mut [f64]) -> usize {
    solve_kernel(w, b, blocks, settings, lambda, u)
}

#[inline(always)]
fn solve_kernel(w: &DMatrix<f64>, b: &[f64], blocks: &[Block], settings: &Settings, lambda: &mut [f64], u: &mut [f64]) -> usize {
    let n = b.len();
    debug_assert!(w.nrows() == n && lambda.len() == n && u.len() == n);
    // u = W λ + b, column by column (W is column-major and symmetric).
    u.copy_from_slice(b);
    let ws = w.as_slice();
    let column = |c: usize| &ws[c * n..(c + 1) * n];
    for (c, &l) in lambda.iter().enumerate() {
        if l != 0.0 {
            u.iter_mut().zip(column(c)).for_each(|(ur, wc)| *ur += wc * l);
        }
    }
    let update = |u: &mut [f64], col: usize, d: f64| {
        if d != 0.0 {
            u.iter_mut().zip(column(col)).for_each(|(ur, wc)| *ur += wc * d);
        }
    };
    let mut sweeps = 0;
    while sweeps < settings.max_iterations {
        sweeps += 1;
        let mut change: f64 = 0.0;
        for block in blocks {
            match *block {
                Block::Unilateral { start: r } => {
                    let new = (lambda[r] - u[r] / w[(r, r)]).max(0.0);
                    let d = new - lambda[r];
                    lambda[r] = new;
                    update(u, r, d);
                    change = change.max(d.abs());
                }
                Block::Friction { start: s, mu } => {
                    let (n_, t1, t2) = (s, s + 1, s + 2);
                    let new_n = (lambda[n_] - u[n_] / w[(n_, n_)]).max(0.0);
                    let dn = new_n - lambda[n_];
                    lambda[n_] = new_n;
                    // The tangent rows of u after the normal's update (the whole of u is updated below,
                    // in one pass with the tangents' when all three change).
                    let (wn, w1, w2) = (column(n_), column(t1), column(t2));
                    let (r1, r2) = if dn != 0.0 { (u[t1] + wn[t1] * dn, u[t2] + wn[t2] * dn) } else { (u[t1], u[t2]) };
                    // Tangent: the 2×2 block solve, then radial projection onto the disc of radius μ λₙ.
                    let (a, bb, d) = (w[(t1, t1)], w[(t1, t2)], w[(t2, t2)]);
                    let det = a * d - bb * bb;
                    let (mut x1, mut x2) = if det > 1e-18 * (a * d).max(1e-300) {
                        (lambda[t1] - (d * r1 - bb * r2) / det, lambda[t2] - (a * r2 - bb * r1) / det)
                    } else {
                        (lambda[t1] - r1 / a, lambda[t2] - r2 / d)
                    };
                    let limit = mu * new_n;
                    let norm = (x1 * x1 + x2 * x2).sqrt();
                    if norm > limit {
                        if limit <= 0.0 {
                            x1 = 0.0;
                            x2 = 0.0;
                        } else {
                            // Sliding: the exact block solution on the disc's edge (maximal dissipation),
                            // u_t = A x + c = -nu x, nu >= 0, |x| = limit: (A + nu I) x = -c.
                            let (c1, c2) = (r1 - (a * lambda[t1] + bb * lambda[t2]), r2 - (bb * lambda[t1] + d * lambda[t2]));
                            let solve = |nu: f64| {
                                let (p, q, s) = (a + nu, bb, d + nu);
                                let det = p * s - q * q;
                                (-(s * c1 - q * c2) / det, -(p * c2 - q * c1) / det)
                            };
                            // |x(nu)| decreases from |x(0)| = norm > limit; Newton on 1/|x| (nearly linear).
                            let mut nu = 0.0;
                            for _ in 0..50 {
                                let (y1, y2) = solve(nu);
                                let n2 = (y1 * y1 + y2 * y2).sqrt();
                                // d|x|/dnu = -xᵀ(A+nu I)⁻¹x / |x|
                                let (z1, z2) = {
                                    let (p, q, s) = (a + nu, bb, d + nu);
                                    let det = p * s - q * q;
                                    ((s * y1 - q * y2) / det, (p * y2 - q * y1) / det)
                                };
                                let dn = -(y1 * z1 + y2 * z2) / n2;
                                // g(nu) = 1/limit - 1/|x|, g' = dn / |x|^2
                                let g = 1.0 / limit - 1.0 / n2;
                                let step = g / (dn / (n2 * n2));
                                let next = (nu - step).max(0.0);
                                if (next - nu).abs() <= 1e-14 * (1.0 + nu) {
                                    nu = next;
                                    break;
                                }
                                nu = next;
                            }
                            let (y1, y2) = solve(nu);
                            let k = limit / (y1 * y1 + y2 * y2).sqrt().max(1e-300);
                            x1 = y1 * k;
                            x2 = y2 * k;
                        }
                    }
                    let (d1, d2) = (x1 - lambda[t1], x2 - lambda[t2]);
                    lambda[t1] = x1;
                    lambda[t2] = x2;
                    if dn != 0.0 && d1 != 0.0 && d2 != 0.0 {
                        // The three column updates in one pass, each entry's additions in their order.
                        for (((ur, a), b), c) in u.iter_mut().zip(wn).zip(w1).zip(w2) {
                            *ur += a * dn;
                            *ur += b * d1;
                            *ur += c * d2;
                        }
                    } else {
                        update(u, n_, dn);
                        update(u, t1, d1);
                        update(u, t2, d2);
                    }
                    change = change.max(dn.abs()).max(d1.abs()).max(d2.abs());
                }
            }
        }
        if change <= settings.tolerance {
            break;
        }
    }
    sweeps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_mass_on_the_ground_is_held_or_slides_by_coulomb() {
        // Unit mass: W = I. Free velocity after one step of gravity and a tangential push.
        let w = DMatrix::<f64>::identity(3, 3);
        let blocks = [Block::Friction { start: 0, mu: 0.5 }];
        let s = Settings::default();
        let (mut l, mut u) = (vec![0.0; 3], vec![0.0; 3]);
        // Push below the cone: stiction, everything stops.
        solve(&w, &[-1.0, 0.3, 0.0], &blocks, &s, &mut l, &mut u);
        assert!(u.iter().all(|x| x.abs() < 1e-12) && (l[0] - 1.0).abs() < 1e-12);
        // Push above the cone: slides with the friction impulse on the cone's edge.
        let (mut l, mut u) = (vec![0.0; 3], vec![0.0; 3]);
        solve(&w, &[-1.0, 0.8, 0.0], &blocks, &s, &mut l, &mut u);
        assert!((l[1] + 0.5).abs() < 1e-12 && (u[1] - 0.3).abs() < 1e-12 && u[0].abs() < 1e-12);
        // Separating: no impulse.
        let (mut l, mut u) = (vec![0.0; 3], vec![0.0; 3]);
        solve(&w, &[0.5, 0.8, 0.0], &blocks, &s, &mut l, &mut u);
        assert!(l.iter().all(|x| *x == 0.0));
    }
}
