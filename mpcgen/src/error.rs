//! Errors that point into the problem file.
//!
//! One [`Diagnostic`] per problem, rendered the way compilers do:
//!
//! ```text
//! quad.toml:7:5: model.B has 11 rows but model.A is 12x12
//!   |
//! 7 | B = [[0.0, -0.0726, 0.0, 0.0726],
//!   |     ^^^^^^^^^^^^^^^^^^^^^^^^^^^^^
//! ```
//!
//! The CLI prints this text to stderr; the proc macro puts the same text in a
//! `compile_error!` at the macro call, so both routes tell the user the same thing.

use std::fmt;
use std::ops::Range;

/// Most diagnostics an [`Error`] shows; the rest are counted ("and 39,980 more"). A file with
/// one mistake repeated on every number would otherwise print (and first locate) each of them.
pub const MAX_SHOWN: usize = 20;

/// Longest source excerpt a diagnostic shows, in characters; a longer line is cropped around
/// the span, with `...` where it was cut.
pub const MAX_EXCERPT: usize = 100;
/// Characters of context kept before the span when a line is cropped.
const CONTEXT_BEFORE: usize = 40;

/// Where in a problem file something is: enough to print `FILE:LINE:COL` and underline it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// File name as given by the caller (usually the path the user typed).
    pub file: String,
    /// 1-based line, or 0 when the location is the whole file.
    pub line: usize,
    /// 1-based column in characters, or 0 when the location is the whole file.
    pub column: usize,
    /// The source line, without its newline; cropped around the span to at most
    /// [`MAX_EXCERPT`] characters plus the `...` marking each cut.
    pub source_line: String,
    /// Characters of `source_line` before the underline.
    pub caret: usize,
    /// How many characters of `source_line` to underline (at least one).
    pub width: usize,
}

impl Location {
    /// Locates `span` (a byte range into `source`); `None` means the whole file.
    pub fn new(file: &str, source: &str, span: Option<Range<usize>>) -> Self {
        let Some(span) = span else {
            return Self::whole_file(file);
        };
        let start = floor_char_boundary(source, span.start.min(source.len()));
        let line_start = source[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = source[start..]
            .find('\n')
            .map_or(source.len(), |i| start + i);
        let text = source[line_start..line_end].trim_end_matches('\r');
        let line = source[..start].matches('\n').count() + 1;
        let before = source[line_start..start].chars().count();
        // A value that spans several lines (a matrix) is underlined on its first line only.
        let end = floor_char_boundary(source, span.end.clamp(start, line_end));
        let width = source[start..end].chars().count().max(1);
        let (source_line, caret, width) = excerpt(text, before, width);
        Self {
            file: file.to_owned(),
            line,
            column: before + 1,
            source_line,
            caret,
            width,
        }
    }

    /// The file as a whole, for problems that have no single place.
    pub fn whole_file(file: &str) -> Self {
        Self {
            file: file.to_owned(),
            line: 0,
            column: 0,
            source_line: String::new(),
            caret: 0,
            width: 0,
        }
    }

    /// A diagnostic at this location.
    pub fn error(&self, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            location: self.clone(),
            message: message.into(),
        }
    }
}

/// One located problem in a problem file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Where the problem is.
    pub location: Location,
    /// What is wrong, in the user's terms.
    pub message: String,
}

impl Diagnostic {
    /// Locates `span` (a byte range into `source`) and builds the diagnostic. A span of
    /// `None` gives a diagnostic for the whole file.
    pub fn new(
        file: &str,
        source: &str,
        span: Option<Range<usize>>,
        message: impl Into<String>,
    ) -> Self {
        Location::new(file, source, span).error(message)
    }

    /// The first line of the rendering: `FILE:LINE:COL: message`.
    pub fn headline(&self) -> String {
        let l = &self.location;
        if l.line == 0 {
            format!("{}: {}", l.file, self.message)
        } else {
            format!("{}:{}:{}: {}", l.file, l.line, l.column, self.message)
        }
    }
}

/// `(excerpt, caret, width)` of a line whose span starts `before` characters in and is `width`
/// wide: the line itself if it is short, else at most [`MAX_EXCERPT`] characters from a little
/// before the span, with `...` at each cut and the underline kept inside the excerpt.
fn excerpt(line: &str, before: usize, width: usize) -> (String, usize, usize) {
    let length = line.chars().count();
    if length <= MAX_EXCERPT {
        return (line.to_owned(), before, width);
    }
    let from = before.saturating_sub(CONTEXT_BEFORE);
    let to = (from + MAX_EXCERPT).min(length);
    let mut text = String::new();
    if from > 0 {
        text.push_str("...");
    }
    let caret = before - from + text.len();
    text.extend(line.chars().skip(from).take(to - from));
    if to < length {
        text.push_str("...");
    }
    (text, caret, width.min(to - before).max(1))
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.headline())?;
        let l = &self.location;
        if l.line == 0 {
            return Ok(());
        }
        let gutter = l.line.to_string();
        let pad = " ".repeat(gutter.len());
        let indent: String = l
            .source_line
            .chars()
            .take(l.caret)
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        write!(
            f,
            "\n{pad} |\n{gutter} | {}\n{pad} | {indent}{}",
            l.source_line,
            "^".repeat(l.width)
        )
    }
}

