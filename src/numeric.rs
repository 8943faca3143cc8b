//! Scalar numerics shared by the twin, ingest, the prediction and validation: root finding (a
//! bracketing bisection: the functions are cheap, and a guaranteed bracket matters more than speed),
//! linear interpolation of sampled signals, and the [`Real`] numbers the model's mechanics are
//! written in (plain `f64`, or dual numbers that carry exact derivatives along).

/// A real number that may carry derivatives: `f64`, or a forward-mode dual number of num-dual
/// (e.g. `DualSVec64<9>`: a value with its gradient in nine variables). Functions written for any
/// `Real` give their value with `f64` and, with a dual number, their exact derivatives too.
///
/// ```
/// use num_dual::DualSVec64;
/// use sts_lab::numeric::Real;
/// fn area<T: Real>(r: T) -> T { r * r * std::f64::consts::PI }
/// let r = DualSVec64::<1>::from_re(2.0).derivative(0);
/// let a = area(r);
/// assert_eq!(area(2.0), a.re);
/// assert!((a.eps.unwrap_generic(nalgebra::Const::<1>, nalgebra::U1)[0] - 4.0 * std::f64::consts::PI).abs() < 1e-12);
/// ```
pub trait Real: num_dual::DualNum<f64> + Copy + nalgebra::Scalar {}

impl<T: num_dual::DualNum<f64> + Copy + nalgebra::Scalar> Real for T {}

/// max(x, 0) for any [`Real`] (its derivative 0 where x ≤ 0).
pub fn positive_part<T: Real>(x: T) -> T {
    if x > 0.0 {
        x
    } else {
        T::zero()
    }
}

/// The length of `v` for any [`Real`] (nalgebra's `norm` asks for more than `Real` promises).
///
/// ```
/// assert_eq!(sts_lab::numeric::norm(&nalgebra::Vector3::new(3.0, 0.0, 4.0)), 5.0);
/// ```
pub fn norm<T: Real>(v: &nalgebra::Vector3<T>) -> T {
    v.dot(v).sqrt()
}

/// The constant `v` as a [`Real`] (no derivatives).
pub fn constant<T: Real>(v: f64) -> T {
    T::from(v)
}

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

/// Linear interpolation of the samples `v` at the increasing times `t` (s), at `at` (s; clamped to
/// the ends).
///
/// ```
/// assert_eq!(sts_lab::numeric::interpolate(&[0.0, 1.0, 2.0], &[0.0, 10.0, 30.0], 1.5), 20.0);
/// assert_eq!(sts_lab::numeric::interpolate(&[0.0, 1.0], &[4.0, 6.0], 9.0), 6.0);
/// ```
pub fn interpolate(t: &[f64], v: &[f64], at: f64) -> f64 {
    let k = t.partition_point(|x| *x < at).clamp(1, t.len() - 1);
    let (t0, t1) = (t[k - 1], t[k]);
    let w = if t1 > t0 {
        ((at - t0) / (t1 - t0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    v[k - 1] + w * (v[k] - v[k - 1])
}

/// Linear interpolation of `x`, sampled at `rate_hz` (Hz) from t = 0, at time `t_s` (s; clamped to
/// the ends).
///
/// ```
/// assert_eq!(sts_lab::numeric::interpolate_uniform(&[0.0, 10.0, 30.0], 100.0, 0.015), 20.0);
/// ```
pub fn interpolate_uniform(x: &[f64], rate_hz: f64, t_s: f64) -> f64 {
    let u = (t_s * rate_hz).clamp(0.0, (x.len() - 1) as f64);
    let i = (u.floor() as usize).min(x.len().saturating_sub(2));
    let w = u - i as f64;
    x[i] * (1.0 - w) + x[(i + 1).min(x.len() - 1)] * w
}
