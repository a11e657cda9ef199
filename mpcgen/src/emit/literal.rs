//! Float literals that round-trip exactly, and doc comments wrapped for reading.
//!
//! Rust's `Display` for floats prints the shortest decimal that parses back to the same
//! value, so a constant in the generated code is bit-for-bit the number mpcgen computed.
//! f32 tables are rounded once, from the f64 result.

use proc_macro2::{Span, TokenStream};
use quote::quote;

use crate::validate::Scalar;

/// Formats numbers for one scalar type, and remembers the largest finite number that did not
/// fit it (an f32 table entry beyond f32's range), so the emitter can refuse the problem.
#[derive(Debug, Clone)]
pub struct Literals {
    scalar: Scalar,
    overflow: std::cell::Cell<Option<f64>>,
}

impl Literals {
    /// Literals for `scalar`.
    pub fn new(scalar: Scalar) -> Self {
        Self {
            scalar,
            overflow: std::cell::Cell::new(None),
        }
    }

    /// A computed constant that is not finite in this scalar type, if any was formatted.
    pub fn overflow(&self) -> Option<f64> {
        self.overflow.get()
    }

    /// The shortest round-tripping decimal for `x` in this scalar type (no sign, no suffix),
    /// always with a `.` or an exponent so that it is a float literal.
    fn digits(&self, x: f64) -> String {
        let a = x.abs();
        let plain = match self.scalar {
            Scalar::F64 => {
                if a != 0.0 && !(1e-5..1e16).contains(&a) {
                    format!("{a:e}")
                } else {
                    format!("{a}")
                }
            }
            Scalar::F32 => {
                let a = a as f32;
                if a.is_infinite() {
                    self.overflow.set(Some(x));
                    // A placeholder that keeps the tokens valid; `emit` refuses the problem.
                    return "0.0".to_owned();
                }
                if a != 0.0 && !(1e-5..1e16).contains(&a) {
                    format!("{a:e}")
                } else {
                    format!("{a}")
                }
            }
        };
        if plain.contains(['.', 'e']) {
            plain
        } else {
            plain + ".0"
        }
    }

