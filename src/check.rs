//! A plausibility check: the unit every stage reports its verdicts in (printed as `[PASS]` or
//! `[FAIL]` lines, written to `summary.toml` and `validation.toml`).

/// One plausibility check (section 3.4): a statement of the thesis, whether a result meets it, and
/// the numbers behind the verdict.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Check {
    pub name: String,
    pub pass: bool,
    pub detail: String,
}

impl Check {
    /// The check as a line of the terminal summary.
    pub fn line(&self) -> String {
        format!(
            "      [{}] {}: {}\n",
            if self.pass { "PASS" } else { "FAIL" },
            self.name,
            self.detail
        )
    }
}

/// The one-line count of `checks` that passed and failed, naming the failed ones' count per name.
///
/// ```
/// use sts_lab::check::Check;
/// let c = |name: &str, pass| Check { name: name.into(), pass, detail: String::new() };
/// let line = sts_lab::check::count_line(&[c("a", true), c("b", false), c("b", false)]);
/// assert_eq!(line, "checks: 1 passed, 2 failed (2 x b)");
/// ```
pub fn count_line(checks: &[Check]) -> String {
    let passed = checks.iter().filter(|c| c.pass).count();
    let mut failed: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    for c in checks.iter().filter(|c| !c.pass) {
        *failed.entry(c.name.as_str()).or_default() += 1;
    }
    let n: usize = failed.values().sum();
    let named: Vec<String> = failed.iter().map(|(name, k)| format!("{k} x {name}")).collect();
    match n {
        0 => format!("checks: {passed} passed, 0 failed"),
        _ => format!("checks: {passed} passed, {n} failed ({})", named.join("; ")),
    }
}
