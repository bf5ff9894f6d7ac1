//! Scratch buffers of the controllers, reused from tick to tick so a tick allocates nothing once every
//! shape it needs has been seen (a change of the contact set changes the shapes: the buffers of the
//! shapes not in use are parked, not dropped), and the in-place Cholesky the solves use.

use nalgebra::{DMatrix, DVector};

/// A matrix whose shape may change between ticks, with the buffers of its other shapes parked.
#[derive(Clone, Debug, Default)]
pub(crate) struct Mat {
    pub m: DMatrix<f64>,
    parked: Vec<DMatrix<f64>>,
}

impl Mat {
    /// The matrix with shape `r × c` (contents unspecified: a buffer of that shape seen before, or zeros).
    pub fn shaped(&mut self, r: usize, c: usize) -> &mut DMatrix<f64> {
        reshape(&mut self.m, &mut self.parked, r, c);
        &mut self.m
    }
}

/// A vector whose length may change between ticks.
#[derive(Clone, Debug, Default)]
pub(crate) struct Vector {
    pub v: DVector<f64>,
    parked: Vec<DVector<f64>>,
}

impl Vector {
    pub fn sized(&mut self, n: usize) -> &mut DVector<f64> {
        resize_vector(&mut self.v, &mut self.parked, n);
        &mut self.v
    }
}

/// Gives `m` the shape `r × c`, swapping in a parked buffer of that shape when there is one.
pub(crate) fn reshape(m: &mut DMatrix<f64>, parked: &mut Vec<DMatrix<f64>>, r: usize, c: usize) {
    if m.shape() == (r, c) {
        return;
    }
    match parked.iter().position(|p| p.shape() == (r, c)) {
        Some(i) => std::mem::swap(m, &mut parked[i]),
        None => {
            let old = std::mem::replace(m, DMatrix::zeros(r, c));
            parked.push(old);
        }
    }
}

/// [`reshape`] for a vector.
pub(crate) fn resize_vector(v: &mut DVector<f64>, parked: &mut Vec<DVector<f64>>, n: usize) {
    if v.len() == n {
        return;
    }
    match parked.iter().position(|p| p.len() == n) {
        Some(i) => std::mem::swap(v, &mut parked[i]),
        None => {
            let old = std::mem::replace(v, DVector::zeros(n));
            parked.push(old);
        }
    }
}

/// Cholesky factor `A = L Lᴴ` in place (the lower triangle of `a` becomes `L`; only it is read), the
/// same operations as `nalgebra::Cholesky::new` (so bit for bit its factor) but keeping the buffer when
/// `A` is not positive definite (then false).
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    debug_assert_eq!(n, a.ncols());
    for j in 0..n {
        for k in 0..j {
            let factor = -a[(j, k)];
            let (mut col_j, col_k) = a.columns_range_pair_mut(j, k);
            let mut col_j = col_j.rows_range_mut(j..);
            let col_k = col_k.rows_range(j..);
            col_j.axpy(factor, &col_k, 1.0);
        }
        let diag = a[(j, j)];
        if diag.is_nan() || diag <= 0.0 {
            return false;
        }
        let denom = diag.sqrt();
        a[(j, j)] = denom;
        let mut col = a.view_range_mut(j + 1.., j);
        col /= denom;
    }
    true
}

/// `y ← A x` as nalgebra's `y.gemv(1.0, A, x, 0.0)` computes it: each entry `A[i, 0] x₀`, then `+ A[i, j] x_j`
/// in the order of j, unfused (`1 · a` is exact), so the same bits, in register blocks of rows.
pub(crate) fn gemv_into(y: &mut [f64], a: &DMatrix<f64>, x: &[f64]) {
    let (m, n) = a.shape();
    assert!(y.len() == m && x.len() == n);
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            unsafe { gemv_avx(y, a.as_slice(), x) };
            return;
        }
    }
    lincomb(y, a.as_slice(), m, 0, |r| x[r], n, false);
}

/// [`gemv_into`]'s sums four entries a vector operation (AVX, no FMA: the same products and sums).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn gemv_avx(y: &mut [f64], a: &[f64], x: &[f64]) {
    lincomb(y, a, y.len(), 0, |r| x[r], x.len(), false);
}

