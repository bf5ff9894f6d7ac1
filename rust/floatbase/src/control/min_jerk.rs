//! Minimum-jerk interpolation (Flash & Hogan 1985): `x(s) = x₀ + (x₁ − x₀)(10s³ − 15s⁴ + 6s⁵)`,
//! `s = t / T`, with zero velocity and acceleration at both ends.

/// Position, velocity and acceleration at time `t` of a min-jerk move from `x0` to `x1` in `duration`.
#[inline]
pub fn min_jerk(x0: f64, x1: f64, duration: f64, t: f64) -> (f64, f64, f64) {
    if duration <= 0.0 || t >= duration {
        return (x1, 0.0, 0.0);
    }
    if t <= 0.0 {
        return (x0, 0.0, 0.0);
    }
    let s = t / duration;
    let d = x1 - x0;
    let (s2, s3) = (s * s, s * s * s);
    let pos = x0 + d * s3 * (10.0 - 15.0 * s + 6.0 * s2);
    let vel = d * 30.0 * s2 * (1.0 - s) * (1.0 - s) / duration;
    let acc = d * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (duration * duration);
    (pos, vel, acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences_and_the_ends_are_at_rest() {
        let (x0, x1, d) = (0.3, -1.2, 1.7);
        assert_eq!(min_jerk(x0, x1, d, 0.0), (x0, 0.0, 0.0));
        assert_eq!(min_jerk(x0, x1, d, d), (x1, 0.0, 0.0));
        let h = 1e-6;
        for k in 1..20 {
            let t = d * k as f64 / 20.0;
            let (_, v, a) = min_jerk(x0, x1, d, t);
            let vfd = (min_jerk(x0, x1, d, t + h).0 - min_jerk(x0, x1, d, t - h).0) / (2.0 * h);
            let afd = (min_jerk(x0, x1, d, t + h).1 - min_jerk(x0, x1, d, t - h).1) / (2.0 * h);
            assert!((v - vfd).abs() < 1e-6 && (a - afd).abs() < 1e-5);
        }
    }
}
