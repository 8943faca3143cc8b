//! Bézier curves of 2-D control points (time s, value) in the time domain (section 3.2.1, eq 3.5):
//! evaluation by de Casteljau, derivatives in u, degree elevation (eq 3.13), the inverse t -> u, the
//! value's first and second time derivatives, and their exact derivatives with respect to every
//! control point (the time coordinates through the implicit function theorem for t -> u).

/// A Bézier curve p(u) = Σ p_i C(n, i) u^i (1 − u)^(n−i), u ∈ [0, 1] (eq 3.5), with control points
/// (time in s, value in the coordinate's unit: m or rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Bezier {
    pub points: Vec<[f64; 2]>,
}

/// The inverse t -> u stops when t(u) is this close to the target, relative to the end time ...
const TIME_TOL: f64 = 1e-15;
/// ... or when the bracket on u is this narrow.
const INVERSE_TOL: f64 = 1e-16;

impl Bezier {
    /// A curve through `points` (at least one).
    pub fn new(points: Vec<[f64; 2]>) -> Self {
        Bezier { points }
    }

    /// Degree n (number of points − 1).
    pub fn degree(&self) -> usize {
        self.points.len().saturating_sub(1)
    }

    /// p(u) by de Casteljau's algorithm (numerically stable for any degree).
    ///
    /// ```
    /// use sts_lab::motion::Bezier;
    /// let b = Bezier::new(vec![[0.0, 1.0], [0.5, 1.0]]); // eq 3.8: quiet sitting at X = 1
    /// assert_eq!(b.eval(0.5), [0.25, 1.0]);              // eq 3.9
    /// ```
    pub fn eval(&self, u: f64) -> [f64; 2] {
        casteljau(&self.points, u)
    }

    /// The hodograph dp/du, a curve of degree n − 1 with points n (p_{i+1} − p_i).
    pub fn derivative(&self) -> Bezier {
        let n = self.degree() as f64;
        Bezier::new(
            self.points
                .windows(2)
                .map(|w| [n * (w[1][0] - w[0][0]), n * (w[1][1] - w[0][1])])
                .collect(),
        )
    }

    /// The same curve with one more control point (eq 3.13):
    /// p'_i = i/(n+1) p_{i−1} + (1 − i/(n+1)) p_i, i = 0..n+1.
    ///
    /// ```
    /// use sts_lab::motion::Bezier;
    /// let b = Bezier::new(vec![[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]]);
    /// let e = b.elevate();
    /// assert_eq!(e.points.len(), 4);
    /// assert!((e.eval(0.3)[1] - b.eval(0.3)[1]).abs() < 1e-15);
    /// ```
    pub fn elevate(&self) -> Bezier {
        let n = self.degree();
        let np1 = (n + 1) as f64;
        let p = &self.points;
        let points = (0..=n + 1)
            .map(|i| {
                let a = i as f64 / np1;
                let prev = if i == 0 { p[0] } else { p[i - 1] };
                let this = if i == n + 1 { p[n] } else { p[i] };
                [a * prev[0] + (1.0 - a) * this[0], a * prev[1] + (1.0 - a) * this[1]]
            })
            .collect();
        Bezier { points }
    }

    /// Whether the time coordinates increase strictly (eq 3.10); then t(u) is strictly increasing
    /// and [`Bezier::u_at`] is well defined.
    pub fn times_increase(&self) -> bool {
        self.points.windows(2).all(|w| w[1][0] > w[0][0])
    }

    /// The u with t(u) = `t_s` (s), clamped to [0, 1], by Newton steps safeguarded with bisection.
    /// Needs strictly increasing time coordinates.
    ///
    /// ```
    /// use sts_lab::motion::Bezier;
    /// let b = Bezier::new(vec![[0.5, 0.0], [1.0, 0.0], [3.0, 1.0], [4.5, 1.0]]);
    /// let u = b.u_at(2.0);
    /// assert!((b.eval(u)[0] - 2.0).abs() < 1e-12);
    /// ```
    pub fn u_at(&self, t_s: f64) -> f64 {
        self.sampler().u_at(t_s)
    }