/// `y ← y − A x` as nalgebra's `y.gemv(-1.0, A, x, 1.0)` computes it: each entry `(−a) x + y` column by
/// column in order, which is `y − a x` (IEEE subtraction adds the negation), so the same bits.
pub(crate) fn gemv_sub(y: &mut [f64], a: &DMatrix<f64>, x: &[f64]) {
    let (m, n) = a.shape();
    assert!(y.len() == m && x.len() == n);
    let a = a.as_slice();
    for (j, &xj) in x.iter().enumerate() {
        for (yi, aij) in y.iter_mut().zip(&a[j * m..(j + 1) * m]) {
            *yi -= aij * xj;
        }
    }
}

/// `b ← A⁻¹ b` with the factor of [`cholesky_in_place`] (as `nalgebra::Cholesky::solve_mut`).
pub(crate) fn cholesky_solve<S>(l: &DMatrix<f64>, b: &mut nalgebra::Matrix<f64, nalgebra::Dyn, nalgebra::Dyn, S>)
where
    S: nalgebra::StorageMut<f64, nalgebra::Dyn, nalgebra::Dyn>,
{
    l.solve_lower_triangular_unchecked_mut(b);
    l.ad_solve_lower_triangular_unchecked_mut(b);
}

/// [`cholesky_solve`] for a vector.
pub(crate) fn cholesky_solve_vec(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    l.solve_lower_triangular_unchecked_mut(b);
    l.ad_solve_lower_triangular_unchecked_mut(b);
}

/// `out ← aᵀ` (`out` already `c × r`).
pub(crate) fn transpose_into(a: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (r, c) = a.shape();
    assert_eq!(out.shape(), (c, r));
    let (a, o) = (a.as_slice(), out.as_mut_slice());
    if r == 0 || c == 0 {
        return;
    }
    // Each column of `out` (a row of `a`) is written contiguously, gathered with stride `r`.
    for (i, orow) in o.chunks_exact_mut(c).enumerate() {
        let ai = &a[i..];
        assert!(ai.len() > (c - 1) * r);
        for (j, y) in orow.iter_mut().enumerate() {
            // SAFETY: j r ≤ (c − 1) r < ai.len() (asserted).
            *y = unsafe { *ai.get_unchecked(j * r) };
        }
    }
}

/// `out[t] = Σ_r a[r · stride + off + t] x(r)` for `t < out.len()`, the terms added in the order of `r`,
/// unfused: from `0.0 +` the first product when `from_zero`, else from the first product itself (as
/// nalgebra's `gemv` with β = 0 starts). Rows in register blocks of 8, 4 and 1 (each entry's operations
/// as a loop over `r` updating the whole column would make them, without a load and store per term).
#[inline(always)]
pub(crate) fn lincomb(out: &mut [f64], a: &[f64], stride: usize, off: usize, x: impl Fn(usize) -> f64, n: usize, from_zero: bool) {
    let len = out.len();
    let mut i0 = 0;
    while i0 + 8 <= len {
        out[i0..i0 + 8].copy_from_slice(&lincomb_block::<8>(a, stride, off + i0, &x, n, from_zero));
        i0 += 8;
    }
    if i0 + 4 <= len {
        out[i0..i0 + 4].copy_from_slice(&lincomb_block::<4>(a, stride, off + i0, &x, n, from_zero));
        i0 += 4;
    }
    // The last rows in one block (each entry's sum is its own, whatever the block).
    match len - i0 {
        3 => out[i0..].copy_from_slice(&lincomb_block::<3>(a, stride, off + i0, &x, n, from_zero)),
        2 => out[i0..].copy_from_slice(&lincomb_block::<2>(a, stride, off + i0, &x, n, from_zero)),
        1 => out[i0] = lincomb_block::<1>(a, stride, off + i0, &x, n, from_zero)[0],
        _ => {}
    }
}

#[inline(always)]
fn lincomb_block<const B: usize>(a: &[f64], stride: usize, off: usize, x: &impl Fn(usize) -> f64, n: usize, from_zero: bool) -> [f64; B] {
    let mut s = [0.0f64; B];
    let mut r0 = 0;
    if !from_zero && n > 0 {
        let (x0, a0) = (x(0), &a[off..off + B]);
        for t in 0..B {
            s[t] = a0[t] * x0;
        }
        r0 = 1;
    }
    for r in r0..n {
        let (xr, ar) = (x(r), &a[r * stride + off..r * stride + off + B]);
        for t in 0..B {
            s[t] += ar[t] * xr;
        }
    }
    s
}

