//! The library's modules import each other in one direction only: along the pipeline's
//! stages, and within the emitter from the report down through the solver's parts and the
//! algebra kernels to the plan they all read.
//!
//! Every file of `mpcgen/src` is parsed and each path that names a module of the crate
//! (`use crate::..`, `super::..`, and paths in code) is an arrow from the file's module to the
//! module named. A module and the modules inside it are one room: their arrows to each other
//! do not count. The code inside `quote!` calls is generated code, and `#[cfg(test)]` items are
//! tests; neither counts.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use proc_macro2::{TokenStream, TokenTree};
use quote::ToTokens;

/// The top-level modules from the bottom up: each may import only those before it.
const STAGES: &[&str] = &[
    "error",
    "riccati",
    "spec",
    "validate",
    "condense",
    "conditioning",
    "ladder",
    "prepare",
    "testing",
    "emit",
    "format",
    "generate",
    "summary",
    "builder",
    "cli",
];

/// The emitter's modules from the bottom up, each importing only those before it: the literals,
/// the plan and the field and table types that every part reads, then the algebra kernels, the
/// solver's parts, and the report (counts, sizes, docs) over the parts.
const EMIT_LAYERS: &[&str] = &["literal", "plan", "part", "algebra", "solver", "report"];

type Module = Vec<String>;

/// The module path of each source file: `emit/solver/polish/walk.rs` is
/// `emit::solver::polish::walk`.
fn modules(src: &Path) -> BTreeMap<Module, PathBuf> {
    let mut found = BTreeMap::new();
    let mut dirs = vec![src.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(src).unwrap().with_extension("");
                let mut m: Module = rel.iter().map(|s| s.to_str().unwrap().to_owned()).collect();
                match m.as_slice() {
                    [only] if only == "main" => continue,
                    [only] if only == "lib" => m.clear(),
                    _ => {}
                }
                found.insert(m, path);
            }
        }
    }
    found
}

fn is_test_only(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| match &a.meta {
        syn::Meta::List(l) => l.path.is_ident("cfg") && l.tokens.to_string() == "test",
        _ => false,
    })
}

/// Every path of `tokens` that starts with `crate`, `super` or `self`, as its segments, outside
/// `quote!` calls.
fn paths_in(tokens: TokenStream, out: &mut Vec<Vec<String>>) {
    let tokens: Vec<TokenTree> = tokens.into_iter().collect();
    let mut i = 0;
    while i < tokens.len() {
        match &tokens[i] {
            TokenTree::Ident(id)
                if ["crate", "super", "self"].contains(&id.to_string().as_str()) =>
            {
                let mut path = vec![id.to_string()];
                let mut j = i + 1;
                while let (
                    Some(TokenTree::Punct(a)),
                    Some(TokenTree::Punct(b)),
                    Some(TokenTree::Ident(next)),
                ) = (tokens.get(j), tokens.get(j + 1), tokens.get(j + 2))
                {
                    if a.as_char() != ':' || b.as_char() != ':' {
                        break;
                    }
                    path.push(next.to_string());
                    j += 3;
                }
                out.push(path);
                i = j;
            }
            TokenTree::Ident(id)
                if ["quote", "quote_spanned"].contains(&id.to_string().as_str())
                    && matches!(tokens.get(i + 1), Some(TokenTree::Punct(p)) if p.as_char() == '!') =>
            {
                // The generated code a `quote!` holds is not this module's code.
                i += 3;
            }
            TokenTree::Group(g) => {
                paths_in(g.stream(), out);
                i += 1;
            }
            _ => i += 1,
        }
    }
}

fn use_paths(tree: &syn::UseTree, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match tree {
        syn::UseTree::Path(p) => {
            prefix.push(p.ident.to_string());
            use_paths(&p.tree, prefix, out);
            prefix.pop();
        }
        syn::UseTree::Name(n) => out.push([prefix.clone(), vec![n.ident.to_string()]].concat()),
        syn::UseTree::Rename(r) => out.push([prefix.clone(), vec![r.ident.to_string()]].concat()),
        syn::UseTree::Glob(_) => out.push(prefix.clone()),
        syn::UseTree::Group(g) => g.items.iter().for_each(|t| use_paths(t, prefix, out)),
    }
}

/// The paths of the non-test items, each with the module (inline modules included) it is in.
fn item_paths(items: &[syn::Item], module: &Module, out: &mut Vec<(Module, Vec<String>)>) {
    for item in items {
        let attrs: &[syn::Attribute] = match item {
            syn::Item::Use(u) => &u.attrs,
            syn::Item::Mod(m) => &m.attrs,
            syn::Item::Fn(f) => &f.attrs,
            syn::Item::Impl(i) => &i.attrs,
            syn::Item::Struct(s) => &s.attrs,
            syn::Item::Enum(e) => &e.attrs,
            syn::Item::Const(c) => &c.attrs,
            syn::Item::Static(s) => &s.attrs,
            _ => &[],
        };
        if is_test_only(attrs) {
            continue;
        }
        let mut found = Vec::new();
        match item {
            syn::Item::Use(u) => {
                let mut prefix = Vec::new();
                use_paths(&u.tree, &mut prefix, &mut found);
            }
            syn::Item::Mod(m) => {
                if let Some((_, inner)) = &m.content {
                    let inner_module = [module.clone(), vec![m.ident.to_string()]].concat();
                    item_paths(inner, &inner_module, out);
                }
            }
            other => paths_in(other.to_token_stream(), &mut found),
        }
        out.extend(found.into_iter().map(|p| (module.clone(), p)));
    }
}

