//! `cdpr qp --input problem.json`: solve a QP given as JSON, print JSON.
//!
//! Input: `{"H": [[..], ..], "d": [..], "lo": [..], "hi": [..]}` with optional
//! `"A"` (rows) and `"b"` for equalities; `null` is an infinite bound.
//! Output: `{"x": [..], "status": "optimal|max_iterations|infeasible",
//! "iterations": k, "active": [indices], "multipliers": [..],
//! "kkt": {"stationarity": r, "feasibility": r, "complementarity": r}}`.
//! An infeasible problem is an answer (`Ok`); bad input is a [`CliError`] naming the
//! file and the field at fault (the caller exits with code 2).

use std::path::Path;

use cdpr_qp::{BoxQp, EqualityQp, Solution};
use serde_json::{Value, json};

use super::{CliError, CliResult};

/// A fault in the problem file `input`.
fn bad(input: &Path, reason: impl Into<String>) -> CliError {
    CliError::Input { path: input.to_path_buf(), reason: reason.into() }
}

/// Reads the problem at `input` (a regular file of at most
/// [`MAX_INPUT_BYTES`](cdpr_model::limits::MAX_INPUT_BYTES)), solves it, and returns the
/// result as JSON text.
///
/// # Errors
/// Unreadable file, invalid JSON, missing or mistyped fields, non-square `H`,
/// mismatched sizes, `lo > hi`, non-finite numbers, asymmetric or not
/// positive definite `H`, rank-deficient `A`.
pub fn run(input: &Path) -> CliResult {
    let limit = cdpr_model::limits::MAX_INPUT_BYTES;
    let text = cdpr_model::limits::read_input_file(input, limit)
        .map_err(|source| CliError::Io { path: input.to_path_buf(), action: "read", source })?;
    run_text(&text, input)
}

/// Solves the problem in `text`, the content of the file `input` (named in errors), and
/// returns the result as JSON text.
///
/// # Errors
/// As [`run`], but for reading the file.
pub fn run_text(text: &str, input: &Path) -> CliResult {
    let v: Value = serde_json::from_str(text)
        .map_err(|source| CliError::Json { path: input.to_path_buf(), source })?;
    let obj = v.as_object().ok_or_else(|| bad(input, "the problem must be a JSON object"))?;

    let h_rows =
        matrix(input, obj.get("H"), "H")?.ok_or_else(|| bad(input, "missing field `H`"))?;
    let n = h_rows.len();
    if n == 0 {
        return Err(bad(input, "`H` is empty"));
    }
    for (i, row) in h_rows.iter().enumerate() {
        if row.len() != n {
            return Err(bad(
                input,
                format!("`H` is not square: row {i} has {} entries, expected {n}", row.len()),
            ));
        }
    }
    let mut h = vec![0.0; n * n];
    for (i, row) in h_rows.iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            h[j * n + i] = x;
        }
    }
    let d =
        vector(input, obj.get("d"), "d", false)?.ok_or_else(|| bad(input, "missing field `d`"))?;
    let lo =
        vector(input, obj.get("lo"), "lo", true)?.unwrap_or_else(|| vec![f64::NEG_INFINITY; n]);
    let hi = vector(input, obj.get("hi"), "hi", true)?.unwrap_or_else(|| vec![f64::INFINITY; n]);
    let lo: Vec<f64> =
        lo.into_iter().map(|x| if x.is_nan() { f64::NEG_INFINITY } else { x }).collect();
    let hi: Vec<f64> = hi.into_iter().map(|x| if x.is_nan() { f64::INFINITY } else { x }).collect();
    for (name, len) in [("d", d.len()), ("lo", lo.len()), ("hi", hi.len())] {
        if len != n {
            return Err(bad(input, format!("`{name}` has {len} entries, but `H` is {n} x {n}")));
        }
    }
    for i in 0..n {
        if lo[i] > hi[i] {
            return Err(bad(input, format!("`lo[{i}]` = {} > `hi[{i}]` = {}", lo[i], hi[i])));
        }
    }
    let a_rows = matrix(input, obj.get("A"), "A")?;
    let b = vector(input, obj.get("b"), "b", false)?;
    let (a, b) = match (a_rows, b) {
        (None, None) => (Vec::new(), Vec::new()),
        (Some(_), None) => return Err(bad(input, "`A` given without `b`")),
        (None, Some(_)) => return Err(bad(input, "`b` given without `A`")),
        (Some(rows), Some(b)) => {
            if rows.len() != b.len() {
                let reason = format!("`A` has {} rows but `b` has {} entries", rows.len(), b.len());
                return Err(bad(input, reason));
            }
            let p = rows.len();
            let mut a = vec![0.0; p * n];
            for (k, row) in rows.iter().enumerate() {
                if row.len() != n {
                    let reason = format!("`A` row {k} has {} entries, expected {n}", row.len());
                    return Err(bad(input, reason));
                }
                for (j, &x) in row.iter().enumerate() {
                    a[j * p + k] = x;
                }
            }
            (a, b)
        }
    };

    // The solver's refusals are about the file's numbers: they name the file too.
    let in_file = |e: cdpr_qp::QpError| bad(input, e.to_string());
    cdpr_qp::check_symmetric(&h, n).map_err(in_file)?;
    let mut chol = h.clone();
    cdpr_qp::cholesky_in_place(&mut chol, n, n).map_err(in_file)?;

    let p = b.len();
    if p == 0 {
        let mut qp = BoxQp::new(n);
        let sol = qp.solve(&h, &d, &lo, &hi, cdpr_qp::WarmStart::Cold).map_err(in_file)?;
        report(input, sol)
    } else {
        let mut qp = EqualityQp::new(n, p);
        let sol = qp.solve(&h, &d, &a, &b, &lo, &hi, cdpr_qp::WarmStart::Cold).map_err(in_file)?;
        report(input, sol)
    }
}

