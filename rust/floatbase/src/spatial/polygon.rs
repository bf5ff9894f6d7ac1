//! Convex polygons in the ground plane, the one implementation every support polygon uses (the balance
//! run's, the push trials', the environments', the stepping law's and, through the bindings, Python's):
//! the convex hull, the margin of a point to a hull's edge lines, and for the stepping law the distance
//! to a polygon, its nearest point and whether two polygons overlap.

use nalgebra::Vector2;

/// Counter-clockwise convex hull (Andrew's monotone chain); fewer than 3 distinct points come back
/// sorted (a point or an edge).
pub fn convex_hull(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    let mut hull = Vec::new();
    convex_hull_into(&mut p, &mut hull);
    hull
}

/// [`convex_hull`] of `points` (sorted and deduplicated in place) into `hull`, allocating nothing when
/// `hull` has the capacity (at most `points.len() + 1` entries are used).
pub fn convex_hull_into(points: &mut Vec<[f64; 2]>, hull: &mut Vec<[f64; 2]>) {
    let n = sort_dedup(points);
    points.truncate(n);
    hull.clear();
    monotone_chain(points, hull);
}

/// Sorts `p` (x, then y; unstable, no buffer: points equal under this order are bit-identical) and moves
/// its distinct points to the front, keeping the first of equal neighbours (as `Vec::dedup`); returns
/// their count.
fn sort_dedup(p: &mut [[f64; 2]]) -> usize {
    p.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut n = 0;
    for i in 0..p.len() {
        if n == 0 || p[i] != p[n - 1] {
            p[n] = p[i];
            n += 1;
        }
    }
    n
}

/// The stack Andrew's monotone chain builds the hull on: a `Vec`, or a fixed buffer ([`SmallPolygon`]).
trait HullStack {
    fn len(&self) -> usize;
    fn at(&self, i: usize) -> [f64; 2];
    fn push(&mut self, x: [f64; 2]);
    fn pop(&mut self);
}

impl HullStack for Vec<[f64; 2]> {
    fn len(&self) -> usize {
        Vec::len(self)
    }
    fn at(&self, i: usize) -> [f64; 2] {
        self[i]
    }
    fn push(&mut self, x: [f64; 2]) {
        Vec::push(self, x)
    }
    fn pop(&mut self) {
        Vec::pop(self);
    }
}

