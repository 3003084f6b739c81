//! The HTML report: well-formed XHTML, every figure inline and listed,
//! text escaped, numbers formatted by the caller, nothing fetched.

use ehvs_report::{
    Block, Cell, Figure, NoteKind, Panel, RenderedFigure, Report, ReportError, Section, Series,
    Status, Table, render_html,
};

/// Parses XML, allowing the `<!DOCTYPE html>` of the report.
fn xml(text: &str) -> Result<roxmltree::Document<'_>, roxmltree::Error> {
    let opt = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    roxmltree::Document::parse_with_options(text, opt)
}

const XHTML: &str = "http://www.w3.org/1999/xhtml";

fn figure(id: &str, caption: &str) -> Figure {
    Figure::new(id, format!("Title of {id}"))
        .caption(caption)
        .x_label("t (s)")
        .panel(Panel::new("y (L/min)").series(Series::line(
            "y",
            vec![0.0, 1.0, 2.0],
            vec![0.0, 1.0, 0.5],
        )))
}

fn rendered(figs: &[Figure]) -> Vec<RenderedFigure> {
    figs.iter()
        .map(|f| RenderedFigure::render(f).unwrap())
        .collect()
}

fn sample_report() -> Report {
    let table = Table::new(["Quantity <unit>", "Paper", "This run", "Verdict"])
        .caption("Paper & run")
        .row(vec![
            Cell::text("‖W_S S‖∞ ± tol"),
            Cell::num(0.99999999, 8),
            Cell::num(1.04213, 4),
            Cell::status_note(Status::Differs, "gains < spec & violate (24)"),
        ])
        .row(vec![
            Cell::text("k_d"),
            Cell::num(f64::NAN, 3),
            Cell::num(f64::INFINITY, 3),
            Cell::status(Status::Reproduces),
        ])
        .row(vec![Cell::text("short row")]);
    Report::new("ehvs demo: a < b & µ ± 1 %")
        .intro("Intro with <tags> & \"quotes\" and 'apostrophes', µs and ±.")
        .section(
            Section::new("Feedforward <compensation>")
                .paragraph("p1")
                .figure("fig03")
                .figure("fig05"),
        )
        .section(
            Section::new("Feedback")
                .table(table)
                .warning("The paper does not reproduce here because ‖W_S S‖∞ = 1.04 > 1.")
                .note("A note.")
                .list(["results.json", "data/<prbs>.csv"])
                .code("ehvs demo --out r & echo <x>")
                .figure("fig12"),
        )
}

fn figs() -> Vec<Figure> {
    vec![
        figure("fig03", "Loop v against y & <more>."),
        figure("fig05", "Inverse loop, µ ± σ."),
        figure("fig12", "Spectrum."),
    ]
}

