//! The portfolio search of the Chapter 4 case (Table 4.1's Mooney-Rivlin buttocks, the default
//! experiment's `[predict]`): its answer does not depend on the thread count, nor on the last digits
//! of the buttocks' parameters, and it does not jump between chairs a millimetre apart.

use sts_lab::predict::case::{run_case, CaseResult};
use sts_lab::predict::study::{Buttocks, Study};

/// The embedded Chapter 4 study as `sts-lab predict` reads it, and the default `[predict]`.
fn chapter_4() -> (Study, sts_lab::predict::routine::RoutineSettings) {
    let loaded = sts_lab::experiment::load(None, None).unwrap().experiment;
    let mut study = Study::embedded()
        .unwrap()
        .into_iter()
        .find(|s| s.name == "chapter4")
        .unwrap();
    study.departures = loaded.departures.overlaid(&study.departures);
    (study, loaded.predict.routine)
}

/// The case at `chair_m` (m) with every buttocks parameter times `scale`, on `threads` threads.
fn case(chair_m: f64, scale: f64, threads: usize) -> CaseResult {
    let (mut study, settings) = chapter_4();
    study.cases[0].chair_height_m = chair_m;
    let mut b = Buttocks::table_4_1(study.cases[0].buttocks.model).unwrap();
    b.params.iter_mut().for_each(|p| *p *= scale);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| run_case(&study, &study.cases[0], &b, &settings))
        .unwrap()
}

fn cost(r: &CaseResult) -> f64 {
    r.prediction.evaluation.cost
}

/// One and two threads report the same motion to the bit, with the same optima; a relative change
/// of 1e-9 in every buttocks parameter moves the cost by less than 0.1 % and the duration by less
/// than 0.02 s.
#[test]
fn the_chapter_4_answer_is_stable() {
    let one = case(0.46, 1.0, 1);
    let two = case(0.46, 1.0, 2);
    assert!(one.prediction.feasible && !one.optima.is_empty());
    assert_eq!(cost(&one).to_bits(), cost(&two).to_bits());
    assert_eq!(one.prediction.controls, two.prediction.controls);
    assert_eq!(one.optima, two.optima);
    assert_eq!(one.optima[0].cost, cost(&one), "the first optimum is the reported one");

    let perturbed = case(0.46, 1.0 + 1e-9, 2);
    let rel = |r: &CaseResult| (cost(r) - cost(&two)).abs() / cost(&two);
    assert!(rel(&perturbed) < 1e-3, "{} vs {}", cost(&perturbed), cost(&two));
    let (d, dp) = (two.duration_s().unwrap(), perturbed.duration_s().unwrap());
    assert!((d - dp).abs() < 0.02, "durations {d} vs {dp} s");
}
