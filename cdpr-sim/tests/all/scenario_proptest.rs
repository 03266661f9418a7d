//! The scenario parser on hostile text (issue 17): random byte strings and random
//! mutations of the documented example give a scenario that passes its checks or a
//! typed error, never a panic.

use std::path::Path;

use cdpr_sim::scenario::{Scenario, ScenarioError};
use proptest::prelude::*;

use crate::scenario::DOC_EXAMPLE;

/// Pieces that steer a mutation towards TOML's and the scenario's special cases.
const TOKENS: &[&str] = &[
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    "\"",
    "\n",
    "#",
    "-",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "0",
    "-5",
    "1e300",
    "0x",
    "[[faults]]",
    "[[segments]]",
    "kind = \"drive_fault\"",
    "\u{0}",
];

/// Applies `edits`: each deletes `len` bytes at a fraction `at` of the text, or inserts
/// the token `len` there.
fn mutate(text: &str, edits: &[(f64, usize, bool)]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(at, len, delete) in edits {
        let i = ((at * bytes.len() as f64) as usize).min(bytes.len());
        if delete {
            bytes.drain(i..(i + len).min(bytes.len()));
        } else {
            bytes.splice(i..i, TOKENS[len % TOKENS.len()].bytes());
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn acceptable(result: Result<Scenario, ScenarioError>) -> Result<(), TestCaseError> {
    match result {
        Ok(s) => prop_assert!(s.check().is_ok()),
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_bytes_are_errors(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        acceptable(Scenario::from_toml_str(&text, Path::new("fuzz.toml")))?;
    }

    #[test]
    fn mutated_scenarios_load_or_fail_cleanly(
        edits in prop::collection::vec((0.0..1.0, 0usize..40, any::<bool>()), 1..8),
    ) {
        let text = mutate(DOC_EXAMPLE, &edits);
        acceptable(Scenario::from_toml_str(&text, Path::new("fuzz.toml")))?;
    }
}

#[test]
fn the_example_parses() {
    Scenario::from_toml_str(DOC_EXAMPLE, Path::new("example.toml")).unwrap();
}