#[test]
fn html_is_well_formed_xml_with_every_figure_inline() {
    let html = render_html(&sample_report(), &rendered(&figs())).unwrap();
    let doc = xml(&html).unwrap_or_else(|e| panic!("not well-formed: {e}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().namespace(), Some(XHTML));
    let meta = doc
        .descendants()
        .find(|n| n.has_tag_name("meta") && n.attribute("name") == Some("ehvs-figures"))
        .unwrap();
    assert_eq!(meta.attribute("content"), Some("fig03 fig05 fig12"));
    for id in ["fig03", "fig05", "fig12"] {
        let fig = doc
            .descendants()
            .find(|n| n.has_tag_name("figure") && n.attribute("id") == Some(id))
            .unwrap_or_else(|| panic!("no figure {id}"));
        let svg = fig
            .children()
            .find(|n| n.has_tag_name("svg"))
            .expect("inline svg");
        assert_eq!(
            svg.tag_name().namespace(),
            Some("http://www.w3.org/2000/svg")
        );
        assert!(
            svg.descendants()
                .filter(|n| n.has_tag_name("polyline"))
                .count()
                >= 1
        );
        // the table of contents links to it
        assert!(
            doc.descendants()
                .any(|n| n.has_tag_name("a") && n.attribute("href") == Some(&format!("#{id}"))),
            "no TOC link to {id}"
        );
        // the caption links to the SVG file
        assert!(
            doc.descendants()
                .any(|n| n.has_tag_name("a") && n.attribute("href") == Some(&format!("{id}.svg")))
        );
    }
}

#[test]
fn text_everywhere_is_escaped_and_round_trips() {
    let html = render_html(&sample_report(), &rendered(&figs())).unwrap();
    let doc = xml(&html).unwrap();
    let all_text: Vec<String> = doc
        .descendants()
        .filter_map(|n| n.text())
        .map(str::to_owned)
        .collect();
    let has = |s: &str| all_text.iter().any(|t| t.contains(s));
    for want in [
        "ehvs demo: a < b & µ ± 1 %",
        "Intro with <tags> & \"quotes\" and 'apostrophes', µs and ±.",
        "1. Feedforward <compensation>",
        "Quantity <unit>",
        "Paper & run",
        "✗ this run differs: gains < spec & violate (24)",
        "data/<prbs>.csv",
        "ehvs demo --out r & echo <x>",
        "Loop v against y & <more>.",
        "Inverse loop, µ ± σ.",
    ] {
        assert!(has(want), "missing text {want:?}");
    }
    // no raw markup characters leaked into text nodes as tags
    assert!(!html.contains("<tags>") && !html.contains("<compensation>") && !html.contains("<x>"));
}

#[test]
fn numbers_follow_the_callers_digits_and_never_show_nan() {
    let html = render_html(&sample_report(), &rendered(&figs())).unwrap();
    let doc = xml(&html).unwrap();
    let cells: Vec<(Option<&str>, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("td"))
        .map(|n| (n.attribute("class"), n.text().unwrap_or("").to_owned()))
        .collect();
    assert!(cells.contains(&(Some("num"), "0.99999999".to_owned())));
    assert!(cells.contains(&(Some("num"), "1.042".to_owned())));
    assert!(cells.contains(&(Some("num"), "—".to_owned())));
    assert!(cells.contains(&(Some("num"), "∞".to_owned())));
    assert!(cells.contains(&(Some("status ok"), "✓ reproduces".to_owned())));
    assert!(cells.iter().any(|(c, _)| *c == Some("status bad")));
    // the short row is padded to the header width
    assert_eq!(cells.len(), 12);
    assert!(!html.contains("NaN"));
    // a warning note is marked as such
    assert!(html.contains(
        "<div class=\"note warning\"><strong>Warning.</strong>The paper does not reproduce"
    ));
}

#[test]
fn page_is_self_contained() {
    let html = render_html(&sample_report(), &rendered(&figs())).unwrap();
    let doc = xml(&html).unwrap();
    for n in doc.descendants().filter(|n| n.is_element()) {
        let tag = n.tag_name().name();
        assert!(
            !matches!(tag, "script" | "link" | "img" | "iframe" | "object"),
            "<{tag}> found"
        );
        assert!(n.attribute("src").is_none(), "src= on <{tag}>");
        if let Some(href) = n.attribute("href") {
            assert!(
                href.starts_with('#') || href.ends_with(".svg"),
                "external href {href}"
            );
        }
    }
    assert!(
        !html.contains("http://")
            || html.matches("http://www.w3.org/").count() == html.matches("http://").count()
    );
    assert!(!html.contains("https://"));
    assert!(!html.contains("@import") && !html.contains("url("));
}

#[test]
fn figure_set_must_match_the_report() {
    let report = sample_report();
    let mut figs = figs();
    let missing = render_html(&report, &rendered(&figs[..2])).unwrap_err();
    assert!(
        matches!(&missing, ReportError::MissingFigure { id } if id == "fig12"),
        "{missing}"
    );
    figs.push(figure("fig99", "extra"));
    let extra = render_html(&report, &rendered(&figs)).unwrap_err();
    assert_eq!(
        extra.to_string(),
        "figure \"fig99\" was supplied but no section of the report shows it"
    );
    let twice = Report::new("t").section(Section::new("s").figure("fig03").figure("fig03"));
    let e = render_html(&twice, &rendered(&figs[..1])).unwrap_err();
    assert!(matches!(e, ReportError::DuplicateFigureId { .. }), "{e}");
}

#[test]
fn blocks_render_in_order_and_rendering_is_deterministic() {
    let report = Report {
        title: "Order".into(),
        intro: vec![Block::Note {
            kind: NoteKind::Info,
            text: "first".into(),
        }],
        sections: vec![
            Section::new("A")
                .paragraph("alpha")
                .figure("fig03")
                .paragraph("omega"),
        ],
    };
    let f = rendered(&figs()[..1]);
    let html = render_html(&report, &f).unwrap();
    let (a, fig, o) = (
        html.find("alpha").unwrap(),
        html.find("<figure id=\"fig03\"").unwrap(),
        html.find("omega").unwrap(),
    );
    assert!(html.find("first").unwrap() < a && a < fig && fig < o);
    assert_eq!(html, render_html(&report, &f).unwrap());
}

/// Issue 18: sections are numbered once, by the renderer, the same in the
/// contents and in the headings (the contents showed "2. 2. Feedforward…"
/// for a heading that carried its own number, none for the others).
#[test]
fn sections_are_numbered_once_in_contents_and_headings() {
    let html = render_html(&sample_report(), &rendered(&figs())).unwrap();
    for want in [
        "<a href=\"#section-1\">1. Feedforward &lt;compensation&gt;</a>",
        "<h2>1. Feedforward &lt;compensation&gt;</h2>",
        "<h2>2. Feedback</h2>",
    ] {
        assert!(html.contains(want), "missing {want}");
    }
    assert!(
        html.contains("nav.toc ol { margin: 0.2rem 0; padding-left: 0.4rem; list-style: none; }")
    );
}
