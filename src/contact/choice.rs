//! The choice of buttocks model (section 4.2.3 made a rule): (1) drop every model whose
//! errors are significantly worse than the lowest-mean-error model's (Tukey-Kramer on ranks) or whose
//! mean error exceeds a ratio of the lowest; (2) drop every model whose spring force is not monotone
//! over the measured stretch range (the thesis' "yielding"); (3) of the rest take the one with the
//! fewest parameters, ties broken by the lower mean error. A nested model always fits at least as
//! well, so parsimony, not raw error, decides.

use super::fit::Model;
use super::Spring;
use crate::stats::Pairwise;

/// Settings of the rule (`[fit_buttocks]` of the experiment).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChoiceSettings {
    /// Significance level of the multiple comparisons (section 4.2.3: MATLAB's default 0.05).
    pub significance: f64,
    /// Step 1 drops a model whose mean error exceeds this multiple of the lowest (dimensionless).
    pub error_ratio_max: f64,
    /// Stretches on which step 2 checks that the spring force is monotone.
    pub monotone_grid_points: usize,
}

/// A fitted candidate as the rule sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub model: Model,
    /// Mean over participants of the per-participant error (SSE per frame, N²).
    pub mean_error_n2: f64,
    /// Whether its spring force rises strictly with λ over the measured stretch range.
    pub monotone: bool,
}

/// The outcome: the model and, per candidate, why it was kept or dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    pub model: Model,
    /// One sentence per step of the rule.
    pub why: Vec<String>,
    /// Dropped candidates with the step and reason.
    pub dropped: Vec<(Model, String)>,
}

/// Whether `spring` force rises strictly with the stretch on `points` evenly spaced stretches over
/// [`lo`, 1] (dimensionless) for tissue of thickness `l0_m` (m).
///
/// ```
/// use sts_lab::contact::{choice::monotone_over, Spring};
/// assert!(monotone_over(&Spring::MooneyRivlin { mu1_n: 213.0, mu2_n: 34.0 }, 0.3, 0.08, 1001));
/// // μ2 large beside μ1: dF/dλ = μ1 (1 + 2λ⁻³) − 3 μ2 λ⁻⁴ < 0 below λ ≈ 0.37 ("yielding")
/// assert!(!monotone_over(&Spring::MooneyRivlin { mu1_n: 213.0, mu2_n: 101.0 }, 0.3, 0.08, 1001));
/// ```
pub fn monotone_over(spring: &Spring, lo: f64, l0_m: f64, points: usize) -> bool {
    let n = points.max(2);
    let f: Vec<f64> = (0..n)
        .map(|i| spring.force_n(lo + (1.0 - lo) * i as f64 / (n - 1) as f64, l0_m))
        .collect();
    f.windows(2).all(|w| w[1] > w[0])
}

