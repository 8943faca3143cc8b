//! Butterworth low-pass design and zero-lag (forward-backward) filtering, exactly as
//! `scipy.signal.butter(2, fc / (fs / 2))` and `scipy.signal.filtfilt(b, a, x)` with scipy's defaults
//! (odd extension, padlen = 3 max(len(a), len(b)), initial conditions from `lfilter_zi`).
//! Hand-written because no Rust crate reproduces filtfilt's edge handling to 1e-9.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// A digital IIR filter: numerator `b` and denominator `a` (a[0] = 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Iir {
    pub b: Vec<f64>,
    pub a: Vec<f64>,
}

/// Winter's correction of the cutoff of a 2nd-order Butterworth run `passes` times, so that the
/// cascade's −3 dB point is the requested cutoff (Winter 2009, eq 3.13): fc / (2^(1/passes) − 1)^(1/4).
pub fn winter_corrected_cutoff_hz(cutoff_hz: f64, passes: u32) -> f64 {
    cutoff_hz / (2f64.powf(1.0 / passes as f64) - 1.0).powf(0.25)
}

/// 2nd-order Butterworth low-pass for a cutoff (Hz) at a sampling rate (Hz): bilinear transform with
/// pre-warping, K = tan(π fc / fs). Errors unless 0 < fc < fs / 2.
///
/// ```
/// let f = sts_lab::signal::filter::butter2_lowpass(6.0, 100.0).unwrap();
/// let dc: f64 = f.b.iter().sum::<f64>() / f.a.iter().sum::<f64>();
/// assert!((dc - 1.0).abs() < 1e-12);   // unit gain at 0 Hz
/// ```
pub fn butter2_lowpass(cutoff_hz: f64, rate_hz: f64) -> Result<Iir> {
    if !(cutoff_hz > 0.0 && cutoff_hz < 0.5 * rate_hz) {
        return Err(Error::Usage(format!(
            "Butterworth cutoff {cutoff_hz} Hz: expected between 0 and half the sampling rate ({} Hz)",
            0.5 * rate_hz
        )));
    }
    let k = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
    let s2 = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + s2 * k + k * k);
    let b0 = k * k * norm;
    Ok(Iir {
        b: vec![b0, 2.0 * b0, b0],
        a: vec![1.0, 2.0 * (k * k - 1.0) * norm, (1.0 - s2 * k + k * k) * norm],
    })
}

impl Iir {
    fn order(&self) -> usize {
        self.a.len().max(self.b.len()) - 1
    }

    /// Padded coefficient vectors of equal length.
    fn padded(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.order() + 1;
        let mut b = self.b.clone();
        let mut a = self.a.clone();
        b.resize(n, 0.0);
        a.resize(n, 0.0);
        (b, a)
    }

    /// Direct-form II transposed filtering from state `z` (length = order), like `scipy.signal.lfilter`.
    pub fn lfilter(&self, x: &[f64], z: &mut [f64]) -> Vec<f64> {
        let (b, a) = self.padded();
        let n = z.len();
        x.iter()
            .map(|&xi| {
                let y = b[0] * xi + z[0];
                for k in 0..n {
                    let next = if k + 1 < n { z[k + 1] } else { 0.0 };
                    z[k] = b[k + 1] * xi - a[k + 1] * y + next;
                }
                y
            })
            .collect()
    }

    /// Steady-state initial conditions for a unit step, like `scipy.signal.lfilter_zi`:
    /// (I − Aᵀ) zi = b[1:] − a[1:] b[0], A the companion matrix of `a`.
    pub fn lfilter_zi(&self) -> Result<Vec<f64>> {
        let (b, a) = self.padded();
        let n = self.order();
        let mut m = DMatrix::<f64>::identity(n, n);
        for i in 0..n {
            m[(i, 0)] += a[i + 1];
            if i + 1 < n {
                m[(i, i + 1)] -= 1.0;
            }
        }
        let rhs = DVector::from_fn(n, |i, _| b[i + 1] - a[i + 1] * b[0]);
        m.lu()
            .solve(&rhs)
            .map(|v| v.iter().copied().collect())
            .ok_or_else(|| Error::Bug("lfilter_zi: singular system".into()))
    }

