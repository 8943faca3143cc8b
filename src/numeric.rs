//! Scalar root finding shared by the twin and the prediction (a bracketing bisection: the functions
//! are cheap, and a guaranteed bracket matters more than speed).

/// A root of a monotone `f` on [`lo`, `hi`] by bisection to machine precision; `None` without a
/// sign change.
///
/// ```
/// use sts_lab::numeric::bisect;
/// let r = bisect(|x| x * x - 2.0, 0.0, 2.0).unwrap();
/// assert!((r - 2f64.sqrt()).abs() < 1e-12);
/// assert!(bisect(|x| x * x + 1.0, 0.0, 2.0).is_none());
/// ```
pub fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> Option<f64> {
    let flo = f(lo);
    if flo * f(hi) > 0.0 {
        return None;
    }
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if (f(m) > 0.0) == (flo > 0.0) {
            lo = m;
        } else {
            hi = m;
        }
    }
    Some(0.5 * (lo + hi))
}