    /// The value and its first and second time derivatives at time `t_s` (s): with ' = d/du,
    /// dv/dt = v'/t', d²v/dt² = (v'' t' − v' t'') / t'³.
    ///
    /// ```
    /// use sts_lab::motion::Bezier;
    /// // straight line in (t, v): v = 2 t, so dv/dt = 2 and d²v/dt² = 0
    /// let b = Bezier::new(vec![[0.0, 0.0], [1.0, 2.0], [2.0, 4.0]]);
    /// let (v, dv, ddv) = b.value_at(1.5);
    /// assert!((v - 3.0).abs() < 1e-12 && (dv - 2.0).abs() < 1e-12 && ddv.abs() < 1e-9);
    /// ```
    pub fn value_at(&self, t_s: f64) -> (f64, f64, f64) {
        self.sampler().value_at(t_s)
    }

    /// A sampler of the curve: the curve with its first three hodographs, for many times.
    pub fn sampler(&self) -> Sampler {
        let d1 = self.derivative();
        let d2 = d1.derivative();
        let d3 = d2.derivative();
        let n = self.degree();
        Sampler {
            weighted: [self, &d1, &d2, &d3].map(weighted),
            degree: n,
            powers_u: vec![1.0; n + 1],
            powers_v: vec![1.0; n + 1],
            last_u: 0.0,
        }
    }
}

/// A curve's control points times their binomial coefficients, C(n, i) p_i, so that
/// p(u) = Σ C(n, i) p_i u^i (1 − u)^(n−i) (eq 3.5) is a sum over the powers of u and 1 − u.
fn weighted(curve: &Bezier) -> Vec<[f64; 2]> {
    let n = curve.degree();
    let mut binomial = 1.0;
    curve
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let w = [binomial * p[0], binomial * p[1]];
            binomial = binomial * (n - i) as f64 / (i + 1) as f64;
            w
        })
        .collect()
}

/// Control points evaluated without allocation up to this many (degree 15).
const STACK_POINTS: usize = 16;

/// de Casteljau's algorithm on `points` at `u` (on the stack for up to [`STACK_POINTS`] points).
fn casteljau(points: &[[f64; 2]], u: f64) -> [f64; 2] {
    fn reduce(p: &mut [[f64; 2]], u: f64) -> [f64; 2] {
        let n = p.len();
        for r in 1..n {
            for i in 0..n - r {
                p[i] = [
                    (1.0 - u) * p[i][0] + u * p[i + 1][0],
                    (1.0 - u) * p[i][1] + u * p[i + 1][1],
                ];
            }
        }
        p.first().copied().unwrap_or([0.0, 0.0])
    }
    if points.len() <= STACK_POINTS {
        let mut buf = [[0.0; 2]; STACK_POINTS];
        buf[..points.len()].copy_from_slice(points);
        reduce(&mut buf[..points.len()], u)
    } else {
        reduce(&mut points.to_vec(), u)
    }
}

/// A curve prepared for evaluation at many times: its hodographs are built once with their
/// binomial coefficients, each point is O(n) sums over the powers of u and 1 − u (all terms of one
/// sign: as stable as de Casteljau's O(n²) algorithm), and each inverse t -> u starts from the
/// previous one (fast for increasing times, exact for any order).
pub struct Sampler {
    /// The curve and its first three hodographs, [`weighted`].
    weighted: [Vec<[f64; 2]>; 4],
    degree: usize,
    /// u^i and (1 − u)^i, i = 0..=n, at the u last set.
    powers_u: Vec<f64>,
    powers_v: Vec<f64>,
    last_u: f64,
}