/// `out ← aᵀ b` (`a`: `n × r`, `b`: `n × c`, `out`: `r × c`), each entry a chain of fused multiply-adds
/// over the inner index in order, from zero. That is what nalgebra's product of dynamic matrices larger
/// than 5 × 5 computes through `matrixmultiply` on FMA hardware (one accumulator per entry, the inner
/// index in order), so the controllers' products keep its bits, without its packing buffers' allocations.
/// With `symmetric` (`a = b`), the lower triangle is computed and mirrored (the same products, so the
/// same bits).
pub(crate) fn tr_mul_fma(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>, symmetric: bool) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has FMA.
            unsafe { tr_mul_fma_hw(a, b, out, symmetric) };
            return;
        }
    }
    tr_mul_kernel(a, b, out, symmetric);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn tr_mul_fma_hw(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>, symmetric: bool) {
    tr_mul_kernel(a, b, out, symmetric);
}

#[inline(always)]
fn tr_mul_kernel(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>, symmetric: bool) {
    let n = a.nrows();
    let (r, c) = (a.ncols(), b.ncols());
    assert!(b.nrows() == n && out.shape() == (r, c));
    let (a, b) = (a.as_slice(), b.as_slice());
    for j in 0..c {
        let bj = &b[j * n..(j + 1) * n];
        let start = if symmetric { j } else { 0 };
        let mut i = start;
        while i + 8 <= r {
            let col = |t: usize| &a[(i + t) * n..(i + t + 1) * n];
            let (a0, a1, a2, a3, a4, a5, a6, a7) = (col(0), col(1), col(2), col(3), col(4), col(5), col(6), col(7));
            let mut s = [0.0f64; 8];
            for k in 0..n {
                let x = bj[k];
                s[0] = a0[k].mul_add(x, s[0]);
                s[1] = a1[k].mul_add(x, s[1]);
                s[2] = a2[k].mul_add(x, s[2]);
                s[3] = a3[k].mul_add(x, s[3]);
                s[4] = a4[k].mul_add(x, s[4]);
                s[5] = a5[k].mul_add(x, s[5]);
                s[6] = a6[k].mul_add(x, s[6]);
                s[7] = a7[k].mul_add(x, s[7]);
            }
            for (t, v) in s.iter().enumerate() {
                out[(i + t, j)] = *v;
            }
            i += 8;
        }
        while i + 4 <= r {
            let (a0, a1, a2, a3) = (&a[i * n..(i + 1) * n], &a[(i + 1) * n..(i + 2) * n], &a[(i + 2) * n..(i + 3) * n], &a[(i + 3) * n..(i + 4) * n]);
            let (mut s0, mut s1, mut s2, mut s3) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for k in 0..n {
                let x = bj[k];
                s0 = a0[k].mul_add(x, s0);
                s1 = a1[k].mul_add(x, s1);
                s2 = a2[k].mul_add(x, s2);
                s3 = a3[k].mul_add(x, s3);
            }
            out[(i, j)] = s0;
            out[(i + 1, j)] = s1;
            out[(i + 2, j)] = s2;
            out[(i + 3, j)] = s3;
            i += 4;
        }
        while i < r {
            let ai = &a[i * n..(i + 1) * n];
            let mut s = 0.0f64;
            for k in 0..n {
                s = ai[k].mul_add(bj[k], s);
            }
            out[(i, j)] = s;
            i += 1;
        }
    }
    if symmetric {
        for j in 0..c {
            for i in 0..j {
                out[(i, j)] = out[(j, i)];
            }
        }
    }
}

/// `out ← a b` as nalgebra computes a product whose sizes keep it off `matrixmultiply` (a `gemv` per
/// column of `b`: each entry `Σ_r a[i, r] b[r, j]` summed in order, unfused), so the same bits, without
/// the per-column call overhead.
pub(crate) fn mul_small(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            unsafe { mul_small_avx(a, b, out) };
            return;
        }
    }
    mul_small_kernel(a, b, out);
}

/// [`mul_small`] compiled with AVX (no FMA: the same unfused products and sums, so the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn mul_small_avx(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    mul_small_kernel(a, b, out);
}