/// Apply the rule to `candidates` given the Tukey-Kramer comparisons `tukey` (group indices are
/// positions in `candidates`) and the error ratio limit (dimensionless). `None` without candidates.
pub fn choose(candidates: &[Candidate], tukey: &[Pairwise], error_ratio_max: f64) -> Option<Choice> {
    let best =
        (0..candidates.len()).min_by(|&i, &j| candidates[i].mean_error_n2.total_cmp(&candidates[j].mean_error_n2))?;
    let lowest = candidates[best].mean_error_n2;
    let mut dropped = Vec::new();
    let mut why = vec![format!(
        "lowest mean error: {} ({lowest:.1} N² per frame)",
        candidates[best].model.label()
    )];
    // step 1
    let mut kept: Vec<usize> = Vec::new();
    for (i, c) in candidates.iter().enumerate() {
        let pair = tukey.iter().find(|p| (p.a, p.b) == (i.min(best), i.max(best)));
        let significantly_worse = i != best && c.mean_error_n2 > lowest && pair.is_some_and(Pairwise::significant);
        let ratio = c.mean_error_n2 / lowest;
        if significantly_worse {
            let p = pair.map_or(f64::NAN, |p| p.p);
            dropped.push((
                c.model,
                format!(
                    "step 1: errors significantly worse than {} (Tukey-Kramer p = {p:.4})",
                    candidates[best].model.label()
                ),
            ));
        } else if ratio > error_ratio_max {
            dropped.push((
                c.model,
                format!("step 1: mean error {ratio:.2} x the lowest (limit {error_ratio_max})"),
            ));
        } else {
            kept.push(i);
        }
    }
    why.push(format!("step 1 (errors) keeps {}", names(candidates, &kept)));
    // step 2
    let monotone: Vec<usize> = kept.iter().copied().filter(|&i| candidates[i].monotone).collect();
    for &i in kept.iter().filter(|i| !monotone.contains(i)) {
        dropped.push((
            candidates[i].model,
            "step 2: spring force not monotone over the measured stretch range".into(),
        ));
    }
    let pool = if monotone.is_empty() {
        why.push("step 2 (monotone spring) would drop every candidate left; it is not applied".into());
        kept
    } else {
        why.push(format!(
            "step 2 (monotone spring) keeps {}",
            names(candidates, &monotone)
        ));
        monotone
    };
    // step 3
    let chosen = pool.iter().copied().min_by(|&i, &j| {
        let key = |k: usize| (candidates[k].model.parameter_count(), candidates[k].mean_error_n2);
        let (a, b) = (key(i), key(j));
        a.0.cmp(&b.0).then(a.1.total_cmp(&b.1))
    })?;
    why.push(format!(
        "step 3 (fewest parameters, then lower error) chooses {} ({} parameters)",
        candidates[chosen].model.label(),
        candidates[chosen].model.parameter_count()
    ));
    for &i in pool.iter().filter(|&&i| i != chosen) {
        dropped.push((
            candidates[i].model,
            "step 3: more parameters or higher error than the chosen model".into(),
        ));
    }
    Some(Choice {
        model: candidates[chosen].model,
        why,
        dropped,
    })
}

fn names(candidates: &[Candidate], idx: &[usize]) -> String {
    idx.iter()
        .map(|&i| candidates[i].model.label())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(model: Model, e: f64, monotone: bool) -> Candidate {
        Candidate {
            model,
            mean_error_n2: e,
            monotone,
        }
    }

    fn pair(a: usize, b: usize, significant: bool) -> Pairwise {
        Pairwise {
            a,
            b,
            mean_rank_diff: 1.0,
            lower: if significant { 0.5 } else { -0.5 },
            upper: 1.5,
            p: if significant { 0.01 } else { 0.5 },
        }
    }

    /// The thesis' situation: Ogden lowest, linear and neo-Hookean significantly worse, Mooney-Rivlin
    /// not, Ogden yielding -> Mooney-Rivlin.
    #[test]
    fn thesis_reasoning() {
        let c = [
            cand(Model::Linear, 900.0, true),
            cand(Model::NeoHookean, 1000.0, true),
            cand(Model::MooneyRivlin, 500.0, true),
            cand(Model::Ogden, 450.0, false),
        ];
        let tk = [
            pair(0, 1, false),
            pair(0, 2, false),
            pair(0, 3, true),
            pair(1, 2, false),
            pair(1, 3, true),
            pair(2, 3, false),
        ];
        let ch = choose(&c, &tk, 1.5).unwrap();
        assert_eq!(ch.model, Model::MooneyRivlin);
        assert_eq!(ch.dropped.len(), 3);
    }

    /// Nothing significant and every error close: parsimony picks a two-parameter model, the lower error.
    #[test]
    fn parsimony_when_errors_are_alike() {
        let c = [
            cand(Model::Linear, 510.0, true),
            cand(Model::NeoHookean, 505.0, true),
            cand(Model::MooneyRivlin, 500.0, true),
            cand(Model::Ogden, 499.0, true),
        ];
        let tk: Vec<Pairwise> = (0..4)
            .flat_map(|a| (a + 1..4).map(move |b| pair(a, b, false)))
            .collect();
        assert_eq!(choose(&c, &tk, 1.5).unwrap().model, Model::NeoHookean);
    }

    /// Not significant, but twice the lowest error: dropped by the ratio.
    #[test]
    fn error_ratio_drops() {
        let c = [
            cand(Model::Linear, 1000.0, true),
            cand(Model::MooneyRivlin, 400.0, true),
        ];
        let ch = choose(&c, &[pair(0, 1, false)], 1.5).unwrap();
        assert_eq!(ch.model, Model::MooneyRivlin);
        assert!(ch.dropped[0].1.contains("2.50 x"));
    }
}
