//! End-to-end: `sts-lab report` on the ingested and fitted committed sample and a short
//! muscle-driven prediction: every link of reports/index.html resolves, every PNG has content, the
//! cohort figures and tables say the cohort is synthetic, the tables carry Table 4.1 and Table 4.2
//! beside the results, the index is byte-identical between runs with SOURCE_DATE_EPOCH, skipped
//! figures are listed, the report works in headless Chromium offline, and a missing analysis
//! folder is a report of nothing, not a crash.

mod common;
use common::{fit, fresh_dir, ingested, predict_with, sts, sts_env, STUDY};
use std::path::Path;

/// `sts-lab report` of `analysis` into `out` on 2025-12-13 (SOURCE_DATE_EPOCH).
fn report(analysis: &Path, out: &Path) -> std::process::Output {
    sts_env(
        &[
            "report",
            "--analysis",
            analysis.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[("SOURCE_DATE_EPOCH", "1765584000")],
    )
}

/// `results.md` holds the thesis' tables beside the run's, in the form of docs/results.md (which
/// `sts-lab report` wrote for the default experiment): the same headings and table headers.
fn results_md_has_the_form_of_docs(md: &str) {
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap();
    let form = |text: &str| -> Vec<String> {
        let lines: Vec<&str> = text.lines().collect();
        (0..lines.len())
            .filter(|&k| lines[k].starts_with('#') || lines.get(k + 1).is_some_and(|n| n.starts_with("| ---")))
            .map(|k| lines[k].to_string())
            .collect()
    };
    assert_eq!(
        form(md),
        form(&docs),
        "regenerate docs/results.md with `sts-lab all` (reports/results.md)"
    );
    for table in [
        "Table 4.1",
        "Table 4.2",
        "| Mooney-Rivlin | mu1 (N) |",
        "| short/chair_46cm |",
    ] {
        assert!(md.contains(table), "{table} not in results.md:\n{md}");
    }
}

/// The report in headless Chromium, offline (`scripts/chromium-check.sh`, as root: it installs
/// Debian's chromium if missing): every one of the `figures` images loads, every link resolves
/// (the contents' anchors included), nothing refers to another host, and the console stays empty.
/// The first screen's screenshot is left in the tests' scratch folder.
fn opens_in_chromium(reports: &Path, figures: usize) {
    if !common::real_component("chromium") {
        return;
    }
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_in_chromium");
    let (found, console) = chromium_check(reports, &out);
    for empty in ["\"loaded\":true", "\"broken\":[]", "\"dead\":[]", "\"external\":[]"] {
        assert!(found.contains(empty), "{empty} not in {found}");
    }
    assert!(
        found.contains(&format!("\"images\":{figures},")),
        "{figures} images expected: {found}"
    );
    assert!(console.is_empty(), "console messages: {console}");
    let shot = std::fs::read(out.join("first_screen.png")).unwrap();
    assert!(sts_lab::plot::png_has_content(&shot), "blank screenshot");
    // the check sees what is wrong: the index alone (no images) with a planted console error
    let bare = out.with_file_name("report_bare");
    std::fs::create_dir_all(&bare).unwrap();
    let html = std::fs::read_to_string(reports.join("index.html")).unwrap();
    let planted = html.replace("</body>", "<script>console.error(\"planted\")</script></body>");
    std::fs::write(bare.join("index.html"), planted).unwrap();
    let (found, console) = chromium_check(&bare, &bare.with_file_name("report_bare_check"));
    assert!(
        !found.contains("\"broken\":[]") && !found.contains("\"dead\":[]"),
        "{found}"
    );
    assert!(console.contains("planted"), "{console}");
}

/// `report --single-file`'s report.html embeds the `figures` PNGs and refers to no other file.
fn one_file_holds_every_figure(analysis: &Path, out: &Path, figures: usize) {
    let o = sts(&[
        "report",
        "--analysis",
        analysis.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--single-file",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let one = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(one.matches("<img src=\"data:image/png;base64,iVBOR").count(), figures);
    let refs: Vec<&str> = one.split(" href=\"").skip(1).filter(|r| !r.starts_with('#')).collect();
    assert!(refs.is_empty(), "report.html refers to other files: {refs:?}");
}

/// Every print version of a figure: its PNG 1004 px wide for 85 mm, 2067 px for 175 mm (300 dpi)
/// and marked 300 dpi (pHYs: 11811 px/m), its SVG sized in mm with no text under 8 pt at that
/// width.
fn print_versions_are_journal_sized(reports: &Path, links: &[&str]) {
    let number = |s: &str, key: &str| -> f64 {
        let at = s.find(key).unwrap_or_else(|| panic!("{key} missing")) + key.len();
        let end = at + s[at..].find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap();
        s[at..end].parse().unwrap()
    };
    let print: Vec<&&str> = links.iter().filter(|l| l.starts_with("print/")).collect();
    assert!(!print.is_empty());
    for l in print {
        let bytes = std::fs::read(reports.join(l)).unwrap();
        let wide = if l.contains("_85mm.") {
            (85.0, 1004)
        } else {
            (175.0, 2067)
        };
        if l.ends_with(".png") {
            assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), wide.1, "{l}");
            assert_eq!(&bytes[37..41], b"pHYs", "{l}");
            assert_eq!(u32::from_be_bytes(bytes[41..45].try_into().unwrap()), 11811, "{l}");
            continue;
        }
        let svg = String::from_utf8(bytes).unwrap();
        assert_eq!(number(&svg, "width=\""), wide.0, "{l}");
        let drawn_px = number(&svg, "viewBox=\"0 0 ");
        let smallest_px = svg
            .split("font-size=\"")
            .skip(1)
            .map(|s| number(s, ""))
            .fold(f64::INFINITY, f64::min);
        let pt = smallest_px * wide.0 / drawn_px / (25.4 / 72.0);
        assert!(pt >= 8.0, "{l}: smallest text {pt:.2} pt");
    }
}

