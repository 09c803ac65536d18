//! The transcendental functions of the step path, from the pure-Rust `libm` crate (a port
//! of musl's libm) instead of the platform's C library, so that the same inputs give the
//! same outputs bit for bit on every platform the FMUs ship for (linux64 glibc, win64
//! msvcrt/ucrt each round sin/cos/atan2/exp differently in the last bit). `sqrt` needs no
//! wrapper: IEEE 754 requires it correctly rounded, and Rust lowers it to the SSE2
//! instruction on every x86-64 target.

/// (sin x, cos x).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// Four-quadrant arctangent of y / x.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// √(x² + y²) without undue overflow or underflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// eˣ.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// Arc cosine of x (x in [-1, 1]).
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The libm results agree with the platform's to within an ulp or two (both are
    /// faithfully rounded), and satisfy the identities the step path relies on.
    #[test]
    fn agrees_with_std_and_identities() {
        let mut rng = crate::test_rng::Rng(0x9e37_79b9_7f4a_7c15);
        for _ in 0..10_000 {
            let x = rng.uniform(-40.0, 40.0);
            let y = rng.uniform(-40.0, 40.0);
            let (s, c) = sin_cos(x);
            let (ss, cs) = x.sin_cos();
            assert!((s - ss).abs() <= 2.0 * f64::EPSILON, "sin {x}");
            assert!((c - cs).abs() <= 2.0 * f64::EPSILON, "cos {x}");
            assert!((s * s + c * c - 1.0).abs() <= 4.0 * f64::EPSILON);
            let a = atan2(y, x);
            assert!((a - y.atan2(x)).abs() <= 2.0 * f64::EPSILON * a.abs().max(1.0));
            let (sa, ca) = sin_cos(a);
            let r = hypot(x, y);
            assert!((r - x.hypot(y)).abs() <= 2.0 * f64::EPSILON * r);
            assert!((r * ca - x).abs() <= 1e-13 * r && (r * sa - y).abs() <= 1e-13 * r);
            let e = exp(x / 4.0);
            assert!((e - (x / 4.0).exp()).abs() <= 2.0 * f64::EPSILON * e);
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(atan2(0.0, 1.0), 0.0);
        assert_eq!(hypot(3.0, 4.0), 5.0);
    }
}