/// The module of the crate that `path`, written in `module`, names (the longest prefix that is
/// one), if any.
fn target(path: &[String], module: &Module, known: &BTreeSet<Module>) -> Option<Module> {
    let mut base = module.clone();
    let mut rest = path;
    match rest.first().map(String::as_str) {
        Some("crate") => {
            base.clear();
            rest = &rest[1..];
        }
        Some("self") => rest = &rest[1..],
        _ => {}
    }
    while rest.first().map(String::as_str) == Some("super") {
        base.pop();
        rest = &rest[1..];
    }
    (0..=rest.len())
        .rev()
        .map(|n| [base.clone(), rest[..n].to_vec()].concat())
        .find(|m| known.contains(m))
}

/// Every arrow between rooms, as (parent, from, to): the two modules' children of their
/// closest common ancestor `parent`.
fn arrows() -> BTreeSet<(Module, String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../mpcgen/src");
    let files = modules(&src);
    let mut known: BTreeSet<Module> = files.keys().cloned().collect();
    let mut paths = Vec::new();
    for (module, file) in &files {
        let parsed = syn::parse_file(&std::fs::read_to_string(file).unwrap()).unwrap();
        item_paths(&parsed.items, module, &mut paths);
    }
    // Inline modules (`pub mod algorithm { .. }`) are modules too.
    known.extend(paths.iter().map(|(m, _)| m.clone()));
    let mut arrows = BTreeSet::new();
    for (from, path) in paths {
        let Some(to) = target(&path, &from, &known) else {
            continue;
        };
        let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
        // Within one room: a module and the modules inside it.
        if common == from.len() || common == to.len() {
            continue;
        }
        arrows.insert((
            from[..common].to_vec(),
            from[common].clone(),
            to[common].clone(),
        ));
    }
    arrows
}

/// A circle among the rooms of `parent`, if there is one.
fn circle(arrows: &BTreeSet<(Module, String, String)>, parent: &Module) -> Option<Vec<String>> {
    let next: BTreeMap<&str, Vec<&str>> =
        arrows
            .iter()
            .filter(|(p, _, _)| p == parent)
            .fold(BTreeMap::new(), |mut m, (_, a, b)| {
                m.entry(a.as_str()).or_default().push(b.as_str());
                m
            });
    // Depth-first from each room, with the path so far.
    fn walk<'a>(
        at: &'a str,
        next: &BTreeMap<&str, Vec<&'a str>>,
        path: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|&p| p == at) {
            return Some(path[i..].iter().map(|s| s.to_string()).collect());
        }
        if !done.insert(at) {
            return None;
        }
        path.push(at);
        for &n in next.get(at).into_iter().flatten() {
            if let Some(c) = walk(n, next, path, done) {
                return Some(c);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    next.keys()
        .find_map(|&start| walk(start, &next, &mut Vec::new(), &mut done))
}

#[test]
fn no_module_imports_in_a_circle() {
    let arrows = arrows();
    assert!(
        arrows.len() > 50,
        "the scan found only {} arrows",
        arrows.len()
    );
    let parents: BTreeSet<Module> = arrows.iter().map(|(p, _, _)| p.clone()).collect();
    for parent in &parents {
        assert_eq!(
            circle(&arrows, parent),
            None,
            "a circle of imports among the modules of `mpcgen{}`",
            parent.iter().map(|p| format!("::{p}")).collect::<String>()
        );
    }
}

/// Each arrow between the rooms of `parent` runs from a later module of `order` to an earlier one.
fn in_order(parent: &[&str], order: &[&str]) {
    let rank = |m: &str| order.iter().position(|&s| s == m);
    let at = parent.join("::");
    for (p, from, to) in arrows() {
        if p != parent {
            continue;
        }
        let (Some(a), Some(b)) = (rank(&from), rank(&to)) else {
            panic!(
                "`{at}::{from}` imports `{at}::{to}`: every module here needs its place in the order"
            );
        };
        assert!(
            b < a,
            "`{at}::{from}` imports `{at}::{to}`, which comes after it"
        );
    }
}

#[test]
fn the_stages_import_only_earlier_stages() {
    in_order(&[], STAGES);
}

#[test]
fn the_emitters_layers_import_only_lower_ones() {
    in_order(&["emit"], EMIT_LAYERS);
}

/// The scan sees an arrow where one is written: a check of the checker.
#[test]
fn the_scan_finds_the_arrows_that_are_there() {
    let arrows = arrows();
    for (parent, from, to) in [
        (vec![], "prepare", "ladder"),
        (vec![], "emit", "prepare"),
        (vec!["emit".to_owned()], "solver", "plan"),
        (vec!["emit".to_owned()], "report", "solver"),
        (
            vec!["emit".to_owned(), "solver".to_owned()],
            "polish",
            "penalty",
        ),
    ] {
        assert!(
            arrows.contains(&(parent.clone(), from.to_owned(), to.to_owned())),
            "no arrow {from} -> {to}"
        );
    }
}
