//! Every file in `fixtures/invalid` must fail with exactly the located messages its
//! `# expect: LINE:COL: message` lines name, and none may panic.

use std::path::Path;

#[test]
fn every_invalid_fixture_gives_its_located_errors() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/invalid");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 25, "only {} invalid fixtures", files.len());
    for path in &files {
        let name = path.file_name().unwrap().to_str().unwrap();
        let source = std::fs::read_to_string(path).unwrap();
        let expected: Vec<String> = source
            .lines()
            .filter_map(|l| l.strip_prefix("# expect: "))
            .map(|e| format!("{name}:{e}"))
            .collect();
        assert!(!expected.is_empty(), "{name} has no `# expect:` line");
        let outcome = std::panic::catch_unwind(|| mpcgen::prepare(&source, name));
        let err = match outcome {
            Err(_) => panic!("{name}: mpcgen panicked"),
            Ok(Ok(_)) => panic!("{name}: accepted, but it should fail with {expected:?}"),
            Ok(Err(e)) => e,
        };
        let headlines: Vec<String> = err.diagnostics().iter().map(|d| d.headline()).collect();
        assert_eq!(headlines, expected, "{name}");
        // The rendering shows the offending line with a caret under the value.
        let rendered = err.to_string();
        for d in err.diagnostics() {
            let l = &d.location;
            assert!(l.line > 0, "{name}: diagnostic without a location");
            let line_text = source.lines().nth(l.line - 1).unwrap();
            assert!(
                rendered.contains(&format!("{} | {line_text}", l.line)),
                "{name}:\n{rendered}"
            );
            assert!(
                rendered.contains(&"^".repeat(l.width)),
                "{name}:\n{rendered}"
            );
        }
    }
}

/// A model past the state limit is refused at `model.A` before anything is built from it (a
/// 401-state file is too large to keep as a fixture).
#[test]
fn a_model_past_the_state_limit_is_refused_at_its_key() {
    let nx = mpcgen::validate::MAX_STATES + 1;
    let row = |i: usize| {
        let cells: Vec<&str> = (0..nx)
            .map(|j| if i == j { "1.0" } else { "0.0" })
            .collect();
        format!("[{}]", cells.join(", "))
    };
    let a: Vec<String> = (0..nx).map(row).collect();
    let b: Vec<&str> = (0..nx).map(|_| "[1.0]").collect();
    let source = format!(
        "horizon = 10\n[model]\nA = [{}]\nB = [{}]\n[cost]\nQ = [{}]\nR = [1.0]\n",
        a.join(", "),
        b.join(", "),
        vec!["1.0"; nx].join(", ")
    );
    let err = mpcgen::prepare(&source, "big.toml").unwrap_err();
    let headlines: Vec<String> = err.diagnostics().iter().map(|d| d.headline()).collect();
    assert_eq!(
        headlines,
        ["big.toml:3:5: model.A has 401 states, more than the limit of 400"]
    );
}

/// One mistake repeated on every number of a 200 kB line: the first problems are shown, the
/// rest counted, and every excerpt cropped (the report once grew with the square of the line).
#[test]
fn a_mistake_repeated_forty_thousand_times_is_reported_briefly() {
    let nans = vec!["nan"; 40_000].join(", ");
    let source = format!(
        "horizon = 10\n[model]\nA = [[1.0, 0.1], [0.0, 1.0]]\nB = [[0.0], [0.1]]\n\
         [cost]\nQ = [{nans}]\nR = [0.1]\n"
    );
    let err = mpcgen::prepare(&source, "nans.toml").unwrap_err();
    assert_eq!(err.diagnostics().len(), mpcgen::error::MAX_SHOWN);
    assert_eq!(err.omitted(), 40_000 - mpcgen::error::MAX_SHOWN);
    assert_eq!(
        err.diagnostics()[0].headline(),
        "nans.toml:6:6: cost.Q[0] is NaN; weights must be finite"
    );
    let rendered = err.to_string();
    assert!(rendered.ends_with("and 39,980 more; 40,000 problems found"));
    assert!(rendered.len() < 10_000, "{} bytes", rendered.len());
}

/// An `E` of 20,000 rows over 200 stages passed `check` with 4,000,400 rows and a 192 MB
/// `Solver`, and `emit` took 47 s and 7.4 GB. Rows are limited like states and variables, at
/// the key that makes most of them.
#[test]
fn too_many_rows_are_refused_at_their_key() {
    let limit = mpcgen::validate::MAX_ROWS;
    let outputs = |ne: usize| {
        format!(
            "horizon = 200\n[model]\nA = [[1.0]]\nB = [[1.0]]\n[cost]\nQ = [1.0]\nR = [1.0]\n\
             [constraints]\nu_min = [-1.0]\nu_max = [1.0]\nE = [{}]\ne_max = [{}]\n",
            vec!["[1.0]"; ne].join(", "),
            vec!["5.0"; ne].join(", ")
        )
    };
    // 100 rows per stage: exactly the limit.
    let at_limit = outputs(99);
    let spec = mpcgen::spec::parse(&at_limit, "e.toml").unwrap();
    assert!(mpcgen::validate::validate(&spec, &at_limit, "e.toml").is_ok());
    let err = mpcgen::prepare(&outputs(20_000), "e.toml").unwrap_err();
    let headlines: Vec<String> = err.diagnostics().iter().map(|d| d.headline()).collect();
    assert_eq!(
        headlines,
        [format!(
            "e.toml:11:5: 4000200 constraint rows over the horizon of 200 (20001 per stage: 1 \
             input, 0 state, 0 rate and 20000 output rows), more than the limit of {limit}"
        )]
    );
    // State rows past the limit are blamed on the horizon.
    let nx = 400;
    let a: Vec<String> = (0..nx)
        .map(|i| {
            let cells: Vec<&str> = (0..nx)
                .map(|j| if i == j { "0.5" } else { "0.0" })
                .collect();
            format!("[{}]", cells.join(", "))
        })
        .collect();
    let states = format!(
        "horizon = 51\n[model]\nA = [{}]\nB = [{}]\n[cost]\nQ = [{}]\nR = [1.0]\n\
         [constraints]\nx_min = [{}]\n",
        a.join(", "),
        vec!["[1.0]"; nx].join(", "),
        vec!["1.0"; nx].join(", "),
        vec!["-1.0"; nx].join(", "),
    );
    let spec = mpcgen::spec::parse(&states, "x.toml").unwrap();
    let err = mpcgen::validate::validate(&spec, &states, "x.toml").unwrap_err();
    let headlines: Vec<String> = err.diagnostics().iter().map(|d| d.headline()).collect();
    assert_eq!(
        headlines,
        [format!(
            "x.toml:1:11: 20451 constraint rows over the horizon of 51 (401 per stage: 1 input, \
             400 state, 0 rate and 0 output rows), more than the limit of {limit}"
        )]
    );
}