/// The answer as JSON, after checking that every number of it is finite: a problem that
/// is valid but badly scaled (`H = 1e-300`, `d = 1e10`) can overflow to `x = inf`, which
/// is no solution, and JSON would print it as `null`.
fn report(input: &Path, sol: &Solution) -> CliResult {
    let k = sol.kkt();
    let kkt = [k.stationarity, k.feasibility, k.complementarity, k.dual_sign];
    for (field, values) in [("x", sol.x()), ("multipliers", sol.multipliers()), ("kkt", &kkt)] {
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            let reason = format!(
                "the solution overflows: `{field}[{i}]` = {v} (scale H and d so that x is finite)"
            );
            return Err(bad(input, reason));
        }
    }
    let v = json!({
        "x": sol.x(),
        "status": sol.status().as_str(),
        "iterations": sol.iterations(),
        "active": sol.active_indices().collect::<Vec<_>>(),
        "multipliers": sol.multipliers(),
        "kkt": {
            "stationarity": k.stationarity,
            "feasibility": k.feasibility,
            "complementarity": k.complementarity,
            "dual_sign": k.dual_sign,
        },
    });
    Ok(v.to_string())
}

/// A list of numbers; with `nullable`, `null` entries become NaN (mapped to
/// the open side's infinity by the caller).
fn vector(
    input: &Path,
    v: Option<&Value>,
    name: &str,
    nullable: bool,
) -> CliResult<Option<Vec<f64>>> {
    let Some(v) = v else { return Ok(None) };
    if v.is_null() {
        return Ok(None);
    }
    let arr =
        v.as_array().ok_or_else(|| bad(input, format!("`{name}` must be an array of numbers")))?;
    arr.iter()
        .enumerate()
        .map(|(i, x)| match x {
            Value::Null if nullable => Ok(f64::NAN),
            _ => number(x)
                .ok_or_else(|| bad(input, format!("`{name}[{i}]` = {x} is not a finite number"))),
        })
        .collect::<CliResult<Vec<_>>>()
        .map(Some)
}