#[inline(always)]
fn mul_small_kernel(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (m, n) = a.shape();
    let c = b.ncols();
    assert!(b.nrows() == n && out.shape() == (m, c));
    let (a, b) = (a.as_slice(), b.as_slice());
    let o = out.as_mut_slice();
    if m == 3 {
        // Three rows (the IK's COG products): the three sums in registers, two columns at a time.
        let mut j0 = 0;
        while n > 0 && j0 + 2 <= c {
            let (b0, b1) = (&b[j0 * n..(j0 + 1) * n], &b[(j0 + 1) * n..(j0 + 2) * n]);
            let (x, y) = (b0[0], b1[0]);
            let (mut s0, mut s1, mut s2) = (a[0] * x, a[1] * x, a[2] * x);
            let (mut t0, mut t1, mut t2) = (a[0] * y, a[1] * y, a[2] * y);
            for r in 1..n {
                let (x, y) = (b0[r], b1[r]);
                let ar = &a[3 * r..3 * r + 3];
                s0 += ar[0] * x;
                s1 += ar[1] * x;
                s2 += ar[2] * x;
                t0 += ar[0] * y;
                t1 += ar[1] * y;
                t2 += ar[2] * y;
            }
            o[3 * j0..3 * j0 + 6].copy_from_slice(&[s0, s1, s2, t0, t1, t2]);
            j0 += 2;
        }
        for j in j0..c {
            if n == 0 {
                o[3 * j..3 * j + 3].fill(0.0);
                continue;
            }
            let x = b[j * n];
            let (mut s0, mut s1, mut s2) = (a[0] * x, a[1] * x, a[2] * x);
            for r in 1..n {
                let x = b[j * n + r];
                s0 += a[3 * r] * x;
                s1 += a[3 * r + 1] * x;
                s2 += a[3 * r + 2] * x;
            }
            o[3 * j] = s0;
            o[3 * j + 1] = s1;
            o[3 * j + 2] = s2;
        }
        return;
    }
    for j in 0..c {
        let oj = &mut o[j * m..(j + 1) * m];
        if n == 0 {
            oj.fill(0.0);
            continue;
        }
        // oj = a[:, 0] b[0, j], then += a[:, r] b[r, j] in order.
        lincomb(oj, a, m, 0, |r| b[j * n + r], n, false);
    }
}

/// `out ← a bᵀ` (`a`: `r × n`, `b`: `c × n`, `out`: `r × c`), each entry a chain of fused multiply-adds
/// over the inner index in order, from zero: the same bits as [`tr_mul_fma`] of the transposes (and as
/// nalgebra's `a * b.transpose()` through `matrixmultiply` on FMA hardware), but a column of `out` is
/// one vector operation per inner index (`a`'s columns are contiguous), which the compiler vectorizes.
/// (The controllers' one use, `a aᵀ`, is [`gram_fma`] now; this is its reference in the tests.)
#[cfg(test)]
pub(crate) fn mul_t_fma(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has FMA and AVX2.
            unsafe { mul_t_fma_hw(a, b, out) };
            return;
        }
    }
    mul_t_kernel(a, b, out);
}

#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "fma,avx2")]
unsafe fn mul_t_fma_hw(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    mul_t_kernel(a, b, out);
}

#[cfg(test)]
#[inline(always)]
fn mul_t_kernel(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (r, n) = a.shape();
    let c = b.nrows();
    assert!(b.ncols() == n && out.shape() == (r, c));
    let (a, b) = (a.as_slice(), b.as_slice());
    let o = out.as_mut_slice();
    // The contact sets' row counts: the sums of two columns in registers.
    match r {
        12 => return mul_t_rows::<12>(a, b, o, n, c),
        6 => return mul_t_rows::<6>(a, b, o, n, c),
        _ => {}
    }
    for j in 0..c {
        let oj = &mut o[j * r..(j + 1) * r];
        oj.fill(0.0);
        for k in 0..n {
            let x = b[k * c + j];
            for (y, a) in oj.iter_mut().zip(&a[k * r..(k + 1) * r]) {
                *y = a.mul_add(x, *y);
            }
        }
    }
}