/// Everything that was wrong with one problem file, in file order: the first [`MAX_SHOWN`]
/// problems, and how many more there were.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    diagnostics: Vec<Diagnostic>,
    omitted: usize,
}

impl Error {
    /// Builds an error from diagnostics; sorted by position so output reads top to bottom.
    pub fn new(mut diagnostics: Vec<Diagnostic>) -> Self {
        diagnostics.sort_by_key(|d| (d.location.line, d.location.column));
        let omitted = diagnostics.len().saturating_sub(MAX_SHOWN);
        diagnostics.truncate(MAX_SHOWN);
        Self {
            diagnostics,
            omitted,
        }
    }

    /// Builds an error from messages at byte spans of `source`, locating only the first
    /// [`MAX_SHOWN`] in file order (locating one costs a scan of the file up to it).
    pub fn at_spans(file: &str, source: &str, mut found: Vec<(Range<usize>, String)>) -> Self {
        found.sort_by_key(|(span, _)| span.start);
        let omitted = found.len().saturating_sub(MAX_SHOWN);
        let diagnostics = found
            .into_iter()
            .take(MAX_SHOWN)
            .map(|(span, message)| Diagnostic::new(file, source, Some(span), message))
            .collect();
        Self {
            diagnostics,
            omitted,
        }
    }

    /// The individual problems shown (at most [`MAX_SHOWN`]).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.diagnostics
    }

    /// How many problems were found beyond those shown.
    pub fn omitted(&self) -> usize {
        self.omitted
    }
}

impl std::error::Error for Error {}

impl From<Diagnostic> for Error {
    fn from(d: Diagnostic) -> Self {
        Self::new(vec![d])
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.diagnostics.iter().enumerate() {
            if i > 0 {
                f.write_str("\n\n")?;
            }
            write!(f, "{d}")?;
        }
        if self.omitted > 0 {
            write!(
                f,
                "\n\nand {} more; {} problems found",
                thousands(self.omitted),
                thousands(self.diagnostics.len() + self.omitted)
            )?;
        } else if self.diagnostics.len() > 1 {
            write!(f, "\n\n{} problems found", self.diagnostics.len())?;
        }
        Ok(())
    }
}

/// `39980` as `39,980`.
fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, d) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(d);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_line_is_cropped_around_the_span() {
        let line = format!("x = [{}]", vec!["1.0"; 400].join(", "));
        let start = line.find("1.0").unwrap() + 5 * 250;
        let source = format!("a = 1\n{line}\n");
        let span = 6 + start..6 + start + 3;
        let d = Diagnostic::new("f.toml", &source, Some(span), "bad");
        let l = &d.location;
        assert_eq!((l.line, l.column), (2, start + 1));
        assert!(l.source_line.starts_with("...") && l.source_line.ends_with("..."));
        assert_eq!(l.source_line.chars().count(), MAX_EXCERPT + 6);
        assert_eq!(
            &l.source_line[l.caret..l.caret + 3],
            &line[start..start + 3]
        );
        let rendered = d.to_string();
        let caret_line = rendered.lines().last().unwrap();
        assert_eq!(caret_line.find('^'), Some(4 + l.caret));
        assert!(rendered.lines().all(|r| r.len() <= MAX_EXCERPT + 20));
        // A span that runs past the excerpt is underlined to its end only.
        let d = Diagnostic::new("f.toml", &source, Some(6..6 + line.len()), "bad");
        assert_eq!(d.location.caret, 0);
        assert_eq!(d.location.width, MAX_EXCERPT);
    }

    #[test]
    fn a_short_line_is_shown_whole() {
        let d = Diagnostic::new("f.toml", "a = 1\nb = nan\n", Some(10..13), "bad");
        assert_eq!(
            d.to_string(),
            "f.toml:2:5: bad\n  |\n2 | b = nan\n  |     ^^^"
        );
    }

    #[test]
    fn thousands_are_grouped() {
        let cases = [(0, "0"), (999, "999"), (1000, "1,000"), (39980, "39,980")];
        for (n, text) in cases {
            assert_eq!(thousands(n), text);
        }
        assert_eq!(thousands(1_234_567), "1,234,567");
    }
}
