//! The generated code is for people too: every item of every generated module is documented
//! (public or not), and the code comes before the tables of numbers. And the user's docs hold:
//! every problem file in `docs/problem-file.md` generates a solver.

use std::path::Path;

use syn::{Attribute, Expr, ImplItem, Item};

fn documented(attrs: &[Attribute]) -> bool {
    attrs.iter().any(|a| a.path().is_ident("doc"))
}

/// A constant table: a `const` or `static` whose value is an array literal.
fn is_table(item: &Item) -> Option<String> {
    let (ident, expr) = match item {
        Item::Const(c) => (&c.ident, &*c.expr),
        Item::Static(s) => (&s.ident, &*s.expr),
        _ => return None,
    };
    matches!(expr, Expr::Array(_)).then(|| ident.to_string())
}

/// Every undocumented item of the generated module in `code`, by name, and the names of the
/// tables in output order; fails if a table is followed by code.
fn inspect(code: &str) -> (Vec<String>, Vec<String>) {
    let file = syn::parse_file(code).unwrap();
    let Some(Item::Mod(solver)) = file.items.first() else {
        panic!("the generated file does not start with its module");
    };
    let items = &solver.content.as_ref().unwrap().1;
    let mut missing = Vec::new();
    let mut tables = Vec::new();
    let mut need = |attrs: &[Attribute], name: String| {
        if !documented(attrs) {
            missing.push(name);
        }
    };
    for item in items {
        if let Some(table) = is_table(item) {
            tables.push(table);
        } else if let Some(last) = tables.last() {
            panic!("code after the table {last}: {}", quote_of(item));
        }
        match item {
            Item::Const(c) => need(&c.attrs, c.ident.to_string()),
            Item::Static(s) => need(&s.attrs, s.ident.to_string()),
            Item::Fn(f) => need(&f.attrs, f.sig.ident.to_string()),
            Item::Type(t) => need(&t.attrs, t.ident.to_string()),
            Item::Struct(s) => {
                need(&s.attrs, s.ident.to_string());
                for f in &s.fields {
                    let field = f
                        .ident
                        .as_ref()
                        .map_or_else(String::new, ToString::to_string);
                    need(&f.attrs, format!("{}::{field}", s.ident));
                }
            }
            Item::Enum(e) => {
                need(&e.attrs, e.ident.to_string());
                for v in &e.variants {
                    need(&v.attrs, format!("{}::{}", e.ident, v.ident));
                }
            }
            // Methods of a trait are documented by the trait.
            Item::Impl(i) if i.trait_.is_some() => {}
            Item::Impl(i) => {
                for member in &i.items {
                    match member {
                        ImplItem::Fn(f) => need(&f.attrs, f.sig.ident.to_string()),
                        ImplItem::Const(c) => need(&c.attrs, c.ident.to_string()),
                        other => panic!("unexpected impl item {}", quote_of(other)),
                    }
                }
            }
            other => panic!("unexpected item {}", quote_of(other)),
        }
    }
    (missing, tables)
}

fn quote_of(t: &impl quote::ToTokens) -> String {
    let s = t.to_token_stream().to_string();
    s.chars().take(80).collect()
}

fn emit(path: &Path) -> String {
    let source = std::fs::read_to_string(path).unwrap();
    mpcgen::emit_source(&source, "problem.toml").unwrap()
}

#[test]
fn every_generated_item_is_documented() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = mpcgen_tests::fixture_names()
        .iter()
        .map(|name| root.join(name))
        .collect();
    files.push(root.join("../generated-example/quad.toml"));
    files.push(root.join("../generated-example/feedback/quad_n40_f32_lqr.toml"));
    files.push(root.join("../generated-example/eigen/quad_n40_f32_lqr.toml"));
    for path in files {
        let (missing, tables) = inspect(&emit(&path));
        assert!(
            missing.is_empty(),
            "{}: undocumented {missing:?}",
            path.display()
        );
        // The KKT tables of either back end come last, like the rest.
        assert!(
            tables.iter().any(|t| t == "RHO_LADDER" || t == "BASIS"),
            "{}",
            path.display()
        );
    }
}

