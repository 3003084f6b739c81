//! A report as data and its single-file HTML form.
//!
//! The HTML is also well-formed XML (XHTML syntax: every element closed,
//! void elements self-closed, only the five XML entities, no character that
//! XML forbids), so CI can check it with an XML parser, and it needs no
//! script, font or network fetch: figures are inline SVG, the CSS is
//! embedded, and there is no timestamp, so the same run gives the same file.
//!
//! `<meta name="ehvs-figures">` lists every figure id in order; each figure
//! is a `<figure id="…">` holding its `<svg>`, and the same SVG is written
//! beside it as `<id>.svg` by [`write_report_dir`](super::write_report_dir).

use std::fmt::Write as _;

use super::ReportError;
use super::escape::escape;
use super::figure::{Figure, valid_id};
use super::svg::render_svg;
use super::table::{Cell, Table};

/// Marker in `<meta name="generator">`, used to recognise a report folder
/// that may be replaced.
pub(crate) const GENERATOR: &str = "ehvs report";

/// Kind of a note.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NoteKind {
    /// Neutral remark.
    #[default]
    Info,
    /// Something the reader must not miss, e.g. "the paper does not
    /// reproduce here because …".
    Warning,
}

/// One block of a section, in reading order.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph of plain text.
    Paragraph(String),
    /// The figure with this id (supplied separately, see [`render_html`]).
    Figure(String),
    /// A table.
    Table(Table),
    /// A boxed note.
    Note {
        /// Info or warning.
        kind: NoteKind,
        /// The note's text (escaped when rendered).
        text: String,
    },
    /// A bulleted list of plain-text items.
    List(Vec<String>),
    /// Preformatted text (a command line, a TOML snippet).
    Code(String),
}

/// A titled section.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Section {
    /// Heading text, without a number: the HTML numbers the sections 1, 2,
    /// … itself, alike in the contents and in the headings.
    pub heading: String,
    /// Content in order.
    pub blocks: Vec<Block>,
}

impl Section {
    /// An empty section.
    pub fn new(heading: impl Into<String>) -> Self {
        Self {
            heading: heading.into(),
            blocks: Vec::new(),
        }
    }

    /// Appends a paragraph.
    pub fn paragraph(mut self, text: impl Into<String>) -> Self {
        self.blocks.push(Block::Paragraph(text.into()));
        self
    }

    /// Appends a figure reference.
    pub fn figure(mut self, id: impl Into<String>) -> Self {
        self.blocks.push(Block::Figure(id.into()));
        self
    }

    /// Appends a table.
    pub fn table(mut self, table: Table) -> Self {
        self.blocks.push(Block::Table(table));
        self
    }

    /// Appends an info note.
    pub fn note(mut self, text: impl Into<String>) -> Self {
        self.blocks.push(Block::Note {
            kind: NoteKind::Info,
            text: text.into(),
        });
        self
    }

    /// Appends a warning note.
    pub fn warning(mut self, text: impl Into<String>) -> Self {
        self.blocks.push(Block::Note {
            kind: NoteKind::Warning,
            text: text.into(),
        });
        self
    }

    /// Appends a bulleted list.
    pub fn list<S: Into<String>>(mut self, items: impl IntoIterator<Item = S>) -> Self {
        self.blocks
            .push(Block::List(items.into_iter().map(Into::into).collect()));
        self
    }

    /// Appends preformatted text.
    pub fn code(mut self, text: impl Into<String>) -> Self {
        self.blocks.push(Block::Code(text.into()));
        self
    }
}

/// A report: title, introduction, sections.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// Document title.
    pub title: String,
    /// Blocks before the first section.
    pub intro: Vec<Block>,
    /// Sections in order.
    pub sections: Vec<Section>,
}

impl Report {
    /// An empty report.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            ..Self::default()
        }
    }

    /// Appends an introduction paragraph.
    pub fn intro(mut self, text: impl Into<String>) -> Self {
        self.intro.push(Block::Paragraph(text.into()));
        self
    }

    /// Appends a section.
    pub fn section(mut self, section: Section) -> Self {
        self.sections.push(section);
        self
    }

    /// Figure ids in order of appearance.
    pub fn figure_ids(&self) -> Vec<&str> {
        self.intro
            .iter()
            .chain(self.sections.iter().flat_map(|s| &s.blocks))
            .filter_map(|b| match b {
                Block::Figure(id) => Some(id.as_str()),
                _ => None,
            })
            .collect()
    }
}

/// A figure drawn, ready to inline.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedFigure {
    /// Figure id.
    pub id: String,
    /// Figure title (also drawn inside the SVG).
    pub title: String,
    /// Caption for the HTML.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

impl RenderedFigure {
    /// Renders `figure` with [`render_svg`].
    ///
    /// # Errors
    /// As [`render_svg`].
    pub fn render(figure: &Figure) -> Result<Self, ReportError> {
        Ok(Self {
            id: figure.id.clone(),
            title: figure.title.clone(),
            caption: figure.caption.clone(),
            svg: render_svg(figure)?,
        })
    }
}

