//! The three front ends refuse the same `[robust]` tables: `Scenario::parse` (the same code in
//! the lean library, `cargo test -p runtime --no-default-features --test robust_table`, and in
//! the full one) and `xynr check`, each naming the field. Python's `Scenario.from_toml` gets the
//! same cases in python/tests/test_robust_table.py.

use runtime::app::Scenario;

const BASE: &str = include_str!("../../scenarios/paper-tracking-gravity.toml");
const CASES: &str = include_str!("data/bad_robust_tables.toml");

/// (table body, field the error names) of every case.
fn cases() -> Vec<(String, String)> {
    let doc: toml::Table = CASES.parse().unwrap();
    let cases = doc["case"].as_array().unwrap();
    assert!(cases.len() >= 10, "the case list is read");
    cases
        .iter()
        .map(|c| {
            let s = |k: &str| c[k].as_str().unwrap().to_string();
            (s("table"), s("field"))
        })
        .collect()
}

fn with_robust(table: &str) -> String {
    format!("{BASE}\n[robust]\n{table}\n")
}

#[test]
fn the_library_refuses_every_bad_robust_table_naming_its_field() {
    // a good table parses, so the refusals below are the tables' own
    Scenario::parse("good", &with_robust("threshold = 0.02\npoints = 7\nquick_points = 3")).unwrap();
    for (table, field) in cases() {
        let e = Scenario::parse("t", &with_robust(&table)).unwrap_err();
        let m = e.to_string();
        assert!(
            matches!(&e, runtime::XynrError::Input(runtime::InputError::InvalidParameter { field: f, .. }) if *f == field),
            "{table}: {m}"
        );
        assert!(m.contains(&field), "{table}: {m}");
    }
}

#[cfg(feature = "cli")]
#[test]
fn xynr_check_refuses_every_bad_robust_table_naming_its_field() {
    let dir = tempfile::tempdir().unwrap();
    for (k, (table, field)) in cases().into_iter().enumerate() {
        let file = dir.path().join(format!("case{k}.toml"));
        std::fs::write(&file, with_robust(&table)).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_xynr"))
            .arg("check")
            .arg(&file)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{table}: accepted");
        assert!(err.contains(&field), "{table}: {err}");
    }
}
