//! The emitted file's layout beyond what prettyplease does: tables with several numbers per
//! line, and a blank line between items, so the file reads like hand-written code.
//!
//! Both passes only move whitespace, so the tokens (and what the macro expands to) are the
//! same as prettyplease's output.

/// Longest line the table pass writes.
const WIDTH: usize = 100;

/// Applies both passes to prettyplease's output.
pub(crate) fn layout(source: &str) -> String {
    space_items(&pack_numbers(source))
}

/// Whether a line is one number of an array, as prettyplease writes a long one: a float
/// literal or an infinity, and a comma.
fn is_number_line(line: &str) -> bool {
    let Some(item) = line.trim_start().strip_suffix(',') else {
        return false;
    };
    let item = item.strip_prefix('-').unwrap_or(item);
    item == "Real::INFINITY"
        || item == "Real::NEG_INFINITY"
        || (item.starts_with(|c: char| c.is_ascii_digit())
            && item
                .chars()
                .all(|c| c.is_ascii_digit() || "._e-+".contains(c)))
}

fn indent(line: &str) -> usize {
    line.len() - line.trim_start().len()
}

/// Whether a line opens a constant table: `const NAME: TYPE = [` (or `static`, or `pub`).
fn opens_table(line: &str) -> bool {
    let t = line.trim_start();
    let t = t.strip_prefix("pub ").unwrap_or(t);
    (t.starts_with("const ") || t.starts_with("static ")) && t.ends_with("= [")
}

/// Joins runs of one-number lines of the same indentation, inside constant tables, into lines
/// of at most [`WIDTH`].
fn pack_numbers(source: &str) -> String {
    let mut out = String::with_capacity(source.len());
    let mut line = String::new();
    let mut depth = None;
    // The indentation of the table being read, if any.
    let mut table: Option<usize> = None;
    let flush = |out: &mut String, line: &mut String| {
        if !line.is_empty() {
            out.push_str(line);
            out.push('\n');
            line.clear();
        }
    };
    for l in source.lines() {
        if table.is_none() && opens_table(l) {
            table = Some(indent(l));
        } else if table == Some(indent(l)) && l.trim_start() == "];" {
            table = None;
        }
        if table.is_none() || !is_number_line(l) {
            flush(&mut out, &mut line);
            depth = None;
            out.push_str(l);
            out.push('\n');
            continue;
        }
        let item = l.trim_start();
        if depth != Some(indent(l)) {
            flush(&mut out, &mut line);
            depth = Some(indent(l));
        }
        if !line.is_empty() && line.len() + 1 + item.len() > WIDTH {
            flush(&mut out, &mut line);
        }
        if line.is_empty() {
            line.push_str(&l[..indent(l)]);
        } else {
            line.push(' ');
        }
        line.push_str(item);
    }
    flush(&mut out, &mut line);
    out
}

/// Whether a line starts an item (or its docs and attributes).
fn starts_item(line: &str) -> bool {
    let t = line.trim_start();
    [
        "///", "#[", "pub ", "fn ", "impl ", "const ", "static ", "struct ", "enum ", "type ",
        "mod ",
    ]
    .iter()
    .any(|p| t.starts_with(p))
}

/// Whether a line ends an item at its indentation: a closing brace or a one-line item.
fn ends_item(line: &str) -> bool {
    let t = line.trim_start();
    t == "}" || t == "];" || (t.ends_with(';') && starts_item(line) && !t.starts_with("//"))
}

/// Puts a blank line between two items of the same module or `impl` block.
fn space_items(source: &str) -> String {
    let mut out = String::with_capacity(source.len() + source.len() / 50);
    let mut previous: Option<&str> = None;
    for l in source.lines() {
        if let Some(p) = previous
            && starts_item(l)
            && ends_item(p)
            && indent(p) == indent(l)
        {
            out.push('\n');
        }
        out.push_str(l);
        out.push('\n');
        previous = Some(l);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_packed_and_items_spaced() {
        let source = "mod m {\n    const A: [Real; 3] = [\n        1.0,\n        -2.5e-7,\n        Real::INFINITY,\n    ];\n    const B: usize = 1;\n    fn f() {\n        let x = 1;\n        g(x);\n    }\n}\n";
        assert_eq!(
            layout(source),
            "mod m {\n    const A: [Real; 3] = [\n        1.0, -2.5e-7, Real::INFINITY,\n    ];\n\n    const B: usize = 1;\n\n    fn f() {\n        let x = 1;\n        g(x);\n    }\n}\n"
        );
    }

    #[test]
    fn long_tables_wrap_at_the_width() {
        let numbers: String = (0..50).map(|i| format!("        {i}.5,\n")).collect();
        let packed = pack_numbers(&format!("    static T: [Real; 50] = [\n{numbers}    ];\n"));
        assert!(packed.lines().count() > 3);
        assert!(packed.lines().all(|l| l.len() <= WIDTH));
        assert_eq!(packed.matches(".5,").count(), 50);
    }

    #[test]
    fn a_doc_line_ending_in_a_semicolon_ends_no_item() {
        let docs = "    /// A sentence;\n    /// its end.\n    const A: usize = 1;\n";
        assert_eq!(space_items(docs), docs);
    }

    #[test]
    fn only_tables_are_packed() {
        let expression = "    fn f() -> [Real; 2] {\n        [\n            0.0,\n            0.0,\n        ]\n    }\n";
        assert_eq!(pack_numbers(expression), expression);
    }

    #[test]
    fn statements_are_not_numbers() {
        assert!(!is_number_line("        x,"));
        assert!(!is_number_line("        10.0 * v[9],"));
        assert!(is_number_line("        0.5235987755982988,"));
    }
}