/// ∂(value, dv/dt, d²v/dt²)/∂(control point coordinates) of a curve at one time: per control point,
/// with respect to its time (`time`, per s) and its value (`value`, dimensionless).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlPartials {
    pub time: Vec<[f64; 3]>,
    pub value: Vec<[f64; 3]>,
}

/// Per control point of a degree-`n` curve: its basis function and the basis' first and second
/// derivatives in u (dB_i/du = n (B^(n−1)_(i−1) − B^(n−1)_i), and likewise twice), from the powers
/// u^i and (1 − u)^i, i = 0..=n.
fn basis_with_derivatives(n: usize, powers_u: &[f64], powers_v: &[f64]) -> Vec<[f64; 3]> {
    let bernstein = |k: usize| -> Vec<f64> {
        let mut binomial = 1.0;
        (0..=k)
            .map(|i| {
                let b = binomial * powers_u[i] * powers_v[k - i];
                binomial = binomial * (k - i) as f64 / (i + 1) as f64;
                b
            })
            .collect()
    };
    let (b0, b1, b2) = (
        bernstein(n),
        if n >= 1 { bernstein(n - 1) } else { Vec::new() },
        if n >= 2 { bernstein(n - 2) } else { Vec::new() },
    );
    let at = |b: &[f64], i: isize| {
        if i < 0 || i as usize >= b.len() {
            0.0
        } else {
            b[i as usize]
        }
    };
    let nf = n as f64;
    (0..=n as isize)
        .map(|i| {
            let d1 = nf * (at(&b1, i - 1) - at(&b1, i));
            let d2 = nf * (nf - 1.0) * (at(&b2, i - 2) - 2.0 * at(&b2, i - 1) + at(&b2, i));
            [b0[i as usize], d1, d2]
        })
        .collect()
}

impl Sampler {
    /// Fill the powers of `u` and 1 − `u`.
    fn set_u(&mut self, u: f64) {
        for i in 1..=self.degree {
            self.powers_u[i] = self.powers_u[i - 1] * u;
            self.powers_v[i] = self.powers_v[i - 1] * (1.0 - u);
        }
    }

    /// Point `level` (0 the curve, 1-3 its hodographs) at the u last set.
    fn point(&self, level: usize) -> [f64; 2] {
        let w = &self.weighted[level];
        let k = w.len().saturating_sub(1);
        w.iter().enumerate().fold([0.0, 0.0], |acc, (i, p)| {
            let b = self.powers_u[i] * self.powers_v[k - i];
            [acc[0] + b * p[0], acc[1] + b * p[1]]
        })
    }