    /// A `Real`-typed expression for the computed constant `x`, which must be finite in this
    /// scalar type: a NaN or an infinity (a weight too large, say) is remembered as an
    /// [`overflow`](Self::overflow), for `emit` to refuse the problem, and a placeholder is
    /// emitted.
    pub fn real(&self, x: f64) -> TokenStream {
        if !x.is_finite() {
            self.overflow.set(Some(x));
            return quote!(0.0);
        }
        let lit = syn::LitFloat::new(&self.digits(x), Span::call_site());
        if x.is_sign_negative() {
            quote!(-#lit)
        } else {
            quote!(#lit)
        }
    }

    /// A bound: like [`real`](Self::real), but an infinity is deliberate (no bound) and becomes
    /// `Real::INFINITY` or `Real::NEG_INFINITY`.
    pub fn bound(&self, x: f64) -> TokenStream {
        match x {
            f64::INFINITY => quote!(Real::INFINITY),
            f64::NEG_INFINITY => quote!(Real::NEG_INFINITY),
            _ => self.real(x),
        }
    }

    /// A comma-separated list of `real`s, for array bodies.
    pub fn list(&self, xs: impl IntoIterator<Item = f64>) -> TokenStream {
        let items = xs.into_iter().map(|x| self.real(x));
        quote!(#(#items),*)
    }

    /// A comma-separated list of `bound`s.
    pub fn bounds(&self, xs: impl IntoIterator<Item = f64>) -> TokenStream {
        let items = xs.into_iter().map(|x| self.bound(x));
        quote!(#(#items),*)
    }

    /// Bytes of one scalar.
    pub fn bytes(&self) -> usize {
        match self.scalar {
            Scalar::F64 => 8,
            Scalar::F32 => 4,
        }
    }
}

/// `#[doc]` attributes for `text`, wrapped as [`doc_lines`] does.
pub(crate) fn attrs(text: &str) -> proc_macro2::TokenStream {
    let lines = doc_lines(text);
    quote::quote!(#(#[doc = #lines])*)
}

/// Whether `word` at the start of a doc line would open a Markdown block: `+`, `-`, `*`, `#`,
/// `>` or a number followed by `.` or `)`.
fn starts_a_block(word: &str) -> bool {
    let number = word.trim_end_matches(['.', ')']);
    matches!(word, "+" | "-" | "*" | ">")
        || word.starts_with('#')
        || (number.len() < word.len()
            && !number.is_empty()
            && number.bytes().all(|b| b.is_ascii_digit()))
}

/// Splits text into `///` lines of at most 88 characters (a few more where the next word
/// must not start a line), paragraphs kept, each with the leading space rustdoc expects.
fn doc_lines(text: &str) -> Vec<String> {
    // A line must not start with what Markdown reads as a list item or a heading.
    wrap(text, 87, |word| !starts_a_block(word))
        .into_iter()
        .map(|l| if l.is_empty() { l } else { format!(" {l}") })
        .collect()
}

/// Greedy word wrap: each paragraph of `text` (they are split at blank lines, and an empty line
/// stands between them) in lines of at most `width` characters, but that a line breaks before
/// a word only where `may_start(word)`.
pub(crate) fn wrap(text: &str, width: usize, may_start: impl Fn(&str) -> bool) -> Vec<String> {
    let mut out = Vec::new();
    for (i, para) in text.split("\n\n").enumerate() {
        if i > 0 {
            out.push(String::new());
        }
        let mut line = String::new();
        for word in para.split_whitespace() {
            if !line.is_empty() {
                if line.len() + 1 + word.len() > width && may_start(word) {
                    out.push(std::mem::take(&mut line));
                } else {
                    line.push(' ');
                }
            }
            line.push_str(word);
        }
        out.push(line);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_doc_line_starts_a_markdown_block() {
        // Each of these words would land at the start of the second line.
        for word in ["+", "-", "*", ">", "#", "1.", "2)"] {
            let text = format!("{} {word} rest", "x".repeat(86));
            let lines = doc_lines(&text);
            assert_eq!(lines.len(), 2, "{word}: {lines:?}");
            assert!(lines[0].ends_with(&format!(" {word}")), "{word}: {lines:?}");
        }
        let lines = doc_lines(&format!("{} word", "x".repeat(86)));
        assert_eq!(lines, [format!(" {}", "x".repeat(86)), " word".to_owned()]);
    }

    #[test]
    fn literals_round_trip_exactly() {
        let l = Literals::new(Scalar::F64);
        for x in [
            0.1,
            1.0 / 3.0,
            2.0,
            1e-300,
            6.02214076e23,
            0.5235987755982988,
            123456.789,
        ] {
            let s = l.digits(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.contains(['.', 'e']), "{s}");
        }
        let l = Literals::new(Scalar::F32);
        for x in [0.1, 1.0 / 3.0, 1e-30] {
            let s = l.digits(x);
            assert_eq!(
                s.parse::<f32>().unwrap().to_bits(),
                (x as f32).to_bits(),
                "{s}"
            );
        }
    }

    #[test]
    fn negative_numbers_and_infinities() {
        let l = Literals::new(Scalar::F64);
        assert_eq!(l.real(-0.5).to_string(), "- 0.5");
        assert_eq!(
            l.bound(f64::NEG_INFINITY).to_string(),
            "Real :: NEG_INFINITY"
        );
        assert_eq!(l.overflow(), None);
        // A computed constant that is not finite is refused, in f64 as in f32.
        l.real(f64::INFINITY);
        assert_eq!(l.overflow(), Some(f64::INFINITY));
        let l = Literals::new(Scalar::F32);
        l.real(1e39);
        assert_eq!(l.overflow(), Some(1e39));
    }
}
