//! `participants.csv`: one row per participant, Table A.1 columns, any column order.

use super::tables::CsvInput;
use crate::anatomy::Sex;
use crate::error::{Error, Location, Result};
use std::path::Path;

/// The columns of participants.csv (Table A.1).
pub const COLUMNS: [&str; 7] = [
    "participant",
    "sex",
    "age_years",
    "mass_kg",
    "hip_to_floor_m",
    "height_m",
    "training_status",
];

/// One participant (Table A.1).
#[derive(Debug, Clone, PartialEq)]
pub struct Participant {
    pub id: String,
    pub sex: Sex,
    pub age_years: f64,
    pub mass_kg: f64,
    /// Standing hip joint centre height, m.
    pub hip_to_floor_m: f64,
    pub height_m: f64,
    pub training_status: String,
}

/// Parse participants.csv text. Errors name file, line, column and what was expected.
pub fn parse_participants(text: &str, path: &Path) -> Result<Vec<Participant>> {
    let csv = CsvInput::parse(text, path, &COLUMNS)?;
    let mut out = Vec::with_capacity(csv.len());
    for row in 0..csv.len() {
        let cell = |k: usize| csv.text(row, k);
        let sex = cell(1)
            .parse::<Sex>()
            .map_err(|m| csv.error(row, 1, &format!("sex: {m}")))?;
        if !super::safe_name(cell(0)) {
            return Err(csv.error(
                row,
                0,
                &format!(
                    "participant '{}': expected an identifier of letters, digits, '_' and '-'",
                    cell(0)
                ),
            ));
        }
        if let Some(first) = out.iter().position(|p: &Participant| p.id == cell(0)) {
            return Err(csv.error(
                row,
                0,
                &format!(
                    "participant '{}' given twice (data rows {} and {})",
                    cell(0),
                    first + 1,
                    row + 1
                ),
            ));
        }
        let gated = |k: usize, quantity: &str| -> Result<f64> {
            let v = csv.number(row, k)?;
            crate::plausibility::gate(quantity)?
                .check(v)
                .map_err(|m| csv.error(row, k, &m.to_string()))?;
            Ok(v)
        };
        let height_m = gated(5, "participant_height_m")?;
        let hip_to_floor_m = csv.number(row, 4)?;
        if !(hip_to_floor_m > 0.0 && hip_to_floor_m < height_m) {
            return Err(csv.error(
                row,
                4,
                &format!("hip_to_floor_m = {hip_to_floor_m}: expected a hip height above 0 and below the stature {height_m} m"),
            ));
        }
        out.push(Participant {
            id: cell(0).to_string(),
            sex,
            age_years: gated(2, "participant_age_years")?,
            mass_kg: gated(3, "participant_mass_kg")?,
            hip_to_floor_m,
            height_m,
            training_status: cell(6).to_string(),
        });
    }
    if out.is_empty() {
        return Err(Error::input(
            Location::file(path),
            "expected at least one participant row",
        ));
    }
    Ok(out)
}

/// Read participants.csv.
pub fn read_participants(path: &Path) -> Result<Vec<Participant>> {
    let text = super::text::read_text(path)?;
    parse_participants(&text, path)
}

/// participants.csv text (Table A.1 column order).
pub fn participants_csv(ps: &[Participant]) -> String {
    let mut s = COLUMNS.join(",");
    s.push('\n');
    for p in ps {
        s.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            p.id,
            p.sex.key(),
            p.age_years,
            p.mass_kg,
            p.hip_to_floor_m,
            p.height_m,
            p.training_status
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_a1_parses_in_any_order() {
        let ps = parse_participants(include_str!("../../experiments/participants.csv"), Path::new("p.csv")).unwrap();
        assert_eq!(ps.len(), 15);
        assert_eq!(ps[12].id, "P13");
        assert_eq!(ps[12].height_m, 1.91);
        let text =
            "sex,participant,height_m,mass_kg,age_years,hip_to_floor_m,training_status\nfemale,X1,1.6,55,20,0.8,low\n";
        let ps = parse_participants(text, Path::new("p.csv")).unwrap();
        assert_eq!(ps[0].id, "X1");
        assert_eq!(ps[0].mass_kg, 55.0);
        let back = parse_participants(&participants_csv(&ps), Path::new("p.csv")).unwrap();
        assert_eq!(back, ps);
    }

    #[test]
    fn bad_cells_are_located() {
        let text = "participant,sex,age_years,mass_kg,hip_to_floor_m,height_m,training_status\nP1,female,20,heavy,0.8,1.6,low\n";
        let e = parse_participants(text, Path::new("p.csv")).unwrap_err().to_string();
        assert!(e.starts_with("p.csv:2:4") && e.contains("mass_kg"), "{e}");
        let e = parse_participants("participant,sex\n", Path::new("p.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("age_years"), "{e}");
    }
}
