//! End-to-end: `sts-lab report` on the outputs of a short muscle-driven prediction: every link of
//! reports/index.html resolves, every PNG has content, skipped figures are listed, and a missing
//! analysis folder is a report of nothing, not a crash.

mod common;
use common::{fresh_dir, predict_with, sts, STUDY};

#[test]
fn report_links_resolve_and_pngs_have_content() {
    let dir = fresh_dir("report", "links");
    std::fs::create_dir_all(&dir).unwrap();
    let muscles = STUDY.replace("w_t_n2 = 1300.0", "w_t_n2 = 1300.0\nmuscles = true");
    let (predict, _) = predict_with(&dir, &muscles, 4, &["--quiet"], &[]);
    // report reads <analysis>/predict: give it the folder predict wrote
    let analysis = dir.join("analysis");
    std::fs::create_dir_all(&analysis).unwrap();
    std::fs::rename(&predict, analysis.join("predict")).unwrap();
    let reports = dir.join("reports");
    let o = sts(&[
        "report",
        "--analysis",
        analysis.to_str().unwrap(),
        "--out",
        reports.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    // no ingest outputs: the joint-angle figure is skipped with its reason
    assert!(stdout.contains("skipped angles_short_chair_46cm"), "{stdout}");
    let html = std::fs::read_to_string(reports.join("index.html")).unwrap();
    let links: Vec<&str> = html
        .split(['"'])
        .filter(|s| s.ends_with(".png") || s.ends_with(".svg"))
        .collect();
    // every figure: an img and two links; at least normative timing, paths, torques, forces, three
    // moment arms and the pulley (the event-timing figure needs found events)
    let figures = html.matches("<figure>").count();
    assert!(
        figures >= 8 && links.len() == 3 * figures,
        "{figures} figures, {} links",
        links.len()
    );
    for l in &links {
        assert!(reports.join(l).exists(), "{l}");
        if l.ends_with(".png") {
            assert!(
                sts_lab::plot::png_has_content(&std::fs::read(reports.join(l)).unwrap()),
                "{l} is blank"
            );
        }
    }
    assert!(html.contains("thesis Figure 5.7") && html.contains("thesis Figure 5.12"));
    assert!(html.contains("Skipped"));
    // nothing to report: still exit 0 with an index that says so
    let empty = dir.join("empty_reports");
    let o = sts(&[
        "report",
        "--analysis",
        dir.join("none").to_str().unwrap(),
        "--out",
        empty.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0));
    assert!(std::fs::read_to_string(empty.join("index.html"))
        .unwrap()
        .contains("no case under"));
}
