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

/// Where in a problem file something is: enough to print `FILE:LINE:COL` and underline it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// File name as given by the caller (usually the path the user typed).
    pub file: String,
    /// 1-based line, or 0 when the location is the whole file.
    pub line: usize,
    /// 1-based column in characters, or 0 when the location is the whole file.
    pub column: usize,
    /// The source line, without its newline.
    pub source_line: String,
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
        let source_line = source[line_start..line_end]
            .trim_end_matches('\r')
            .to_owned();
        let line = source[..start].matches('\n').count() + 1;
        let column = source[line_start..start].chars().count() + 1;
        // A value that spans several lines (a matrix) is underlined on its first line only.
        let end = floor_char_boundary(source, span.end.clamp(start, line_end));
        let width = source[start..end].chars().count().max(1);
        Self {
            file: file.to_owned(),
            line,
            column,
            source_line,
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
            .take(l.column - 1)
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

/// Everything that was wrong with one problem file, in file order.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct Error {
    diagnostics: Vec<Diagnostic>,
}

impl Error {
    /// Builds an error from diagnostics; sorted by position so output reads top to bottom.
    pub fn new(mut diagnostics: Vec<Diagnostic>) -> Self {
        diagnostics.sort_by_key(|d| (d.location.line, d.location.column));
        Self { diagnostics }
    }

    /// The individual problems.
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.diagnostics
    }
}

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
        if self.diagnostics.len() > 1 {
            write!(f, "\n\n{} problems found", self.diagnostics.len())?;
        }
        Ok(())
    }
}