/// The counter-clockwise hull of `p` (sorted, distinct) pushed on `hull` (empty); fewer than 3 points
/// are pushed as they are.
fn monotone_chain(p: &[[f64; 2]], hull: &mut impl HullStack) {
    if p.len() < 3 {
        for &x in p {
            hull.push(x);
        }
        return;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    for pass in 0..2 {
        let start = hull.len();
        for i in 0..p.len() {
            let q = if pass == 0 { p[i] } else { p[p.len() - 1 - i] };
            while hull.len() >= start + 2 && cross(hull.at(hull.len() - 2), hull.at(hull.len() - 1), q) <= 0.0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
}

/// The most points [`SmallPolygon::hull`] takes.
pub const SMALL_POLYGON_POINTS: usize = 16;

/// A convex polygon of a few vertices on the stack (counter-clockwise; it dereferences to its vertices):
/// the hull of up to [`SMALL_POLYGON_POINTS`] points without allocating, the same vertices in the same
/// order as [`convex_hull`]'s (the stepping law's support polygons, every tick).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmallPolygon {
    // Room for the chain's stack: a pass holds at most all the points on top of the other pass's.
    v: [Vector2<f64>; 2 * SMALL_POLYGON_POINTS],
    n: usize,
}

impl HullStack for SmallPolygon {
    fn len(&self) -> usize {
        self.n
    }
    fn at(&self, i: usize) -> [f64; 2] {
        [self.v[i].x, self.v[i].y]
    }
    fn push(&mut self, x: [f64; 2]) {
        self.v[self.n] = Vector2::new(x[0], x[1]);
        self.n += 1;
    }
    fn pop(&mut self) {
        self.n = self.n.saturating_sub(1);
    }
}

impl SmallPolygon {
    /// The counter-clockwise convex hull of `points` (fewer than 3 distinct ones: sorted). Panics with more
    /// than [`SMALL_POLYGON_POINTS`] points.
    pub fn hull(points: &[Vector2<f64>]) -> SmallPolygon {
        assert!(points.len() <= SMALL_POLYGON_POINTS, "SmallPolygon::hull of {} points (at most {SMALL_POLYGON_POINTS})", points.len());
        let mut p = [[0.0; 2]; SMALL_POLYGON_POINTS];
        for (d, s) in p.iter_mut().zip(points) {
            *d = [s.x, s.y];
        }
        let m = sort_dedup(&mut p[..points.len()]);
        let mut poly = SmallPolygon { v: [Vector2::zeros(); 2 * SMALL_POLYGON_POINTS], n: 0 };
        monotone_chain(&p[..m], &mut poly);
        poly
    }
}

impl std::ops::Deref for SmallPolygon {
    type Target = [Vector2<f64>];
    fn deref(&self) -> &[Vector2<f64>] {
        &self.v[..self.n]
    }
}

/// Signed distance from `x` to the edge of a counter-clockwise convex polygon (> 0 inside; −∞ for fewer
/// than 3 vertices: no support).
pub fn polygon_margin(hull: &[[f64; 2]], x: [f64; 2]) -> f64 {
    if hull.len() < 3 {
        return f64::NEG_INFINITY;
    }
    let mut m = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt();
        m = m.min((ex * (x[1] - a[1]) - ey * (x[0] - a[0])) / len);
    }
    m
}

fn nearest_on_segment(a: &Vector2<f64>, b: &Vector2<f64>, p: &Vector2<f64>) -> Vector2<f64> {
    let ab = b - a;
    let s = ((p - a).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
    a + ab * s
}

/// Signed distance of `p` to the convex CCW polygon: positive outside, negative inside.
pub fn signed_distance(poly: &[Vector2<f64>], p: &Vector2<f64>) -> f64 {
    let n = poly.len();
    let mut inside = n >= 3;
    let mut dmin = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let e = b - a;
        if e.x * (p.y - a.y) - e.y * (p.x - a.x) < 0.0 {
            inside = false;
        }
        dmin = dmin.min((nearest_on_segment(&a, &b, p) - p).norm());
    }
    if inside {
        -dmin
    } else {
        dmin
    }
}

/// The point of the convex polygon nearest to `p` (`p` itself if inside).
pub fn nearest_point(poly: &[Vector2<f64>], p: &Vector2<f64>) -> Vector2<f64> {
    if signed_distance(poly, p) <= 0.0 {
        return *p;
    }
    let n = poly.len();
    let mut best = poly[0];
    for i in 0..n {
        let q = nearest_on_segment(&poly[i], &poly[(i + 1) % n], p);
        if (q - p).norm() < (best - p).norm() {
            best = q;
        }
    }
    best
}

/// Whether two convex polygons overlap (separating axis test).
pub fn polygons_overlap(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> bool {
    for poly in [a, b] {
        for i in 0..poly.len() {
            let e = poly[(i + 1) % poly.len()] - poly[i];
            let axis = Vector2::new(-e.y, e.x);
            let proj = |s: &[Vector2<f64>]| s.iter().map(|v| v.dot(&axis)).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
            let (a0, a1) = proj(a);
            let (b0, b1) = proj(b);
            if a1 < b0 || b1 < a0 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_and_margin() {
        let h = convex_hull(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5], [1.0, 1.0]]);
        assert_eq!(h, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert!((polygon_margin(&h, [0.5, 0.5]) - 0.5).abs() < 1e-12);
        assert!((polygon_margin(&h, [1.5, 0.5]) + 0.5).abs() < 1e-12);
        assert_eq!(convex_hull(vec![[1.0, 0.0], [0.0, 0.0]]), vec![[0.0, 0.0], [1.0, 0.0]]);
        assert_eq!(polygon_margin(&[[0.0, 0.0], [1.0, 0.0]], [0.5, 0.0]), f64::NEG_INFINITY);
    }

    #[test]
    fn polygon_helpers() {
        let sq = SmallPolygon::hull(&[Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(1.0, 1.0), Vector2::new(0.0, 1.0), Vector2::new(0.5, 0.5)]);
        assert_eq!(sq.len(), 4);
        assert!((signed_distance(&sq, &Vector2::new(0.5, 0.5)) + 0.5).abs() < 1e-12);
        assert!((signed_distance(&sq, &Vector2::new(2.0, 0.5)) - 1.0).abs() < 1e-12);
        assert!((nearest_point(&sq, &Vector2::new(2.0, 2.0)) - Vector2::new(1.0, 1.0)).norm() < 1e-12);
        let moved: Vec<Vector2<f64>> = sq.iter().map(|v| v + Vector2::new(1.01, 0.0)).collect();
        assert!(!polygons_overlap(&sq, &moved));
        let near: Vec<Vector2<f64>> = sq.iter().map(|v| v + Vector2::new(0.99, 0.5)).collect();
        assert!(polygons_overlap(&sq, &near));
    }

    #[test]
    fn the_small_polygon_is_the_vec_hull_bit_for_bit() {
        // Random point sets of 1-16 points on a coarse grid (so duplicates and collinear points occur) or
        // uniform, and footprints of two rotated soles: the same vertices, in the same order, to the bit.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut unit = move || (next() % 1_000_000) as f64 * 1e-6;
        for trial in 0..3000 {
            let pts: Vec<Vector2<f64>> = match trial % 3 {
                0 | 1 => {
                    let n = 1 + (unit() * SMALL_POLYGON_POINTS as f64) as usize;
                    (0..n)
                        .map(|_| {
                            if trial % 3 == 0 {
                                Vector2::new((unit() * 5.0).floor() * 0.25, (unit() * 5.0).floor() * 0.25)
                            } else {
                                Vector2::new(unit() - 0.5, unit() - 0.5)
                            }
                        })
                        .collect()
                }
                _ => {
                    // The 8 corners of two 16 x 9 cm soles, each yawed and placed at random (up to a
                    // few degrees apart: nearly collinear edges), as the stepping law's supports.
                    let mut corners = Vec::with_capacity(8);
                    for side in [-1.0, 1.0] {
                        let yaw = (unit() - 0.5) * if trial % 2 == 0 { 0.1 } else { 1.0 };
                        let c = Vector2::new((unit() - 0.5) * 0.2, side * (0.05 + unit() * 0.05));
                        let (s, co) = yaw.sin_cos();
                        for (x, y) in [(0.1, 0.045), (0.1, -0.045), (-0.06, -0.045), (-0.06, 0.045)] {
                            corners.push(c + Vector2::new(co * x - s * y, s * x + co * y));
                        }
                    }
                    corners
                }
            };
            let small = SmallPolygon::hull(&pts);
            let vec = convex_hull(pts.iter().map(|p| [p.x, p.y]).collect());
            let small_bits: Vec<[u64; 2]> = small.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect();
            let vec_bits: Vec<[u64; 2]> = vec.iter().map(|p| [p[0].to_bits(), p[1].to_bits()]).collect();
            assert_eq!(small_bits, vec_bits, "points {pts:?}");
        }
    }

}
