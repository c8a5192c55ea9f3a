//! Renderer-neutral diagnostics shared by every stage, and their two renderings: the
//! human one (ariadne, with the offending span underlined) and JSON lines for editors.
//!
//! [`Diagnostic`] also implements [`miette::Diagnostic`], the common trait of psg's
//! errors (see [`crate::failure`] for those without a source location), so that an
//! embedder gets codes, labels, severity and help in one standard form;
//! [`Diagnostic::with_source`] attaches the text for miette's report handlers.
//!
//! `psg check` keeps ariadne: compared on UI cases (`tests/it/miette.rs` prints both),
//! it puts the code on the message's line and keeps notes and help apart, where
//! miette has one help slot for both; miette shows a line of context either side.
//!
//! Codes are stable and grouped by stage: `E00xx` syntax, `E01xx` names and types,
//! `W01xx` checker warnings. Every code has a UI test in `tests/ui/`.

use std::fmt::Write as _;

use serde::Serialize;

use crate::syntax::Span;

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Warning,
    Error,
}

/// A span with a short message pointing at it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

/// One problem found in a source file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    pub severity: Severity,
    /// A stable code such as `E0102`.
    pub code: &'static str,
    /// What is wrong, in one sentence.
    pub message: String,
    /// The primary label comes first.
    pub labels: Vec<Label>,
    /// Background facts ("inputs are x, y").
    pub notes: Vec<String>,
    /// What to do about it ("did you mean `x'`?").
    pub help: Option<String>,
}

impl Diagnostic {
    pub fn error(code: &'static str, message: impl Into<String>, span: Span, label: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Error,
            code,
            message: message.into(),
            labels: vec![Label { span, message: label.into() }],
            notes: Vec::new(),
            help: None,
        }
    }

    pub fn warning(code: &'static str, message: impl Into<String>, span: Span, label: impl Into<String>) -> Self {
        Diagnostic { severity: Severity::Warning, ..Diagnostic::error(code, message, span, label) }
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }

    pub fn with_label(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label { span, message: message.into() });
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// The primary span.
    pub fn span(&self) -> Span {
        self.labels.first().map(|label| label.span).unwrap_or_default()
    }
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Diagnostic {}

impl Diagnostic {
    /// The help and the notes as one text, for renderers with a single help slot.
    fn help_text(&self) -> Option<String> {
        let mut lines: Vec<String> = self.help.iter().cloned().collect();
        lines.extend(self.notes.iter().map(|note| format!("note: {note}")));
        (!lines.is_empty()).then(|| lines.join("\n"))
    }

    /// This diagnostic with the source text it points into, named `name`: what
    /// miette's report handlers need to show the spans.
    pub fn with_source(self, name: impl AsRef<str>, source: impl Into<String>) -> SourceDiagnostic {
        SourceDiagnostic { diagnostic: self, source: miette::NamedSource::new(name, source.into()) }
    }
}

fn miette_labels(diagnostic: &Diagnostic) -> Box<dyn Iterator<Item = miette::LabeledSpan> + '_> {
    Box::new(diagnostic.labels.iter().enumerate().map(|(index, label)| {
        let span = (label.span.start, label.span.end.saturating_sub(label.span.start));
        let text = (!label.message.is_empty()).then(|| label.message.clone());
        if index == 0 {
            miette::LabeledSpan::new_primary_with_span(text, span)
        } else {
            miette::LabeledSpan::new_with_span(text, span)
        }
    }))
}

impl miette::Diagnostic for Diagnostic {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        Some(Box::new(self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.help_text().map(|text| Box::new(text) as Box<dyn std::fmt::Display>)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        Some(miette_labels(self))
    }
}

/// A [`Diagnostic`] with its source text (see [`Diagnostic::with_source`]).
#[derive(Debug)]
pub struct SourceDiagnostic {
    pub diagnostic: Diagnostic,
    source: miette::NamedSource<String>,
}

impl std::fmt::Display for SourceDiagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.diagnostic.fmt(f)
    }
}

impl std::error::Error for SourceDiagnostic {}

impl miette::Diagnostic for SourceDiagnostic {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        miette::Diagnostic::code(&self.diagnostic)
    }

    fn severity(&self) -> Option<miette::Severity> {
        miette::Diagnostic::severity(&self.diagnostic)
    }

    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        miette::Diagnostic::help(&self.diagnostic)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        miette::Diagnostic::labels(&self.diagnostic)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(&self.source)
    }
}

/// Whether rendered diagnostics may use terminal colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colour {
    Plain,
    Terminal,
}

