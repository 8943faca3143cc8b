//! Processing choices shared by `ingest` and the twin's truth (which applies the same filter to its
//! noise-free signals, so that truth and measurement differ only by what a lab adds: noise, offsets,
//! calibration rounding, landmark estimation).

/// Processing choices (docs/data-contract.md).
#[derive(Debug, Clone, PartialEq, serde::Serialize, clap::Args)]
pub struct IngestConfig {
    /// Butterworth cutoff, Hz (section 4.1.3: 6 Hz).
    #[arg(long, default_value_t = IngestConfig::default().cutoff_hz)]
    pub cutoff_hz: f64,
    /// Apply Winter's correction of the cutoff for the dual pass (off by default).
    #[arg(long = "winter")]
    pub winter_correction: bool,
    /// Longest marker gap that is filled, s.
    #[arg(long, default_value_t = IngestConfig::default().max_gap_s)]
    pub max_gap_s: f64,
    /// Contact loss: seat force below this fraction of body weight (default 1 %).
    #[arg(skip = IngestConfig::default().contact_loss_fraction)]
    pub contact_loss_fraction: f64,
    /// The seat-off convention in place of lab.toml's `[events] seat_off_fx` (`None`: lab.toml's).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[arg(skip)]
    pub seat_off_fx: Option<crate::events::SeatOffRule>,
}

impl Default for IngestConfig {
    fn default() -> Self {
        IngestConfig {
            cutoff_hz: 6.0,
            winter_correction: false,
            max_gap_s: 0.5,
            contact_loss_fraction: 0.01,
            seat_off_fx: None,
        }
    }
}

impl IngestConfig {
    /// Every choice in its valid range, or the option and what it expects.
    ///
    /// ```
    /// let mut c = sts_lab::processing::IngestConfig::default();
    /// assert!(c.check().is_ok());
    /// c.cutoff_hz = 0.0;
    /// assert!(c.check().unwrap_err().0 == "--cutoff-hz");
    /// ```
    pub fn check(&self) -> Result<(), (&'static str, &'static str)> {
        if !(self.cutoff_hz > 0.0 && self.cutoff_hz.is_finite()) {
            return Err(("--cutoff-hz", "expected a positive cutoff in Hz"));
        }
        if !(self.max_gap_s >= 0.0 && self.max_gap_s.is_finite()) {
            return Err(("--max-gap-s", "expected a non-negative gap in s"));
        }
        if !(self.contact_loss_fraction > 0.0 && self.contact_loss_fraction < 1.0) {
            return Err(("contact_loss_fraction", "expected a fraction of body weight in (0, 1)"));
        }
        Ok(())
    }

    /// Contact loss: the first sample at or after `from` at which the seat's vertical force
    /// `seat_fy_n` (N) falls below [`IngestConfig::contact_loss_fraction`] of `bodyweight_n` (N);
    /// `None` when it never does.
    ///
    /// ```
    /// let c = sts_lab::processing::IngestConfig::default(); // 1 % of body weight
    /// let seat = [600.0, 300.0, 20.0, 5.0, 0.0];
    /// assert_eq!(c.contact_loss(&seat, 0, 600.0), Some(3)); // 5 N < 6 N
    /// assert_eq!(c.contact_loss(&seat[..3], 0, 600.0), None);
    /// ```
    pub fn contact_loss(&self, seat_fy_n: &[f64], from: usize, bodyweight_n: f64) -> Option<usize> {
        let limit_n = self.contact_loss_fraction * bodyweight_n;
        (from..seat_fy_n.len()).find(|&i| seat_fy_n[i] < limit_n)
    }
}