fn matrix(input: &Path, v: Option<&Value>, name: &str) -> CliResult<Option<Vec<Vec<f64>>>> {
    let Some(v) = v else { return Ok(None) };
    if v.is_null() {
        return Ok(None);
    }
    let rows =
        v.as_array().ok_or_else(|| bad(input, format!("`{name}` must be an array of rows")))?;
    rows.iter()
        .enumerate()
        .map(|(i, row)| {
            let r = row
                .as_array()
                .ok_or_else(|| bad(input, format!("`{name}` row {i} must be an array")))?;
            r.iter()
                .enumerate()
                .map(|(j, x)| {
                    number(x).ok_or_else(|| {
                        bad(input, format!("`{name}[{i}][{j}]` = {x} is not a finite number"))
                    })
                })
                .collect()
        })
        .collect::<CliResult<Vec<_>>>()
        .map(Some)
}

fn number(x: &Value) -> Option<f64> {
    x.as_f64().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::run;
    use crate::cli::report;
    use serde_json::Value;

    /// The JSON answer, or the error as the binary prints it (with its causes).
    fn run_str(name: &str, text: &str) -> Result<Value, String> {
        let path =
            std::env::temp_dir().join(format!("cdpr-qp-cli-{}-{name}.json", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let r = run(&path);
        let _ = std::fs::remove_file(&path);
        r.map(|s| serde_json::from_str(&s).expect("output is JSON"))
            .map_err(|e| report(&e).to_string())
    }

    #[test]
    fn box_problem() {
        let v = run_str("box", r#"{"H":[[4,1],[1,2]],"d":[-8,-3],"lo":[0,null],"hi":[1.5,null]}"#)
            .unwrap();
        assert_eq!(v["status"], "optimal");
        assert_eq!(v["x"][0], 1.5);
        assert!((v["x"][1].as_f64().unwrap() - 0.75).abs() < 1e-15);
        assert_eq!(v["active"], serde_json::json!([0]));
        assert!(v["kkt"]["stationarity"].as_f64().unwrap() < 1e-14);
        assert!(v["iterations"].as_u64().is_some());
    }

    #[test]
    fn equality_and_infeasible() {
        let v = run_str(
            "eq",
            r#"{"H":[[1,0],[0,1]],"d":[0,0],"lo":[0,0],"hi":[1,1],"A":[[1,1]],"b":[1]}"#,
        )
        .unwrap();
        assert_eq!(v["status"], "optimal");
        assert!((v["x"][0].as_f64().unwrap() - 0.5).abs() < 1e-15);
        let v = run_str(
            "inf",
            r#"{"H":[[1,0],[0,1]],"d":[0,0],"lo":[0,0],"hi":[1,1],"A":[[1,1]],"b":[3]}"#,
        )
        .unwrap();
        assert_eq!(v["status"], "infeasible");
    }

    #[test]
    fn bad_inputs_name_the_fault() {
        let cases = [
            (r#"{"H":[[1,0]],"d":[0],"lo":[0],"hi":[1]}"#, "not square"),
            (r#"{"H":[[1,0],[0,1]],"d":[0],"lo":[0,0],"hi":[1,1]}"#, "`d`"),
            (r#"{"H":[[1,0],[0,1]],"d":[0,0],"lo":[2,0],"hi":[1,1]}"#, "lo[0]"),
            (r#"{"H":[[1,0],[0,1]],"d":[0,"x"],"lo":[0,0],"hi":[1,1]}"#, "d[1]"),
            (r#"{"H":[[1,2],[2,1]],"d":[0,0],"lo":[0,0],"hi":[1,1]}"#, "positive definite"),
            (r#"{"H":[[1,0.5],[0,1]],"d":[0,0],"lo":[0,0],"hi":[1,1]}"#, "symmetric"),
            (r#"{"H":[[1,0],[0,1]],"d":[0,0],"A":[[1,1]]}"#, "`b`"),
            (r#"{"H":[[1,0],[0,1]],"d":[0,1e999]}"#, "JSON"),
        ];
        for (k, (text, needle)) in cases.iter().enumerate() {
            let e = run_str(&format!("bad{k}"), text).unwrap_err();
            assert!(e.contains(needle), "case {k}: {e:?} should mention {needle:?}");
        }
        let missing = run(std::path::Path::new("/nonexistent/problem.json")).unwrap_err();
        let text = report(&missing).to_string();
        assert!(text.starts_with("error: /nonexistent/problem.json: cannot be read"), "{text}");
        assert!(text.contains("\ncaused by: "), "the system's reason follows: {text}");
    }
}
