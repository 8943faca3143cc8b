//! Marker gap filling (docs/data-contract.md): linear interpolation inside the recording, the nearest value held
//! at the ends; a gap longer than the allowed duration is reported instead of filled.

/// A gap too long to fill: where it starts (s from the start) and how long it lasts (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LongGap {
    pub start_s: f64,
    pub duration_s: f64,
}

/// Fill the NaN runs of `x` (sampled at `rate_hz`). Runs longer than `max_gap_s` are left unfilled and
/// the longest is returned as an error; a signal without any value is an error of its full length.
///
/// ```
/// use sts_lab::signal::gaps::fill_gaps;
/// let mut x = [f64::NAN, 1.0, f64::NAN, 3.0, f64::NAN];
/// fill_gaps(&mut x, 100.0, 0.5).unwrap();
/// assert_eq!(x, [1.0, 1.0, 2.0, 3.0, 3.0]);
/// ```
pub fn fill_gaps(x: &mut [f64], rate_hz: f64, max_gap_s: f64) -> Result<(), LongGap> {
    let n = x.len();
    let Some(first) = x.iter().position(|v| !v.is_nan()) else {
        return Err(LongGap {
            start_s: 0.0,
            duration_s: n as f64 / rate_hz,
        });
    };
    let mut longest: Option<LongGap> = None;
    let mut i = 0;
    while i < n {
        if !x[i].is_nan() {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && x[i].is_nan() {
            i += 1;
        }
        let len = i - start;
        let duration_s = len as f64 / rate_hz;
        if duration_s > max_gap_s {
            if longest.is_none_or(|g| duration_s > g.duration_s) {
                longest = Some(LongGap {
                    start_s: start as f64 / rate_hz,
                    duration_s,
                });
            }
            continue;
        }
        match (start.checked_sub(1).map(|k| x[k]), x.get(i).copied()) {
            (Some(a), Some(b)) => {
                for k in 0..len {
                    x[start + k] = a + (b - a) * (k + 1) as f64 / (len + 1) as f64;
                }
            }
            (Some(a), None) => x[start..].fill(a),
            (None, Some(b)) => x[start..i].fill(b),
            (None, None) => unreachable!("a value exists at index {first}"),
        }
    }
    longest.map_or(Ok(()), Err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_inside_nearest_at_ends() {
        let nan = f64::NAN;
        let mut x = [nan, nan, 2.0, nan, nan, nan, 6.0, nan];
        fill_gaps(&mut x, 10.0, 0.5).unwrap();
        assert_eq!(x, [2.0, 2.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.0]);
    }

    #[test]
    fn long_gap_is_reported_with_time() {
        let mut x = vec![1.0; 100];
        for v in &mut x[20..80] {
            *v = f64::NAN; // 0.6 s at 100 Hz, from 0.2 s
        }
        x[5] = f64::NAN;
        let g = fill_gaps(&mut x, 100.0, 0.5).unwrap_err();
        assert!((g.start_s - 0.2).abs() < 1e-12 && (g.duration_s - 0.6).abs() < 1e-12);
        assert_eq!(x[5], 1.0); // short gaps are still filled
        let mut y = [f64::NAN; 4];
        assert_eq!(fill_gaps(&mut y, 100.0, 0.5).unwrap_err().duration_s, 0.04);
    }
}
