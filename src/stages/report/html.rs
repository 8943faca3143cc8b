//! `reports/index.html`: self-contained (no network), every figure with its caption, and the tables.

use super::{Case, Figure};

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// `index.html`: self-contained (no network), every figure with its caption and both formats, each
/// study's validation.toml, and the notes on skipped figures.
pub(super) fn index_html(figures: &[Figure], skipped: &[String], cases: &[Case], synthetic: bool) -> String {
    let mut h = String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>sts-lab report</title>\n<style>body{font-family:sans-serif;max-width:960px;margin:auto} figure{margin:1em 0} img{max-width:100%} pre{background:#f4f4f4;padding:.5em;overflow:auto}</style></head><body>\n<h1>sts-lab report</h1>\n");
    h += &format!(
        "<p>sts-lab {} — regenerated from analysis/ by <code>sts-lab report</code>.</p>\n",
        env!("CARGO_PKG_VERSION")
    );
    if synthetic {
        h += "<p><strong>The cohort is SYNTHETIC</strong> (written by <code>sts-lab synth</code>): figures and tables derived from it are not measured data.</p>\n";
    }
    h += "<h2>Figures</h2>\n";
    for f in figures {
        h += &format!(
            "<figure><img src=\"{0}.png\" alt=\"{1}\"><figcaption>{1} (<a href=\"{0}.svg\">SVG</a>, <a href=\"{0}.png\">PNG</a>)</figcaption></figure>\n",
            f.stem,
            escape(&f.caption)
        );
    }
    if !skipped.is_empty() {
        h += "<h2>Skipped</h2>\n<ul>\n";
        for s in skipped {
            h += &format!("<li>{}</li>\n", escape(s));
        }
        h += "</ul>\n";
    }
    h += "<h2>Validation</h2>\n";
    let mut studies: Vec<(&str, &std::path::Path)> = Vec::new();
    for case in cases {
        if let (Some(parent), false) = (case.dir.parent(), studies.iter().any(|(s, _)| *s == case.study)) {
            studies.push((&case.study, parent));
        }
    }
    for (study, dir) in studies {
        if let Ok(text) = std::fs::read_to_string(dir.join("validation.toml")) {
            h += &format!("<h3>{}</h3>\n<pre>{}</pre>\n", escape(study), escape(&text));
        }
    }
    h += "</body></html>\n";
    h
}