#[cfg(test)]
#[inline(always)]
fn mul_t_rows<const R: usize>(a: &[f64], b: &[f64], o: &mut [f64], n: usize, c: usize) {
    let mut j = 0;
    while j + 2 <= c {
        let (mut s0, mut s1) = ([0.0f64; R], [0.0f64; R]);
        for k in 0..n {
            let (x0, x1) = (b[k * c + j], b[k * c + j + 1]);
            let ak = &a[k * R..(k + 1) * R];
            for i in 0..R {
                s0[i] = ak[i].mul_add(x0, s0[i]);
                s1[i] = ak[i].mul_add(x1, s1[i]);
            }
        }
        o[j * R..(j + 1) * R].copy_from_slice(&s0);
        o[(j + 1) * R..(j + 2) * R].copy_from_slice(&s1);
        j += 2;
    }
    while j < c {
        let mut s0 = [0.0f64; R];
        for k in 0..n {
            let x0 = b[k * c + j];
            let ak = &a[k * R..(k + 1) * R];
            for i in 0..R {
                s0[i] = ak[i].mul_add(x0, s0[i]);
            }
        }
        o[j * R..(j + 1) * R].copy_from_slice(&s0);
        j += 1;
    }
}

/// `out ← a aᵀ` (`a`: `r × n`, `out`: `r × r`), the same bits as [`mul_t_fma`]`(a, a, out)`: each entry
/// a chain of fused multiply-adds over the inner index in order, from zero. The lower triangle is
/// computed in register tiles (8 or 4 rows by 4 columns, eight or four independent chains) and mirrored:
/// entry `(j, i)`'s chain multiplies the same pairs as `(i, j)`'s (`fma(x, y, s) = fma(y, x, s)`), so the
/// mirror is its value.
pub(crate) fn gram_fma(a: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has FMA and AVX2.
            unsafe { gram_fma_hw(a, out) };
            return;
        }
    }
    gram_kernel(a, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma,avx2")]
unsafe fn gram_fma_hw(a: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    gram_kernel(a, out);
}

#[inline(always)]
fn gram_kernel(a: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (r, n) = a.shape();
    assert!(out.shape() == (r, r));
    let (a, o) = (a.as_slice(), out.as_mut_slice());
    // Rows in blocks; the block of rows i0..i0 + rb takes the columns 0..i0 + rb (its lower part).
    let block = |i0: usize| match r - i0 {
        8.. => 8,
        4..=7 => 4,
        _ => 1,
    };
    let mut i0 = 0;
    while i0 < r {
        let rb = block(i0);
        let j_end = i0 + rb;
        let mut j0 = 0;
        while j0 + 4 <= j_end {
            match rb {
                8 => gram_tile::<8, 4>(a, r, n, i0, j0, o),
                4 => gram_tile::<4, 4>(a, r, n, i0, j0, o),
                _ => gram_tile::<1, 4>(a, r, n, i0, j0, o),
            }
            j0 += 4;
        }
        while j0 < j_end {
            match rb {
                8 => gram_tile::<8, 1>(a, r, n, i0, j0, o),
                4 => gram_tile::<4, 1>(a, r, n, i0, j0, o),
                _ => gram_tile::<1, 1>(a, r, n, i0, j0, o),
            }
            j0 += 1;
        }
        i0 += rb;
    }
    // The columns past a block's: their entries in its rows are the mirrors of computed ones.
    let mut i0 = 0;
    while i0 < r {
        let j_end = i0 + block(i0);
        for j in j_end..r {
            for i in i0..j_end {
                o[j * r + i] = o[i * r + j];
            }
        }
        i0 = j_end;
    }
}

/// Rows `i0..i0 + RB`, columns `j0..j0 + CB` of `a aᵀ` (`a` column-major `r × n`) into `o`.
#[inline(always)]
fn gram_tile<const RB: usize, const CB: usize>(a: &[f64], r: usize, n: usize, i0: usize, j0: usize, o: &mut [f64]) {
    let mut s = [[0.0f64; RB]; CB];
    for k in 0..n {
        let col = &a[k * r..(k + 1) * r];
        let ai: &[f64; RB] = col[i0..i0 + RB].try_into().unwrap();
        for (c, sc) in s.iter_mut().enumerate() {
            let x = col[j0 + c];
            for t in 0..RB {
                sc[t] = ai[t].mul_add(x, sc[t]);
            }
        }
    }
    for (c, sc) in s.iter().enumerate() {
        o[(j0 + c) * r + i0..(j0 + c) * r + i0 + RB].copy_from_slice(sc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn the_products_keep_nalgebras_bits() {
        let mut rng = Rng::new(7);
        for (r, n) in [(12, 32), (6, 32), (9, 20), (3, 32), (14, 32), (25, 12), (7, 1)] {
            let a = DMatrix::from_fn(r, n, |_, _| rng.range(-1.0, 1.0));
            let at = a.transpose();
            let b = DMatrix::from_fn(n, 3, |_, _| rng.range(-1.0, 1.0));
            // Through matrixmultiply (all sizes > 5), on FMA hardware: in-order FMA chains.
            let fma = cfg!(target_arch = "x86_64") && std::is_x86_feature_detected!("fma");
            if r > 5 && n > 5 && fma {
                let want = &a * &at;
                let mut got = DMatrix::zeros(r, r);
                tr_mul_fma(&at, &at, &mut got, true);
                assert!(got.iter().zip(want.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "tr_mul_fma {r}x{n}");
                mul_t_fma(&a, &a, &mut got);
                assert!(got.iter().zip(want.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "mul_t_fma {r}x{n}");
            }
            // Off matrixmultiply (a dimension <= 5): gemv per column.
            let want = &a * &b;
            let mut got = DMatrix::zeros(r, 3);
            mul_small(&a, &b, &mut got);
            assert!(got.iter().zip(want.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "mul_small {r}x{n}");
        }
    }

    #[test]
    fn the_kernels_that_claim_nalgebras_bits_have_them() {
        // tr_mul_fma on two different matrices (the inverse dynamics' `Gᵀ N`), gemv_into and gemv_sub
        // against nalgebra's gemv, and the in-place Cholesky factor against `Cholesky::new`, on the
        // controllers' shapes: the same bits.
        let mut rng = Rng::new(9);
        let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let fma = cfg!(target_arch = "x86_64") && std::is_x86_feature_detected!("fma");
        for (r, n, c) in [(32, 26, 25), (32, 20, 12), (26, 12, 32), (12, 32, 6), (7, 9, 8)] {
            let a = DMatrix::from_fn(n, r, |_, _| rng.range(-1.0, 1.0));
            let b = DMatrix::from_fn(n, c, |_, _| rng.range(-1.0, 1.0));
            if fma && r > 5 && n > 5 && c > 5 {
                let want = a.transpose() * &b;
                let mut got = DMatrix::zeros(r, c);
                tr_mul_fma(&a, &b, &mut got, false);
                assert_eq!(bits(got.as_slice()), bits(want.as_slice()), "tr_mul_fma {n}x{r}, {n}x{c}");
            }
            let x = DVector::from_fn(r, |_, _| rng.range(-1.0, 1.0));
            let y0 = DVector::from_fn(n, |_, _| rng.range(-1.0, 1.0));
            let mut want = y0.clone();
            want.gemv(1.0, &a, &x, 0.0);
            let mut got = vec![f64::NAN; n];
            gemv_into(&mut got, &a, x.as_slice());
            assert_eq!(bits(&got), bits(want.as_slice()), "gemv_into {n}x{r}");
            let mut want = y0.clone();
            want.gemv(-1.0, &a, &x, 1.0);
            let mut got = y0.as_slice().to_vec();
            gemv_sub(&mut got, &a, x.as_slice());
            assert_eq!(bits(&got), bits(want.as_slice()), "gemv_sub {n}x{r}");
            // A symmetric positive-definite matrix of that size (a Gram matrix plus the identity).
            let spd = &a * a.transpose() + DMatrix::<f64>::identity(n, n);
            let want = nalgebra::Cholesky::new(spd.clone()).expect("positive definite").l();
            let mut got = spd.clone();
            assert!(cholesky_in_place(&mut got));
            let lower = DMatrix::from_fn(n, n, |i, j| if i >= j { got[(i, j)] } else { 0.0 });
            assert_eq!(bits(lower.as_slice()), bits(want.as_slice()), "cholesky_in_place {n}x{n}");
        }
        let mut not_pd = -DMatrix::<f64>::identity(3, 3);
        assert!(!cholesky_in_place(&mut not_pd));
    }

    #[test]
    fn the_gram_kernel_keeps_mul_t_fmas_bits() {
        let mut rng = Rng::new(8);
        for (r, n) in [(12, 32), (6, 32), (14, 32), (12, 31), (27, 32), (9, 20), (3, 32), (1, 5), (5, 7), (8, 3), (0, 4), (13, 0), (20, 1)] {
            let a = DMatrix::from_fn(r, n, |_, _| rng.range(-1.0, 1.0));
            let mut want = DMatrix::zeros(r, r);
            mul_t_fma(&a, &a, &mut want);
            let mut got = DMatrix::from_element(r, r, f64::NAN);
            gram_fma(&a, &mut got);
            assert!(got.iter().zip(want.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "gram_fma {r}x{n}");
        }
    }
}
