//! The printed table and the verdicts, with the paper's reported values beside ours.

use super::RunReport;

/// What the paper reports for a scenario (section IV), as text for the table.
pub fn paper_value(scenario: &str) -> &'static str {
    match scenario {
        "nominal" => "< 4.5 mm, < 0.3 deg",
        "reduced" => "tau <= 260 N, > 250 mm, ~8 deg",
        "payload" => "< 6 mm, < 0.14 deg",
        _ => "-",
    }
}

/// The results table, one row per run.
pub fn table(reports: &[RunReport]) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "{:<9} {:<15} {:>9} {:>9} {:>9} {:>9} {:>9} {:>15} {:>15} {:>6} {:>8} {:>8}  {}\n",
        "scenario",
        "control",
        "max e mm",
        "rms e mm",
        "max e deg",
        "est e mm",
        "est deg",
        "cmd tau N",
        "meas tau N",
        "viol",
        "t50 us",
        "t99 us",
        "paper"
    ));
    for r in reports {
        let (e_mm, e_deg) = match (
            r.max_translation_error_after_payload_mm,
            r.max_orientation_error_after_payload_deg,
        ) {
            (Some(t), Some(o)) => (format!("{t:.2}*"), format!("{o:.3}*")),
            _ => (
                format!("{:.2}", r.max_translation_error_mm),
                format!("{:.3}", r.max_orientation_error_deg),
            ),
        };
        let (est_mm, est_deg) = match (
            r.estimated_max_translation_error_after_payload_mm,
            r.estimated_max_orientation_error_after_payload_deg,
        ) {
            (Some(t), Some(o)) => (format!("{t:.2}*"), format!("{o:.3}*")),
            _ => (
                format!("{:.2}", r.estimated_max_translation_error_mm),
                format!("{:.3}", r.estimated_max_orientation_error_deg),
            ),
        };
        out.push_str(&format!(
            "{:<9} {:<15} {:>9} {:>9.2} {:>9} {:>9} {:>9} {:>15} {:>15} {:>6} {:>8.1} {:>8.1}  {}\n",
            r.scenario,
            r.controller,
            e_mm,
            r.rms_translation_error_mm,
            e_deg,
            est_mm,
            est_deg,
            format!("{:.1}..{:.1}", r.commanded_tension_min, r.commanded_tension_max),
            format!("{:.1}..{:.1}", r.measured_tension_min, r.measured_tension_max),
            r.limit_violations,
            r.controller_time_median_us,
            r.controller_time_p99_us,
            paper_value(&r.scenario)
        ));
    }
    if reports.iter().any(|r| r.max_translation_error_after_payload_mm.is_some()) {
        out.push_str("* payload runs: errors after the payload is added\n");
    }
    out.push_str("errors: true plant pose against desired; est: pose estimated from the encoders (what the paper measured)\n");
    out
}

fn find<'a>(reports: &'a [RunReport], scenario: &str, controller: &str) -> Option<&'a RunReport> {
    reports.iter().find(|r| r.scenario == scenario && r.controller == controller)
}

/// One honest line per scenario: what was reproduced and what was not.
pub fn verdicts(reports: &[RunReport]) -> Vec<String> {
    let mut lines = Vec::new();
    let mut scenarios: Vec<&str> = reports.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.dedup();
    for s in scenarios {
        let mpc = find(reports, s, "mpc");
        let base = find(reports, s, "baseline");
        let line = match (s, mpc) {
            ("nominal", Some(m)) => {
                let ok = m.max_translation_error_mm < 4.5 && m.max_orientation_error_deg < 0.3;
                format!(
                    "nominal: {} - MPC max error {:.2} mm / {:.3} deg (estimated {:.2} mm / {:.3} deg) against the paper's < 4.5 mm / < 0.3 deg; {} commanded tensions outside [{:.0}, {:.0}] N{}",
                    if ok { "REPRODUCED" } else { "NOT reproduced" },
                    m.max_translation_error_mm,
                    m.max_orientation_error_deg,
                    m.estimated_max_translation_error_mm,
                    m.estimated_max_orientation_error_deg,
                    m.limit_violations,
                    m.tension_min_limit,
                    m.tension_max_limit,
                    base.map_or(String::new(), |b| format!(
                        "; baseline {:.2} mm / {:.3} deg",
                        b.max_translation_error_mm, b.max_orientation_error_deg
                    ))
                )
            }
            ("reduced", Some(m)) => {
                let within = m.limit_violations == 0
                    && m.commanded_tension_max <= m.tension_max_limit + 1e-9;
                let left = m.max_translation_error_mm > 100.0;
                let base_text = base.map_or(String::new(), |b| {
                    format!(
                        "; baseline: {} steps outside the limits, commanded up to {:.1} N, lost up to {:.0} N of its requested wrench, error {:.0} mm / {:.1} deg{}",
                        b.limit_violations,
                        b.commanded_tension_max,
                        b.max_wrench_error,
                        b.max_translation_error_mm,
                        b.max_orientation_error_deg,
                        if b.limit_violations > 0 || b.max_wrench_error > 1.0 {
                            " - it cannot respect the limit and keep its wrench, as the paper says"
                        } else {
                            ""
                        }
                    )
                });
                format!(
                    "reduced: {} - MPC tensions {} {:.0} N (max commanded {:.1} N, measured {:.1} N), platform left the path by {:.0} mm (paper > 250 mm) with {:.2} deg (paper ~8 deg){}",
                    if within && left {
                        "REPRODUCED (limits kept, path left)"
                    } else {
                        "NOT reproduced"
                    },
                    if within { "never above" } else { "EXCEEDED" },
                    m.tension_max_limit,
                    m.commanded_tension_max,
                    m.measured_tension_max,
                    m.max_translation_error_mm,
                    m.max_orientation_error_deg,
                    base_text
                )
            }
            ("payload", Some(m)) => {
                let t = m.max_translation_error_after_payload_mm.unwrap_or(f64::NAN);
                let o = m.max_orientation_error_after_payload_deg.unwrap_or(f64::NAN);
                let ok = t < 6.0 && o < 0.14;
                // The payload is a disturbance the plain MPC does not model: the offset-free
                // option is the answer to it, so its figure belongs on the same line.
                let offset_free = find(reports, s, "mpc-offset-free").map_or(String::new(), |f| {
                    let t = f.max_translation_error_after_payload_mm.unwrap_or(f64::NAN);
                    let o = f.max_orientation_error_after_payload_deg.unwrap_or(f64::NAN);
                    format!(
                        "; mpc-offset-free {} with {t:.2} mm / {o:.3} deg",
                        if t < 6.0 && o < 0.14 { "REPRODUCES it" } else { "does NOT" }
                    )
                });
                format!(
                    "payload: {} - after the 11.5 kg payload, MPC max error {:.2} mm / {:.3} deg (estimated {:.2} mm / {:.3} deg) against the paper's < 6 mm / < 0.14 deg{}",
                    if ok { "REPRODUCED" } else { "NOT reproduced" },
                    t,
                    o,
                    m.estimated_max_translation_error_after_payload_mm.unwrap_or(f64::NAN),
                    m.estimated_max_orientation_error_after_payload_deg.unwrap_or(f64::NAN),
                    offset_free,
                )
            }
            (other, Some(m)) => format!(
                "{other}: MPC max error {:.2} mm / {:.3} deg, {} limit violations (no paper value)",
                m.max_translation_error_mm, m.max_orientation_error_deg, m.limit_violations
            ),
            (other, None) => format!("{other}: MPC not run, no verdict"),
        };
        lines.push(line);
    }
    lines
}
