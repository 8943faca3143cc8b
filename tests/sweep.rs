//! `sts-lab sweep`: a case equals the plain prediction of the same inputs; a rerun reuses finished
//! cases; shards merged in any order give the unsharded table byte for byte; bad axes are named; a
//! low chair where the least squares stall is risen from.

mod common;
use common::{copy_tree, fresh_dir, ok, sts, sweep};

const STUDY: &str = "name = \"one\"\ntitle = \"t\"\nw_t_n2 = 1300.0\nthesis_duration_s = 1.55\n[buttocks]\nsource = \"table_4_1\"\nmodel = \"linear\"\n[[case]]\nname = \"chair\"\nchair_height_m = 0.46\n";

const SWEEP: &str =
    "name = \"chairs\"\nbase_study = \"study.toml\"\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.46, 0.50]\n";

#[test]
fn a_sweep_is_its_predictions_resumable_and_shardable() {
    let dir = fresh_dir("sweep", "chairs");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("study.toml"), STUDY).unwrap();
    let file = dir.join("chairs.toml");
    std::fs::write(&file, SWEEP).unwrap();

    let a = dir.join("analysis/sweeps/chairs");
    let listed = ok(&sweep(&file, &a, &["--dry-run"]));
    assert!(
        listed.contains("2 cases") && listed.contains("chair_height_m-0p5\n"),
        "{listed}"
    );
    assert!(!a.exists(), "a dry run writes nothing");

    ok(&sweep(&file, &a, &[]));
    let study = dir.join("study.toml");
    let p = dir.join("p");
    ok(&sts(&[
        "predict",
        "--study",
        study.to_str().unwrap(),
        "--out",
        p.to_str().unwrap(),
        "--table-4-1",
        "--quiet",
    ]));
    for f in ["paths.csv", "torques.csv", "reactions.csv"] {
        let plain = std::fs::read(p.join("one/chair").join(f)).unwrap();
        let swept = std::fs::read(a.join("cases/chair_height_m-0p46").join(f)).unwrap();
        assert!(plain == swept, "{f}: the sweep's 46 cm case differs from predict's");
    }
    let results = std::fs::read_to_string(a.join("results.csv")).unwrap();
    let rows: Vec<&str> = results.lines().collect();
    assert_eq!(rows.len(), 3, "{results}");
    assert!(
        rows[0].starts_with("chair_height_m,case,rose,why_not,cost_torque_n2m2s"),
        "{}",
        rows[0]
    );
    assert!(rows[1].starts_with("0.460000,chair_height_m-0p46,") && rows[2].starts_with("0.500000,"));
    assert!(a.join("results.parquet").exists());
    for column in ["capacity_ratio_knee", "solver_status", "evaluations"] {
        assert!(rows[0].split(',').any(|c| c == column), "{column} in {}", rows[0]);
    }
    assert!(rows[0].ends_with(",solver_status,evaluations"), "{}", rows[0]);
    // the machine's timings are a table of their own, joined on the case
    let timings = std::fs::read_to_string(a.join("timings.csv")).unwrap();
    let t: Vec<&str> = timings.lines().collect();
    assert_eq!(t[0], "case,wall_time_s,solve_time_s", "{timings}");
    assert!(
        t[1].starts_with("chair_height_m-0p46,") && t[2].starts_with("chair_height_m-0p5,"),
        "{timings}"
    );
    let wall_s: f64 = t[1].split(',').nth(1).unwrap().parse().unwrap();
    assert!(wall_s > 0.0, "{timings}");

    let reports = dir.join("reports");
    let analysis = dir.join("analysis");
    ok(&sts(&[
        "report",
        "--analysis",
        analysis.to_str().unwrap(),
        "--out",
        reports.to_str().unwrap(),
    ]));
    for stem in ["sweep_chairs_feasibility", "sweep_chairs_duration_s_vs_chair_height_m"] {
        assert!(reports.join(format!("{stem}.png")).exists(), "{stem}");
    }
    let index = std::fs::read_to_string(reports.join("index.html")).unwrap();
    assert!(index.contains("<h3>Sweep chairs</h3>") && index.contains("lowest chair risen from"));

    let again = ok(&sweep(&file, &a, &[]));
    assert!(again.contains("2 of 2 cases handled (2 reused) in "), "{again}");
    assert_eq!(std::fs::read_to_string(a.join("results.csv")).unwrap(), results);

    let b = dir.join("b");
    ok(&sweep(&file, &b, &["--shard", "2/2"]));
    assert!(!b.join("results.csv").exists(), "a shard writes no table");
    let o = sweep(&file, &b, &["--merge"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 2 cases have no results yet"));
    ok(&sweep(&file, &b, &["--shard", "1/2"]));
    ok(&sweep(&file, &b, &["--merge"]));
    let merged = std::fs::read_to_string(b.join("results.csv")).unwrap();
    assert_eq!(merged, results, "sharded and unsharded differ");
    assert!(
        std::fs::read(b.join("results.parquet")).unwrap() == std::fs::read(a.join("results.parquet")).unwrap(),
        "sharded and unsharded Parquet differ"
    );

    // the table is a function of the cases' folders alone, timings included
    let c = dir.join("c");
    copy_tree(&a.join("cases"), &c.join("cases"));
    std::fs::copy(a.join(sts_lab::io::MARKER), c.join(sts_lab::io::MARKER)).unwrap();
    ok(&sweep(&file, &c, &["--merge"]));
    assert_eq!(std::fs::read_to_string(c.join("results.csv")).unwrap(), results);
    assert_eq!(
        std::fs::read(c.join("results.parquet")).unwrap(),
        std::fs::read(a.join("results.parquet")).unwrap()
    );
    assert_eq!(
        std::fs::read_to_string(c.join("timings.csv")).unwrap(),
        timings,
        "the timings are the cases' own"
    );

    // a case folder changed after it ran is not reused: --merge counts it missing, a run redoes it
    let paths = c.join("cases/chair_height_m-0p46/paths.csv");
    let text = std::fs::read_to_string(&paths).unwrap();
    std::fs::write(&paths, text.replacen("0.", "1.", 1)).unwrap();
    let o = sweep(&file, &c, &["--merge"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(1) && err.contains("1 of 2 cases have no results yet"),
        "{err}"
    );
    let again = ok(&sweep(&file, &c, &[]));
    assert!(
        again.contains("chair_height_m-0p46: ran again (its folder had changed since it ran)")
            && again.contains("chair_height_m-0p5: reused"),
        "{again}"
    );
    assert_eq!(std::fs::read_to_string(c.join("results.csv")).unwrap(), results);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_axes_are_named() {
    let dir = fresh_dir("sweep", "bad");
    std::fs::create_dir_all(&dir).unwrap();
    for (axis, expected) in [
        (
            "parameter = \"chair_colour\"\nvalues = [1.0]",
            "axis chair_colour: unknown parameter",
        ),
        (
            "parameter = \"chair_height_m\"\nvalues = [4.6]",
            "chair_height_m = 4.6000 outside the plausible range",
        ),
        (
            "parameter = \"departures.solver\"\nvalues = [\"newton\"]",
            "'newton': expected one of feasible_sqp, weighted_sum",
        ),
        (
            "parameter = \"departures.thickness_factor\"\nvalues = [\"eq_4_2\"]",
            "'thickness_factor' is no departure a prediction sets",
        ),
        (
            "parameter = \"chair_height_m\"\nrange = [0.4, 0.5, -0.01]",
            "expected a step that goes from first to last",
        ),
    ] {
        let file = dir.join("bad.toml");
        std::fs::write(
            &file,
            format!("name = \"bad\"\nbase_study = \"chapter4\"\n[[axis]]\n{axis}\n"),
        )
        .unwrap();
        let o = sweep(&file, &dir.join("out"), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{axis}: {err}");
        assert!(err.contains("bad.toml") && err.contains(expected), "{axis}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Where the feasibility stage's least squares stall with errors left (the reference female on low
/// chairs, Chapter 4, Table 4.1's buttocks: which of these chairs stall depends on the rounding of
/// the path), the constrained stage behind them runs, and on at least one of them it finds the
/// motion with zero cost_error that the prediction goes on from.
#[test]
fn the_constrained_fallback_rescues_a_stalled_feasibility_stage() {
    let dir = fresh_dir("sweep", "low_chair");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("low.toml");
    let plan = "name = \"low\"\nbase_study = \"chapter4\"\nbase_case = \"chair_46cm\"\n[[axis]]\nparameter = \"subject\"\nvalues = [\"reference_female\"]\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.40, 0.42, 0.44]\n";
    std::fs::write(&file, plan).unwrap();
    let a = dir.join("analysis/sweeps/low");
    // the thesis cubic alone: the history recorded is the reported start's
    let only_cubic = [("shares", "shares = []"), ("rise_spans_s", "rise_spans_s = []")];
    let exp = common::experiment_copy(&dir, &only_cubic);
    ok(&sweep(&file, &a, &["--experiment", exp.to_str().unwrap()]));
    let results = std::fs::read_to_string(a.join("results.csv")).unwrap();
    let rescued = std::fs::read_dir(a.join("cases")).unwrap().filter(|case| {
        let case = case.as_ref().unwrap().path();
        let name = case.file_name().unwrap().to_string_lossy().into_owned();
        let rose = results.lines().any(|row| row.contains(&format!(",{name},true,,")));
        let summary = std::fs::read_to_string(case.join("summary.toml")).unwrap();
        let summary: toml::Table = summary.parse().unwrap();
        let history = summary["history"].as_array().unwrap();
        let is = |r: &toml::Value, stage: &str| r["stage"].as_str() == Some(stage);
        // a case that rose, through a fallback whose motion has zero cost_error, with the full stage
        // running after it
        rose && summary["feasible"].as_bool() == Some(true)
            && history.iter().enumerate().any(|(k, r)| {
                is(r, "feasibility_constrained")
                    && r["cost_error"].as_float() == Some(0.0)
                    && history[k + 1..].iter().any(|later| is(later, "full"))
            })
    });
    assert!(rescued.count() >= 1, "{results}");
}

/// Continuation on the reference female's 42, 44 and 46 cm chairs (Chapter 4, Table 4.1's
/// buttocks): against the same sweep without continuation, no case costs more, at least one costs
/// less, and that one's summary names the neighbour whose optimum it started from; the passes are
/// recorded, and a rerun reuses every case and makes no pass.
#[test]
fn continuation_starts_cases_from_their_neighbours() {
    let dir = fresh_dir("sweep", "continuation");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("three.toml");
    let plan = "name = \"three\"\nbase_study = \"chapter4\"\nbase_case = \"chair_46cm\"\n[[axis]]\nparameter = \"subject\"\nvalues = [\"reference_female\"]\n[[axis]]\nparameter = \"chair_height_m\"\nvalues = [0.42, 0.44, 0.46]\n";
    std::fs::write(&file, plan).unwrap();
    let without = dir.join("without");
    let exp = common::experiment_copy(&dir, &[("continuation_passes", "continuation_passes = 0")]);
    ok(&sweep(&file, &without, &["--experiment", exp.to_str().unwrap()]));
    let with = dir.join("with");
    let printed = ok(&sweep(&file, &with, &[]));
    assert!(printed.contains("continuation pass 1: "), "{printed}");
    let costs = |a: &std::path::Path| -> Vec<(String, f64)> {
        let text = std::fs::read_to_string(a.join("results.csv")).unwrap();
        let rows: Vec<Vec<String>> = text.lines().map(|l| l.split(',').map(String::from).collect()).collect();
        let at = |name: &str| rows[0].iter().position(|c| c == name).unwrap();
        let (case, cost) = (at("case"), at("cost_n2m2s"));
        rows[1..]
            .iter()
            .map(|r| (r[case].clone(), r[cost].parse().unwrap()))
            .collect()
    };
    let (plain, continued) = (costs(&without), costs(&with));
    assert!(
        plain.iter().zip(&continued).all(|(p, c)| c.1 <= p.1),
        "{plain:?} {continued:?}"
    );
    let (name, _) = plain
        .iter()
        .zip(&continued)
        .find(|(p, c)| c.1 < p.1)
        .map(|(_, c)| c)
        .unwrap();
    let summary: toml::Table = std::fs::read_to_string(with.join("cases").join(name).join("summary.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let best = summary["optimum"][0]["start"].as_str().unwrap();
    assert!(
        best.starts_with("optimum of subject-reference_female_chair_height_m-0p4"),
        "{name}: {best}"
    );
    let record: toml::Table = std::fs::read_to_string(with.join("continuation.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let passes = record["passes"].as_array().unwrap();
    assert!(
        passes
            .iter()
            .flat_map(|p| p.as_array().unwrap())
            .any(|n| n.as_str() == Some(name)),
        "{passes:?}"
    );
    let results = std::fs::read_to_string(with.join("results.csv")).unwrap();
    let again = ok(&sweep(&file, &with, &[]));
    assert!(
        again.contains("3 of 3 cases handled (3 reused)") && !again.contains("continuation pass"),
        "{again}"
    );
    assert_eq!(std::fs::read_to_string(with.join("results.csv")).unwrap(), results);
}