    /// The u with t(u) = `t_s` (s), clamped to [0, 1], by Newton steps safeguarded with bisection.
    pub fn u_at(&mut self, t_s: f64) -> f64 {
        let (first, last) = (self.weighted[0][0][0], self.weighted[0][self.degree][0]);
        let (t0, t1) = (first, last); // the end weights are the end points (C(n, 0) = C(n, n) = 1)
        if t_s <= t0 {
            return 0.0;
        }
        if t_s >= t1 {
            return 1.0;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut u = if self.last_u > 0.0 {
            self.last_u
        } else {
            (t_s - t0) / (t1 - t0)
        };
        let tol_t = TIME_TOL * t1.abs().max(1.0);
        for _ in 0..100 {
            self.set_u(u);
            let f = self.point(0)[0] - t_s;
            if f.abs() <= tol_t {
                break;
            }
            if f > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            if hi - lo < INVERSE_TOL {
                break;
            }
            let slope = self.point(1)[0];
            let newton = u - f / slope;
            u = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        self.last_u = u;
        u
    }

    /// ∂(value, dv/dt, d²v/dt²)/∂(control point coordinates) at `t_s` (s, inside the curve's time
    /// span). A control time moves u at fixed t: ∂u/∂t_i = −B_i(u) / t'(u) (implicit function
    /// theorem on t(u) = t_s); the derivatives in u come from the hodographs.
    ///
    /// ```
    /// use sts_lab::motion::Bezier;
    /// // a straight line in time: v = 2 t on [0, 1]; moving the end value moves v(0.5) by B_1(0.5)
    /// let b = Bezier::new(vec![[0.0, 0.0], [1.0, 2.0]]);
    /// let p = b.sampler().partials_at(0.5);
    /// assert!((p.value[1][0] - 0.5).abs() < 1e-12 && (p.value[1][1] - 1.0).abs() < 1e-12);
    /// // moving the end time to 1 + ε stretches the line: v(0.5) falls by v'(0.5) · u = 1 per s
    /// assert!((p.time[1][0] + 1.0).abs() < 1e-12);
    /// ```
    pub fn partials_at(&mut self, t_s: f64) -> ControlPartials {
        let u = self.u_at(t_s);
        self.set_u(u);
        let ([t1, v1], [t2, v2], [t3, v3]) = (self.point(1), self.point(2), self.point(3));
        let n = v2 * t1 - v1 * t2; // d²v/dt² = n / t1³
        let (c1, c2, c3, c4) = (t1, t1 * t1, t1.powi(3), t1.powi(4));
        // derivatives in u of (v, dv/dt, d²v/dt²) at fixed control points
        let du = [v1, n / c2, (v3 * t1 - v1 * t3) / c3 - 3.0 * n * t2 / c4];
        let basis = basis_with_derivatives(self.degree, &self.powers_u, &self.powers_v);
        let value = basis
            .iter()
            .map(|&[b, db, ddb]| [b, db / c1, (ddb * t1 - db * t2) / c3])
            .collect();
        let time = basis
            .iter()
            .map(|&[b, db, ddb]| {
                let u_rate = -b / t1;
                let fixed_u = [0.0, -v1 * db / c2, (v2 * db - v1 * ddb) / c3 - 3.0 * n * db / c4];
                std::array::from_fn(|k| du[k] * u_rate + fixed_u[k])
            })
            .collect();
        ControlPartials { time, value }
    }

    /// The value and its first and second time derivatives at `t_s` (s), as [`Bezier::value_at`].
    pub fn value_at(&mut self, t_s: f64) -> (f64, f64, f64) {
        let u = self.u_at(t_s);
        self.set_u(u);
        let (p, p1, p2) = (self.point(0), self.point(1), self.point(2));
        let (t1, v1, t2, v2) = (p1[0], p1[1], p2[0], p2[1]);
        (p[1], v1 / t1, (v2 * t1 - v1 * t2) / t1.powi(3))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curve with uneven, strictly increasing times and a wiggly value.
    fn sample() -> Bezier {
        Bezier::new(vec![
            [0.5, 0.10],
            [0.7, 0.10],
            [1.6, 0.35],
            [2.1, -0.20],
            [3.9, 0.55],
            [4.5, 0.55],
        ])
    }

    /// Bernstein form (eq 3.5) written out, against de Casteljau.
    #[test]
    fn de_casteljau_equals_bernstein_sum() {
        let b = sample();
        let n = b.degree();
        let binom = |n: usize, k: usize| (0..k).fold(1.0, |acc, j| acc * (n - j) as f64 / (j + 1) as f64);
        for i in 0..=100 {
            let u = i as f64 / 100.0;
            let direct: f64 = (0..=n)
                .map(|k| b.points[k][1] * binom(n, k) * u.powi(k as i32) * (1.0 - u).powi((n - k) as i32))
                .sum();
            assert!((direct - b.eval(u)[1]).abs() < 1e-14);
        }
    }

    /// The sampler's sums over powers against de Casteljau on the curve and its hodographs, at
    /// degree 5 and elevated to 12.
    #[test]
    fn sampler_equals_de_casteljau() {
        let mut b = sample();
        for _ in 0..2 {
            let (d1, mut sampler) = (b.derivative(), b.sampler());
            let d2 = d1.derivative();
            for i in 0..=200 {
                let t = 0.5 + 4.0 * i as f64 / 200.0;
                let u = sampler.u_at(t);
                let (v, dv, ddv) = sampler.value_at(t);
                let (p1, p2) = (d1.eval(u), d2.eval(u));
                assert!((b.eval(u)[0] - t).abs() < 1e-13 && (b.eval(u)[1] - v).abs() < 1e-14);
                assert!((p1[1] / p1[0] - dv).abs() < 1e-12);
                let want = (p2[1] * p1[0] - p1[1] * p2[0]) / p1[0].powi(3);
                assert!((want - ddv).abs() < 1e-10 * want.abs().max(1.0), "{want} vs {ddv}");
            }
            b = (0..7).fold(b, |c, _| c.elevate());
        }
    }

    #[test]
    fn elevation_keeps_the_curve_at_1000_points() {
        let b = sample();
        let mut e = b.clone();
        for _ in 0..5 {
            e = e.elevate();
        }
        assert_eq!(e.points.len(), b.points.len() + 5);
        assert!(e.times_increase());
        for i in 0..1000 {
            let u = i as f64 / 999.0;
            let (p, q) = (b.eval(u), e.eval(u));
            assert!((p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12, "u {u}");
        }
    }

    #[test]
    fn inverse_time_is_exact() {
        let b = sample();
        for i in 0..=1000 {
            let t = 0.5 + 4.0 * i as f64 / 1000.0;
            let u = b.u_at(t);
            assert!((b.eval(u)[0] - t).abs() < 1e-12, "t {t}");
        }
    }

    #[test]
    fn time_derivatives_match_finite_differences() {
        let b = sample();
        let h = 1e-5;
        for i in 1..40 {
            let t = 0.5 + 4.0 * i as f64 / 40.0;
            let (_, dv, ddv) = b.value_at(t);
            let v = |t: f64| b.value_at(t).0;
            let fd1 = (v(t + h) - v(t - h)) / (2.0 * h);
            let fd2 = (v(t + h) - 2.0 * v(t) + v(t - h)) / (h * h);
            assert!((fd1 - dv).abs() < 1e-7, "t {t}: {fd1} vs {dv}");
            assert!((fd2 - ddv).abs() < 1e-3 * ddv.abs().max(1.0), "t {t}: {fd2} vs {ddv}");
        }
    }

    /// Every control partial against fourth-order central differences of the curve moved by that
    /// coordinate alone.
    #[test]
    fn control_partials_match_finite_differences() {
        let b = sample();
        let h = 1e-4;
        for i in 1..20 {
            let t = 0.5 + 4.0 * i as f64 / 20.0 + 0.013;
            let p = b.sampler().partials_at(t);
            for (j, coord) in (0..b.points.len()).flat_map(|j| [(j, 0), (j, 1)]) {
                if coord == 0 && (j == 0 || j == b.degree()) {
                    continue; // the end times bound the span that holds t
                }
                let at = |d: f64| {
                    let mut q = b.clone();
                    q.points[j][coord] += d;
                    let (v, dv, ddv) = q.value_at(t);
                    [v, dv, ddv]
                };
                let (p2, p1, m1, m2) = (at(2.0 * h), at(h), at(-h), at(-2.0 * h));
                let exact = if coord == 0 { p.time[j] } else { p.value[j] };
                for k in 0..3 {
                    let fd = (-p2[k] + 8.0 * p1[k] - 8.0 * m1[k] + m2[k]) / (12.0 * h);
                    let scale = exact[k].abs().max(1.0);
                    assert!(
                        (fd - exact[k]).abs() < 1e-6 * scale,
                        "t {t} point {j}.{coord} k {k}: {fd} vs {}",
                        exact[k]
                    );
                }
            }
        }
    }
}
