//! AMTI calibration files (`calibration/<serial>.toml`, docs/data-contract.md).

use super::lab::toml_error;
use crate::error::{Error, Result};
use crate::signal::PlateCalibration;
use std::path::Path;

/// Read, parse and check a calibration file.
pub fn read_calibration(path: &Path) -> Result<PlateCalibration> {
    let text = super::text::read_text(path)?;
    parse_calibration(&text, path)
}

/// Parse and check calibration text (errors name `path` and the line).
pub fn parse_calibration(text: &str, path: &Path) -> Result<PlateCalibration> {
    let cal: PlateCalibration = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
    cal.validate(path)?;
    Ok(cal)
}

/// Calibration file text.
pub fn calibration_toml(cal: &PlateCalibration) -> Result<String> {
    toml::to_string(cal).map_err(|e| Error::Bug(format!("calibration serialisation: {e}")))
}