#[test]
fn the_quadcopter_file_reads_code_first() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated-example/quad.toml");
    let code = emit(&path);
    let (_, tables) = inspect(&code);
    assert_eq!(
        tables,
        [
            "RHO_LADDER",
            "INV_RHO",
            "LO_INIT",
            "HI_INIT",
            "X_LO",
            "X_HI",
            "FACTORS",
            "POLISH_ROW_SCALE",
            "POLISH_COLUMNS",
            "POLISH_DIRECTIONS",
            "POLISH_FACTOR",
            "POLISH_UNIT_COLUMNS",
            "POLISH_INVERSE"
        ]
    );
    let first = code
        .lines()
        .position(|l| l.contains("const RHO_LADDER:"))
        .unwrap();
    // 2800 lines since the finish's walk is one file in every solver (its soft rows' states
    // compiled out by a constant where no row is soft), keeps its products and factor,
    // updates the factor where a row leaves, hands out its proof of infeasibility, takes
    // primal-dual passes on long walks, and writes each answer in place; 2950 since input
    // rows' directions come from the dense inverse; 3011 since the substitutions take two
    // entries per pass and the passes' roll-back is one type; 3182 since every row's direction
    // is kept, four terms are summed per pass and long walks join rows in blocks; 3309 since
    // the walk takes the free answer where a problem tabulates it and forms `w` only on use.
    assert!(first < 3330, "the code before the tables is {first} lines");
    // Tables hold several numbers per line: at least three, counting every table's numbers
    // (`TABLE_BYTES` of f64).
    let table_lines = code.lines().count() - first;
    let bytes: usize = code
        .lines()
        .find_map(|l| l.trim().strip_prefix("pub const TABLE_BYTES: usize = "))
        .and_then(|v| v.trim_end_matches(';').parse().ok())
        .unwrap();
    assert!(
        table_lines * 3 < bytes / 8,
        "{table_lines} lines for {bytes} bytes"
    );
}

/// The TOML blocks of a markdown file, in order.
fn toml_blocks(markdown: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut open: Option<String> = None;
    for line in markdown.lines() {
        match (&mut open, line) {
            (None, "```toml") => open = Some(String::new()),
            (Some(b), "```") => {
                blocks.push(std::mem::take(b));
                open = None;
            }
            (Some(b), l) => {
                b.push_str(l);
                b.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

/// `base` with the tables and keys of `extra` added (nested tables merged).
fn merged(mut base: toml::Table, extra: toml::Table) -> toml::Table {
    for (key, value) in extra {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(e)) => {
                *b = merged(std::mem::take(b), e);
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
    base
}

#[test]
fn every_problem_file_of_the_docs_generates_a_solver() {
    let page = include_str!("../../docs/problem-file.md");
    let blocks = toml_blocks(page);
    // The key list, the double integrator, and an example per feature section.
    let features = page.lines().filter(|l| l.starts_with("## ")).count();
    assert_eq!(
        blocks.len(),
        2 + features,
        "a feature section without its example"
    );
    let parse = |b: &str| {
        b.parse::<toml::Table>()
            .expect("a block of the docs is TOML")
    };
    let base = parse(&blocks[1]);
    let files = [blocks[0].clone(), blocks[1].clone()].into_iter().chain(
        blocks[2..]
            .iter()
            .map(|b| toml::to_string(&merged(base.clone(), parse(b))).unwrap()),
    );
    for (k, file) in files.enumerate() {
        if let Err(e) = mpcgen::generate(&file, "problem-file.md") {
            panic!("block {k} of docs/problem-file.md does not generate:\n{file}\n{e}");
        }
    }
}