    /// Zero-lag forward-backward filtering, like `scipy.signal.filtfilt(b, a, x)` with its defaults.
    /// Errors when the signal is not longer than the padding (3 (order + 1) samples).
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>> {
        let pad = 3 * (self.order() + 1);
        let n = x.len();
        if n <= pad {
            return Err(Error::Usage(format!(
                "filtfilt: signal of {n} samples, expected more than {pad}"
            )));
        }
        let zi = self.lfilter_zi()?;
        let mut ext = Vec::with_capacity(n + 2 * pad);
        ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
        let mut z: Vec<f64> = zi.iter().map(|v| v * ext[0]).collect();
        let mut y = self.lfilter(&ext, &mut z);
        y.reverse();
        let mut z: Vec<f64> = zi.iter().map(|v| v * y[0]).collect();
        let mut y = self.lfilter(&y, &mut z);
        y.reverse();
        Ok(y[pad..pad + n].to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One fixture case: name, rate (Hz), cutoff (Hz), b, a, input, scipy's output.
    type Case = (String, f64, f64, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

    /// The fixture holds scipy 1.17's butter + filtfilt on three signals (tests/fixtures, with the
    /// script that wrote it); this code must match to 1e-9 relative.
    #[test]
    fn matches_scipy_filtfilt() {
        let text = include_str!("../../tests/fixtures/filtfilt_fixture.csv");
        let mut rdr = csv::Reader::from_reader(text.as_bytes());
        let mut cases: Vec<Case> = Vec::new();
        for rec in rdr.records() {
            let r = rec.unwrap();
            let f = |i: usize| r[i].parse::<f64>().unwrap();
            if cases.last().is_none_or(|c| c.0 != r[0]) {
                cases.push((
                    r[0].to_string(),
                    f(1),
                    f(2),
                    (3..6).map(f).collect(),
                    (6..9).map(f).collect(),
                    vec![],
                    vec![],
                ));
            }
            let c = cases.last_mut().unwrap();
            c.5.push(f(9));
            c.6.push(f(10));
        }
        assert_eq!(cases.len(), 3);
        for (name, fs, fc, b, a, x, y) in cases {
            let filt = butter2_lowpass(fc, fs).unwrap();
            for (p, q) in filt.b.iter().zip(&b).chain(filt.a.iter().zip(&a)) {
                assert!(
                    (p - q).abs() <= 1e-12 * q.abs().max(1e-3),
                    "{name}: coefficient {p} vs scipy {q}"
                );
            }
            let out = filt.filtfilt(&x).unwrap();
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, (p, q)) in out.iter().zip(&y).enumerate() {
                assert!((p - q).abs() <= 1e-9 * scale, "{name}[{i}]: {p} vs scipy {q}");
            }
        }
    }

    #[test]
    fn constant_passes_unchanged_and_short_signal_is_an_error() {
        let f = butter2_lowpass(6.0, 2048.0).unwrap();
        let y = f.filtfilt(&[3.5; 100]).unwrap();
        assert!(y.iter().all(|v| (v - 3.5).abs() < 1e-9), "{:?}", &y[..3]);
        assert!(f.filtfilt(&[1.0; 9]).is_err());
        assert!(butter2_lowpass(60.0, 100.0).is_err());
    }

    /// Winter's factor for two passes: (√2 − 1)^(1/4) = 0.802 -> 6 Hz becomes 7.48 Hz.
    #[test]
    fn winter_correction() {
        assert!((winter_corrected_cutoff_hz(6.0, 2) - 6.0 / (2f64.sqrt() - 1.0).powf(0.25)).abs() < 1e-12);
        assert!((winter_corrected_cutoff_hz(6.0, 2) - 7.4786).abs() < 1e-3);
    }
}
