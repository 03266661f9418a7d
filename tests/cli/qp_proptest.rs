//! The `cdpr qp` problem parser on hostile text (issue 17): random byte strings and random
//! mutations of a valid problem give JSON output or a typed error, never a panic.

use std::path::Path;

use proptest::prelude::*;

const PROBLEM: &str = r#"{"H": [[2.0, 0.5], [0.5, 1.0]], "d": [1.0, -1.0], "lo": [0.0, null],
"hi": [1.0, 1.0], "A": [[1.0, 1.0]], "b": [0.5]}"#;

/// Pieces that steer a mutation towards JSON's and the problem's special cases.
const TOKENS: &[&str] = &[
    "[",
    "]",
    "{",
    "}",
    ":",
    ",",
    "\"",
    "null",
    "true",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-",
    "[[1.0]]",
    "\"H\"",
    "\"A\": [[0, 0]]",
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

fn acceptable(text: &str) -> Result<(), TestCaseError> {
    match cdpr::cli::qp::run_text(text, Path::new("fuzz.json")) {
        Ok(out) => {
            let v: serde_json::Value = serde_json::from_str(&out).expect("the answer is JSON");
            prop_assert!(v.get("status").is_some(), "{}", out);
        }
        Err(e) => prop_assert!(cdpr::cli::report(&e).to_string().contains("fuzz.json")),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_bytes_are_errors(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        acceptable(&String::from_utf8_lossy(&bytes))?;
    }

    #[test]
    fn mutated_problems_solve_or_fail_cleanly(
        edits in prop::collection::vec((0.0..1.0, 0usize..40, any::<bool>()), 1..6),
    ) {
        acceptable(&mutate(PROBLEM, &edits))?;
    }
}

#[test]
fn the_seed_problem_solves() {
    let out = cdpr::cli::qp::run_text(PROBLEM, Path::new("seed.json")).unwrap();
    assert!(out.contains("\"optimal\""), "{out}");
}