/// `scripts/chromium-check.sh REPORT OUT`: what it found (result.json) and the console's messages.
fn chromium_check(report: &Path, out: &Path) -> (String, String) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/chromium-check.sh");
    let o = std::process::Command::new("bash")
        .arg(script)
        .arg(report)
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "chromium-check.sh (needs root): {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let read = |f: &str| std::fs::read_to_string(out.join(f)).unwrap();
    (read("result.json"), read("console.txt"))
}

#[test]
fn report_links_resolve_and_pngs_have_content() {
    let dir = fresh_dir("report", "links");
    std::fs::create_dir_all(&dir).unwrap();
    let analysis = dir.join("analysis");
    std::fs::create_dir_all(&analysis).unwrap();
    let ingest = ingested(&analysis);
    assert!(fit(&ingest, &analysis.join("buttocks")).status.success());
    let muscles = STUDY.replace("w_t_n2 = 1300.0", "w_t_n2 = 1300.0\nmuscles = true");
    let (predict, _) = predict_with(&dir, &muscles, 4, &["--quiet"], &[]);
    std::fs::rename(&predict, analysis.join("predict")).unwrap();
    let reports = dir.join("reports");
    let o = report(&analysis, &reports);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(reports.join("index.html")).unwrap();
    results_md_has_the_form_of_docs(&std::fs::read_to_string(reports.join("results.md")).unwrap());
    let links: Vec<&str> = html
        .split(['"'])
        .filter(|s| s.ends_with(".png") || s.ends_with(".svg"))
        .collect();
    let figures = html.matches("<figure>").count();
    assert_eq!(
        links.len(),
        7 * figures,
        "every figure: an img, two links and four to its print versions"
    );
    print_versions_are_journal_sized(&reports, &links);
    for l in &links {
        assert!(reports.join(l).exists(), "{l}");
        if l.ends_with(".png") {
            assert!(
                sts_lab::plot::png_has_content(&std::fs::read(reports.join(l)).unwrap()),
                "{l} is blank"
            );
        }
    }
    // the thesis figures, each named in its caption
    for fig in [
        "2.4", "3.3", "4.4", "4.6", "4.7", "4.10", "4.11", "4.12", "5.4", "5.7", "5.10", "5.11", "5.12", "5.13", "B.1",
        "B.2",
    ] {
        assert!(html.contains(&format!("thesis Figure {fig}")), "Figure {fig} missing");
    }
    // the sample is synthetic: every cohort figure says so
    for caption in html.split("<figcaption>").skip(1) {
        let caption = caption.split("</figcaption>").next().unwrap();
        let cohort = ["4.4", "4.6", "4.7", "4.10", "4.11", "4.12"]
            .iter()
            .any(|f| caption.contains(&format!("Figure {f})")));
        assert!(!cohort || caption.contains("SYNTHETIC"), "{caption}");
    }
    // tables: Table 4.1 (Mooney-Rivlin μ1 213 N) and Table 4.2 (thesis event2 1.51 ± 0.62 s [0.62,
    // 3.50]) beside the results, the statistics, the assumed values with reasons, provenance
    for text in [
        "<td>mu1 (N)</td>",
        "<th>95 % interval (bootstrap over participants)</th>",
        "<td>213.0</td>",
        "<td>1.51 ± 0.62 [0.62, 3.50]</td>",
        "Seat-off (event2, eq 2.3, the maximum of F_X): <code>applied</code> (lab.toml <code>[events] seat_off_fx = \"auto\"</code>)",
        "<h2 id=\"departures\">Departures from the thesis</h2>",
        "<li><a href=\"#validation\">Validation</a></li>",
        "<a href=\"results.md\">results.md</a>",
        "<li><a href=\"#figures-1\">Chapter 2</a></li>",
        "<td>thickness_factor</td>",
        "Kruskal-Wallis",
        "<td>tukey_kramer</td>",
        "<td>coefficient = 0.25</td><td>assumed: the thesis names canvas on steel without the number</td>",
        "on 2025-12-13",
        "seat_contact.csv",
        "(SYNTHETIC cohort)",
        "<h3>Trials rejected by the plausibility gates</h3>\n<p>No gate rejected any of the 4 trials.</p>",
        "<li><strong>unreliable intervals: the bootstrap resamples 2 participants, fewer than 5",
        "trials of 2 participants (",
    ] {
        assert!(html.contains(text), "index.html lacks {text}");
    }
    // deterministic: a second run gives the same index and figures
    let again = dir.join("reports_again");
    assert!(report(&analysis, &again).status.success());
    for l in links.iter().chain(&["index.html"]) {
        assert_eq!(
            std::fs::read(reports.join(l)).unwrap(),
            std::fs::read(again.join(l)).unwrap(),
            "{l} differs"
        );
    }
    opens_in_chromium(&reports, figures);
    one_file_holds_every_figure(&analysis, &dir.join("reports_single"), figures);
    // the short case: the angles figure needs found events; whatever is skipped is listed with why
    let stdout = String::from_utf8_lossy(&o.stdout);
    for line in stdout.lines().filter(|l| l.contains("skipped")) {
        assert!(line.contains("expected"), "{line}");
    }
    // nothing to report: exit 1 saying which stage to run, and no report folder
    let empty = dir.join("empty_reports");
    let o = sts(&[
        "report",
        "--analysis",
        dir.join("none").to_str().unwrap(),
        "--out",
        empty.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to draw"));
    assert!(!empty.exists());
}
