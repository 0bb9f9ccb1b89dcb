//! Pins the scene parser against any input: for arbitrary bytes, and for the shipped scene
//! with a value, a line or a span of bytes changed, parsing and planning never panic, and
//! every refusal names the file and locates itself (a line:column or a key) with a reason.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use sim_core::{Scene, SceneError};
use std::path::Path;

const SUITCASE: &str = include_str!("../../../scenes/suitcase.toml");

/// Parse and plan, as `twin plan` does; a refusal must be located.
fn check(bytes: &[u8]) -> Result<(), TestCaseError> {
    let r = Scene::parse_bytes(Path::new("fuzz.toml"), bytes)
        .and_then(|s| sim_core::plan_scene_with_robot(&s).map(|_| ()));
    if let Err(e) = r {
        located(&e)?;
    }
    Ok(())
}

fn located(e: &SceneError) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(msg.starts_with("fuzz.toml"), "{msg}");
    prop_assert!(
        e.line_col.is_some() || e.key.is_some(),
        "an error with neither line nor key: {msg}"
    );
    prop_assert!(!e.reason.trim().is_empty(), "{msg}");
    if let Some((l, c)) = e.line_col {
        prop_assert!(l >= 1 && c >= 1, "{msg}");
    }
    Ok(())
}

/// Values a hostile or careless user might type where a number or string goes.
fn junk() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("-1.0".to_string()),
        Just("0".to_string()),
        Just("1e308".to_string()),
        Just("\"x\"".to_string()),
        Just("[]".to_string()),
        Just("[1.0]".to_string()),
        Just("{}".to_string()),
        Just("true".to_string()),
        Just("".to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        "[ -~]{0,12}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic_and_errors_are_located(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        check(&bytes)?;
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,400}") {
        check(text.as_bytes())?;
    }

}

// Mutants of the suitcase mostly parse, and then plan and check the arm (~0.1 s each).
proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn a_value_of_the_suitcase_replaced_is_accepted_or_located(line in 0usize..200, value in junk()) {
        let lines: Vec<&str> = SUITCASE.lines().collect();
        let i = line % lines.len();
        let edited: Vec<String> = lines
            .iter()
            .enumerate()
            .map(|(k, l)| match (k == i, l.split_once('=')) {
                (true, Some((key, _))) if !l.trim_start().starts_with('#') => format!("{key}= {value}"),
                _ => (*l).to_string(),
            })
            .collect();
        check(edited.join("\n").as_bytes())?;
    }

    #[test]
    fn a_line_of_the_suitcase_dropped_or_doubled_is_accepted_or_located(line in 0usize..200, double in any::<bool>()) {
        let mut lines: Vec<&str> = SUITCASE.lines().collect();
        let i = line % lines.len();
        if double {
            lines.insert(i, lines[i]);
        } else {
            lines.remove(i);
        }
        check(lines.join("\n").as_bytes())?;
    }

    #[test]
    fn a_span_of_the_suitcase_overwritten_with_bytes_is_accepted_or_located(
        at in 0usize..6000,
        with in proptest::collection::vec(any::<u8>(), 1..12),
    ) {
        let mut bytes = SUITCASE.as_bytes().to_vec();
        let at = at % bytes.len();
        let end = (at + with.len()).min(bytes.len());
        bytes.splice(at..end, with);
        check(&bytes)?;
    }
}

#[test]
fn bad_utf8_is_located_at_its_first_bad_byte() {
    let mut bytes = b"name = \"x\"\nseed = 1\nab".to_vec();
    bytes.push(0xff);
    let e = Scene::parse_bytes(Path::new("fuzz.toml"), &bytes).unwrap_err();
    assert_eq!(e.line_col, Some((3, 3)), "{e}");
    assert!(e.reason.contains("not UTF-8"), "{e}");
    // And a good file is unchanged by the byte path.
    let a = Scene::parse_bytes(Path::new("s.toml"), SUITCASE.as_bytes()).unwrap();
    let b = Scene::parse(Path::new("s.toml"), SUITCASE).unwrap();
    assert_eq!(a.spec.name, b.spec.name);
}