const CSS: &str = r#"
:root { color-scheme: light; }
body { margin: 0; color: #222; background: #fff; line-height: 1.5;
  font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif; }
header, nav, main, footer { max-width: 860px; margin: 0 auto; padding: 0 24px; }
header { padding-top: 28px; }
h1 { font-size: 1.75rem; margin: 0 0 0.6rem; }
h2 { font-size: 1.3rem; margin: 2.4rem 0 0.8rem; padding-bottom: 0.25rem; border-bottom: 1px solid #ddd; }
p { margin: 0.6rem 0; }
nav.toc { font-size: 0.95rem; }
nav.toc h2 { font-size: 1.05rem; margin: 1.2rem 0 0.4rem; border: 0; }
nav.toc ol { margin: 0.2rem 0; padding-left: 0.4rem; list-style: none; }
nav.toc ol ol { list-style: none; padding-left: 0.8rem; font-size: 0.9rem; }
a { color: #0060a0; }
figure { margin: 1.6rem 0; }
figure svg { display: block; width: 100%; max-width: 800px; height: auto; }
figcaption { font-size: 0.92rem; color: #444; margin-top: 0.35rem; max-width: 800px; }
figcaption a.figid { font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace;
  font-size: 0.82rem; margin-right: 0.5rem; text-decoration: none; }
table { border-collapse: collapse; margin: 1.1rem 0; font-size: 0.92rem; }
caption { caption-side: top; text-align: left; font-weight: 600; padding-bottom: 0.35rem; }
th, td { padding: 0.3rem 0.75rem; border-bottom: 1px solid #e3e3e3; text-align: left; vertical-align: top; }
thead th { border-bottom: 2px solid #999; }
td.num { text-align: right; white-space: nowrap; font-variant-numeric: tabular-nums; }
td.status { white-space: nowrap; }
td.status.ok { color: #1a7f37; }
td.status.bad { color: #b42318; font-weight: 600; }
td.status.na { color: #666; }
td.status.misprint { color: #8a5a00; }
.note { margin: 1rem 0; padding: 0.55rem 0.9rem; border-left: 4px solid #0072b2; background: #f2f7fb; }
.note.warning { border-left-color: #d55e00; background: #fdf2ea; }
.note strong { margin-right: 0.4rem; }
pre { background: #f6f6f6; padding: 0.6rem 0.9rem; overflow-x: auto; font-size: 0.86rem; }
footer { color: #777; font-size: 0.85rem; margin-top: 3rem; padding-bottom: 2rem; }
@media print {
  body { font-size: 10.5pt; }
  header, nav, main, footer { max-width: none; padding: 0; }
  nav.toc { break-after: page; }
  h2 { break-after: avoid; }
  figure, table, .note, pre { break-inside: avoid; }
  a { color: inherit; text-decoration: none; }
}
"#;

fn section_anchor(i: usize) -> String {
    format!("section-{}", i + 1)
}

/// Renders the report as one self-contained HTML file.
///
/// `figures` must hold exactly the figures the report refers to, each once;
/// this catches a report that silently lacks a figure.
///
/// # Errors
/// [`ReportError::InvalidFigureId`], [`ReportError::DuplicateFigureId`],
/// [`ReportError::MissingFigure`] or [`ReportError::UnreferencedFigure`].
pub fn render_html(report: &Report, figures: &[RenderedFigure]) -> Result<String, ReportError> {
    check_figure_set(report, figures.iter().map(|f| f.id.as_str()))?;
    let find = |id: &str| figures.iter().find(|f| f.id == id);

    let mut h =
        String::with_capacity(64 * 1024 + figures.iter().map(|f| f.svg.len()).sum::<usize>());
    let ids = report.figure_ids();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n\
         <meta charset=\"utf-8\"/>\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"/>\n\
         <meta name=\"generator\" content=\"{GENERATOR} {}\"/>\n\
         <meta name=\"ehvs-figures\" content=\"{}\"/>\n\
         <title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n",
        env!("CARGO_PKG_VERSION"),
        escape(&ids.join(" ")),
        escape(&report.title),
    );
    let _ = writeln!(h, "<header><h1>{}</h1></header>", escape(&report.title));

    // table of contents
    h.push_str("<nav class=\"toc\" id=\"contents\">\n<h2>Contents</h2>\n<ol>\n");
    for (i, s) in report.sections.iter().enumerate() {
        let _ = write!(
            h,
            "<li><a href=\"#{}\">{}. {}</a>",
            section_anchor(i),
            i + 1,
            escape(&s.heading)
        );
        let figs: Vec<&RenderedFigure> = s
            .blocks
            .iter()
            .filter_map(|b| match b {
                Block::Figure(id) => find(id),
                _ => None,
            })
            .collect();
        if !figs.is_empty() {
            h.push_str("\n<ol>\n");
            for f in figs {
                let _ = writeln!(
                    h,
                    "<li><a href=\"#{}\">{}</a></li>",
                    f.id,
                    escape(&toc_label(f))
                );
            }
            h.push_str("</ol>\n");
        }
        h.push_str("</li>\n");
    }
    h.push_str("</ol>\n</nav>\n<main>\n");

    if !report.intro.is_empty() {
        h.push_str("<section id=\"intro\">\n");
        for b in &report.intro {
            block(&mut h, b, &find);
        }
        h.push_str("</section>\n");
    }
    for (i, s) in report.sections.iter().enumerate() {
        let _ = writeln!(
            h,
            "<section id=\"{}\">\n<h2>{}. {}</h2>",
            section_anchor(i),
            i + 1,
            escape(&s.heading)
        );
        for b in &s.blocks {
            block(&mut h, b, &find);
        }
        h.push_str("</section>\n");
    }
    let _ = write!(
        h,
        "</main>\n<footer>Generated by ehvs {}. Figures are also in this folder as SVG files.</footer>\n</body>\n</html>\n",
        env!("CARGO_PKG_VERSION")
    );
    Ok(h)
}

fn toc_label(f: &RenderedFigure) -> String {
    if f.title.is_empty() {
        f.id.clone()
    } else {
        f.title.clone()
    }
}

/// Every referenced id is valid, supplied exactly once, and every supplied
/// id is referenced exactly once.
pub(crate) fn check_figure_set<'a>(
    report: &Report,
    supplied: impl Iterator<Item = &'a str>,
) -> Result<(), ReportError> {
    let supplied: Vec<&str> = supplied.collect();
    for (i, id) in supplied.iter().enumerate() {
        if !valid_id(id) {
            return Err(ReportError::InvalidFigureId {
                id: (*id).to_owned(),
            });
        }
        if supplied[..i].contains(id) {
            return Err(ReportError::DuplicateFigureId {
                id: (*id).to_owned(),
            });
        }
    }
    let referenced = report.figure_ids();
    for (i, id) in referenced.iter().enumerate() {
        if !valid_id(id) {
            return Err(ReportError::InvalidFigureId {
                id: (*id).to_owned(),
            });
        }
        if referenced[..i].contains(id) {
            return Err(ReportError::DuplicateFigureId {
                id: (*id).to_owned(),
            });
        }
        if !supplied.contains(id) {
            return Err(ReportError::MissingFigure {
                id: (*id).to_owned(),
            });
        }
    }
    if let Some(id) = supplied.iter().find(|id| !referenced.contains(id)) {
        return Err(ReportError::UnreferencedFigure {
            id: (*id).to_owned(),
        });
    }
    Ok(())
}

fn block<'a>(h: &mut String, b: &Block, find: &impl Fn(&str) -> Option<&'a RenderedFigure>) {
    match b {
        Block::Paragraph(t) => {
            let _ = writeln!(h, "<p>{}</p>", escape(t));
        }
        Block::Figure(id) => {
            // presence checked by check_figure_set
            if let Some(f) = find(id) {
                let _ = write!(
                    h,
                    "<figure id=\"{0}\" class=\"ehvs-figure\">\n{1}",
                    f.id,
                    f.svg.trim_end()
                );
                let _ = write!(
                    h,
                    "\n<figcaption><a class=\"figid\" href=\"{0}.svg\">{0}</a>{1}</figcaption>\n</figure>\n",
                    f.id,
                    escape(&f.caption)
                );
            }
        }
        Block::Table(t) => table(h, t),
        Block::Note { kind, text } => {
            let (class, label) = match kind {
                super::NoteKind::Info => ("note", "Note."),
                super::NoteKind::Warning => ("note warning", "Warning."),
            };
            let _ = writeln!(
                h,
                "<div class=\"{class}\"><strong>{label}</strong>{}</div>",
                escape(text)
            );
        }
        Block::List(items) => {
            h.push_str("<ul>\n");
            for i in items {
                let _ = writeln!(h, "<li>{}</li>", escape(i));
            }
            h.push_str("</ul>\n");
        }
        Block::Code(t) => {
            let _ = writeln!(h, "<pre>{}</pre>", escape(t));
        }
    }
}

fn table(h: &mut String, t: &Table) {
    h.push_str("<table>\n");
    if !t.caption.is_empty() {
        let _ = writeln!(h, "<caption>{}</caption>", escape(&t.caption));
    }
    let width = t
        .header
        .len()
        .max(t.rows.iter().map(Vec::len).max().unwrap_or(0));
    if !t.header.is_empty() {
        h.push_str("<thead><tr>");
        for i in 0..width {
            let _ = write!(
                h,
                "<th>{}</th>",
                escape(t.header.get(i).map_or("", String::as_str))
            );
        }
        h.push_str("</tr></thead>\n");
    }
    h.push_str("<tbody>\n");
    for row in &t.rows {
        h.push_str("<tr>");
        for i in 0..width {
            let cell = row.get(i).unwrap_or(&Cell::Empty);
            let class = match cell {
                Cell::Num { .. } => " class=\"num\"".to_owned(),
                Cell::Status { status, .. } => format!(" class=\"status {}\"", status.css_class()),
                _ => String::new(),
            };
            let _ = write!(h, "<td{class}>{}</td>", escape(&cell.display()));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody>\n</table>\n");
}
