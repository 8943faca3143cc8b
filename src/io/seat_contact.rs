//! `analysis/ingest/seat_contact.csv` read back for the buttocks fit: one block of rows per accepted
//! trial (docs/data-contract.md columns).

use super::tables::CsvInput;
use crate::error::Result;
use std::path::Path;

/// One frame of measured seat contact (section 4.1.4 outputs of ingest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// λ = l / L (eq 4.7), dimensionless.
    pub stretch: f64,
    /// dl/dt, m/s (negative while compressing).
    pub rate_m_s: f64,
    /// The trial's undeformed thickness L, m.
    pub undeformed_thickness_m: f64,
    /// Measured buttocks force on the body, vertical, N (positive: the seat pushes up).
    pub force_n: f64,
}

/// The columns of seat_contact.csv (docs/data-contract.md), in the order ingest writes them; the fit reads all
/// but the last (the stretch is recomputed from l and L at full precision).
pub const COLUMNS: [&str; 9] = [
    "participant",
    "trial",
    "t_s",
    "t_rel_contact_loss_s",
    "seat_force_n",
    "it_height_m",
    "deformation_m",
    "deformation_rate_m_per_s",
    "stretch",
];

/// One trial's contact phase (event0 to contact loss).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactTrial {
    pub participant: String,
    pub trial: String,
    /// Time from the start of the recording, s.
    pub t_s: Vec<f64>,
    /// Time relative to contact loss, s (≤ 0).
    pub t_rel_contact_loss_s: Vec<f64>,
    pub frames: Vec<Frame>,
}

/// A trial that could not be used, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct RejectedTrial {
    pub participant: String,
    pub trial: String,
    pub reason: String,
}

/// What was read: the usable trials in file order and the rejected ones.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SeatContact {
    pub trials: Vec<ContactTrial>,
    pub rejected: Vec<RejectedTrial>,
}

/// One row as a frame; the undeformed thickness is L = l − ΔL (eq 4.2), the stretch l / L. Every
/// quantity passes its plausibility gate (src/data/plausibility.toml) or the row is an error at its
/// line and column.
fn frame(csv: &CsvInput, row: usize) -> Result<(f64, f64, Frame)> {
    let n = |k| csv.number(row, k);
    let (l, dl) = (n(5)?, n(6)?);
    let l0 = l - dl;
    let (force, rate) = (n(4)?, n(7)?);
    let gated = [
        ("undeformed_thickness_m", l0, 5),
        ("compression_fraction", -dl / l0, 6),
        ("seat_force_n", force, 4),
        ("deformation_rate_m_per_s", rate, 7),
    ];
    for (quantity, value, k) in gated {
        crate::plausibility::gate(quantity)?
            .check(value)
            .map_err(|m| csv.error(row, k, &m.to_string()))?;
    }
    Ok((
        n(2)?,
        n(3)?,
        Frame {
            stretch: l / l0,
            rate_m_s: rate,
            undeformed_thickness_m: l0,
            force_n: force,
        },
    ))
}

/// Read `seat_contact.csv`. A missing column stops everything (the file is not an ingest output);
/// a bad cell rejects only its trial, with the file, line and column in the reason.
pub fn read_seat_contact(path: &Path) -> Result<SeatContact> {
    parse_seat_contact(&super::text::read_text(path)?, path)
}

/// Parse `seat_contact.csv` text read from `path` (named in errors).
pub fn parse_seat_contact(text: &str, path: &Path) -> Result<SeatContact> {
    let csv = CsvInput::parse(text, path, &COLUMNS[..8])?;
    let mut out = SeatContact::default();
    let mut row = 0;
    while row < csv.len() {
        let (p, t) = (csv.text(row, 0).to_string(), csv.text(row, 1).to_string());
        let end = (row..csv.len())
            .find(|&r| csv.text(r, 0) != p || csv.text(r, 1) != t)
            .unwrap_or(csv.len());
        let rows: Result<Vec<(f64, f64, Frame)>> = (row..end).map(|r| frame(&csv, r)).collect();
        match rows {
            Ok(rows) => out.trials.push(ContactTrial {
                participant: p,
                trial: t,
                t_s: rows.iter().map(|r| r.0).collect(),
                t_rel_contact_loss_s: rows.iter().map(|r| r.1).collect(),
                frames: rows.into_iter().map(|r| r.2).collect(),
            }),
            Err(e) => out.rejected.push(RejectedTrial {
                participant: p,
                trial: t,
                reason: e.to_string(),
            }),
        }
        row = end;
    }
    Ok(out)
}
