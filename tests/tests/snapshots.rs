//! What mpcgen emits and says, pinned: the formatted output of `mpcgen emit` for every valid
//! fixture, and the rendered diagnostic of every invalid one. A change shows up as a failing
//! test until it is reviewed (`cargo insta review`, or `INSTA_UPDATE=always` and `git diff`).

use std::path::Path;

fn relative(path: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    path.strip_prefix(root)
        .unwrap()
        .to_str()
        .unwrap()
        .replace('\\', "/")
}

#[test]
fn generated_code() {
    insta::glob!("../fixtures", "*.toml", |path| {
        let source = std::fs::read_to_string(path).unwrap();
        let code = mpcgen::emit_source(&source, &relative(path)).unwrap();
        // Generated code never panics on purpose (tests/no-panic proves the rest).
        for forbidden in [
            ".unwrap()",
            ".expect(",
            "panic!",
            "unreachable!",
            "todo!",
            "unimplemented!",
        ] {
            assert!(
                !code.contains(forbidden),
                "{} contains {forbidden}",
                path.display()
            );
        }
        insta::assert_snapshot!(code);
    });
}

#[test]
fn diagnostics() {
    insta::glob!("../fixtures/invalid", "*.toml", |path| {
        let source = std::fs::read_to_string(path).unwrap();
        let err = mpcgen::prepare(&source, &relative(path)).unwrap_err();
        insta::assert_snapshot!(err.to_string());
    });
}