/// Renders diagnostics for humans: file, line, column, the span underlined, code,
/// notes and help.
pub fn render(diagnostics: &[Diagnostic], file_name: &str, source: &str, colour: Colour) -> String {
    use ariadne::{Config, IndexType, Label as AriadneLabel, Report, ReportKind, Source};

    let mut out = Vec::new();
    // One index of the source's lines for all the reports: building it is linear in the
    // source, and once per report made 10,000 warnings on a 180 kB model quadratic
    // (over a minute).
    let indexed = Source::from(source);
    for diagnostic in diagnostics {
        let kind = match diagnostic.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning => ReportKind::Warning,
        };
        let clamp = |span: Span| {
            let start = span.start.min(source.len());
            start..span.end.clamp(start, source.len())
        };
        let config = Config::default().with_index_type(IndexType::Byte).with_color(colour == Colour::Terminal);
        let mut report = Report::build(kind, (file_name, clamp(diagnostic.span())))
            .with_config(config)
            .with_code(diagnostic.code)
            .with_message(&diagnostic.message);
        for label in &diagnostic.labels {
            report = report.with_label(AriadneLabel::new((file_name, clamp(label.span))).with_message(&label.message));
        }
        for note in &diagnostic.notes {
            report = report.with_note(note);
        }
        if let Some(help) = &diagnostic.help {
            report = report.with_help(help);
        }
        // Writing into a Vec cannot fail.
        let _ = report.finish().write((file_name, &indexed), &mut out);
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// One JSON object per line per diagnostic, with 1-based line and column numbers
/// (columns count characters) for editors.
pub fn render_json(diagnostics: &[Diagnostic], file_name: &str, source: &str) -> String {
    #[derive(Serialize)]
    struct JsonLabel<'a> {
        start: Position,
        end: Position,
        byte_start: usize,
        byte_end: usize,
        message: &'a str,
    }
    #[derive(Serialize)]
    struct JsonDiagnostic<'a> {
        file: &'a str,
        severity: Severity,
        code: &'a str,
        message: &'a str,
        labels: Vec<JsonLabel<'a>>,
        notes: &'a [String],
        help: Option<&'a str>,
    }
    // Line starts found once: a scan from the start per label was quadratic.
    let lines = LineStarts::new(source);
    let mut out = String::new();
    for diagnostic in diagnostics {
        let labels = diagnostic
            .labels
            .iter()
            .map(|label| JsonLabel {
                start: lines.position(source, label.span.start),
                end: lines.position(source, label.span.end),
                byte_start: label.span.start,
                byte_end: label.span.end,
                message: &label.message,
            })
            .collect();
        let json = JsonDiagnostic {
            file: file_name,
            severity: diagnostic.severity,
            code: diagnostic.code,
            message: &diagnostic.message,
            labels,
            notes: &diagnostic.notes,
            help: diagnostic.help.as_deref(),
        };
        let line = serde_json::to_string(&json).unwrap_or_else(|error| format!("{{\"error\":\"{error}\"}}"));
        let _ = writeln!(out, "{line}");
    }
    out
}

/// Where each line of a source starts, for positions of many spans.
struct LineStarts(Vec<usize>);

impl LineStarts {
    fn new(source: &str) -> Self {
        LineStarts(std::iter::once(0).chain(source.match_indices('\n').map(|(index, _)| index + 1)).collect())
    }

    /// The 1-based line and character column of `byte`, by binary search over the
    /// line starts.
    fn position(&self, source: &str, byte: usize) -> Position {
        let mut byte = byte.min(source.len());
        while !source.is_char_boundary(byte) {
            byte -= 1;
        }
        let line = self.0.partition_point(|start| *start <= byte);
        let line_start = self.0[line - 1];
        Position { line, column: source[line_start..byte].chars().count() + 1 }
    }
}

fn position(source: &str, byte: usize) -> Position {
    LineStarts::new(source).position(source, byte)
}

/// A 1-based line and character column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Position {
    pub line: usize,
    pub column: usize,
}

/// The 1-based line and column of a byte offset.
pub fn line_column(source: &str, byte: usize) -> Position {
    position(source, byte)
}

/// The closest of `candidates` to `name`, if it is close enough to be a likely typo.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|candidate| (edit_distance(name, candidate), candidate))
        .filter(|(distance, _)| *distance <= limit)
        .min_by_key(|(distance, candidate)| (*distance, *candidate))
        .map(|(_, candidate)| candidate)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut current = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != cb);
            current.push(substitution.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_are_one_based_and_count_characters() {
        let source = "ab\nçd x";
        assert_eq!(line_column(source, 0), Position { line: 1, column: 1 });
        assert_eq!(line_column(source, source.find('x').unwrap_or(0)), Position { line: 2, column: 4 });
    }

    #[test]
    fn diagnostics_are_miette_diagnostics() {
        use miette::Diagnostic as _;
        let source = "init x == 1";
        let diagnostic = Diagnostic::error("E0102", "`x` is not declared", Span::new(5, 6), "expected a variable")
            .with_label(Span::new(0, 4), "in this declaration")
            .with_note("no inputs are declared")
            .with_help("did you mean `y`?")
            .with_source("m.psg", source);
        assert_eq!(diagnostic.code().map(|code| code.to_string()).as_deref(), Some("E0102"));
        assert_eq!(diagnostic.severity(), Some(miette::Severity::Error));
        let help = diagnostic.help().map(|help| help.to_string()).unwrap_or_default();
        assert_eq!(help, "did you mean `y`?\nnote: no inputs are declared");
        let labels: Vec<_> = diagnostic.labels().into_iter().flatten().collect();
        assert_eq!(labels.len(), 2);
        assert!(labels[0].primary());
        assert_eq!((labels[0].offset(), labels[0].len()), (5, 1));
        assert_eq!(labels[1].label(), Some("in this declaration"));
        assert!(diagnostic.source_code().is_some());
        assert_eq!(diagnostic.to_string(), "`x` is not declared");
    }

    #[test]
    fn closest_finds_typos_only() {
        assert_eq!(closest("xp", ["x", "xp", "xo"]), Some("xp"));
        assert_eq!(closest("yy", ["x", "y"]), Some("y"));
        assert_eq!(closest("velocity", ["x", "y"]), None);
    }
}
