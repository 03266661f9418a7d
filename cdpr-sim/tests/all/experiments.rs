//! The paper's three experiments (`--quick` versions) and tension-limit compliance over
//! random scenarios, on the simulated HRPCable.

use cdpr_hw::RunSummary;
use cdpr_model::presets;
use cdpr_sim::Scenario;
use cdpr_sim::experiments::{ControllerKind, ExperimentSettings, RunReport, run_fixed};
use proptest::prelude::*;

/// A `--quick` run of a built-in scenario on HRPCable.
fn quick_run(scenario: Scenario, controller: ControllerKind) -> (RunReport, RunSummary<6, 8>) {
    let options = ExperimentSettings::default().quick(true);
    run_fixed::<6, 8>(&presets::hrpcable(), &scenario, controller, &options).unwrap()
}

/// The true tensions (what the plant's cables carry) of a run, lowest and highest.
fn true_tension_range(summary: &RunSummary<6, 8>) -> (f64, f64) {
    summary
        .records
        .iter()
        .flat_map(|r| r.true_tensions.iter().copied())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// Issue 15's targets on the quick nominal run: `mpc` and `mpc-offset-free` within 1 mm
/// and 0.1 deg, the baseline within 2 mm without a trip, and the true tensions of every
/// MPC run within the limits +- 10 N.
#[test]
fn nominal_quick_meets_the_tracking_targets() {
    for kind in [ControllerKind::Mpc, ControllerKind::MpcOffsetFree] {
        let (r, summary) = quick_run(Scenario::nominal(), kind);
        assert!(
            r.max_translation_error_mm <= 1.0,
            "{}: {} mm",
            r.controller,
            r.max_translation_error_mm
        );
        assert!(
            r.max_orientation_error_deg <= 0.1,
            "{}: {} deg",
            r.controller,
            r.max_orientation_error_deg
        );
        let (lo, hi) = true_tension_range(&summary);
        assert!(lo >= 90.0 && hi <= 410.0, "{}: true tensions {lo}..{hi} N", r.controller);
        assert!(r.supervisor_trip.is_none());
    }
    let (b, _) = quick_run(Scenario::nominal(), ControllerKind::Baseline);
    assert!(b.max_translation_error_mm <= 2.0, "baseline: {} mm", b.max_translation_error_mm);
    assert!(b.supervisor_trip.is_none(), "{:?}", b.supervisor_trip);
}

#[test]
fn nominal_quick_meets_the_papers_bounds() {
    let (r, _) = quick_run(Scenario::nominal(), ControllerKind::Mpc);
    assert!(
        r.max_translation_error_mm < 4.5,
        "max translation error {} mm",
        r.max_translation_error_mm
    );
    assert!(
        r.max_orientation_error_deg < 0.3,
        "max orientation error {} deg",
        r.max_orientation_error_deg
    );
    assert_eq!(r.limit_violations, 0);
    assert!(r.simulated_s >= 9.99, "quick nominal covers P1 -> P2 and its dwell");
}

#[test]
fn reduced_quick_keeps_260_n_and_leaves_the_path() {
    let (r, summary) = quick_run(Scenario::reduced(), ControllerKind::Mpc);
    assert_eq!(r.tension_max_limit, 260.0);
    for rec in &summary.records {
        for &t in rec.commanded_tensions.iter() {
            assert!((100.0 - 1e-9..=260.0 + 1e-9).contains(&t), "tension {t} at {} s", rec.time);
        }
    }
    assert_eq!(r.limit_violations, 0);
    assert!(r.commanded_tension_max <= 260.0 + 1e-9);
    assert!(
        r.max_translation_error_mm > 100.0,
        "the platform must leave the path: {} mm",
        r.max_translation_error_mm
    );
}

#[test]
fn payload_quick_orientation_within_the_papers_bound() {
    let (r, _) = quick_run(Scenario::payload(), ControllerKind::Mpc);
    let o = r
        .max_orientation_error_after_payload_deg
        .expect("payload runs report after-payload errors");
    assert!(o < 0.14, "orientation error after the payload {o} deg");
    assert_eq!(r.limit_violations, 0);
}

/// The offset-free MPC meets the paper's payload bound, and issue 15's tighter 4 mm /
/// 0.14 deg. (Plain `mpc` has no integral action: the 11.5 kg it does not know leave a
/// steady offset, 6.9 mm on the full run, reported as it is.)
#[test]
fn payload_quick_offset_free_meets_the_target() {
    let (r, _) = quick_run(Scenario::payload(), ControllerKind::MpcOffsetFree);
    let t = r.max_translation_error_after_payload_mm.unwrap();
    let o = r.max_orientation_error_after_payload_deg.unwrap();
    assert!(t <= 4.0, "translation error after the payload {t} mm");
    assert!(o <= 0.14, "orientation error after the payload {o} deg");
    assert_eq!(r.limit_violations, 0);
}

/// Every MPC variant keeps its commands within 260 N on the reduced run, and the true
/// tensions of `mpc` and `mpc-offset-free` stay within the limits +- 10 N (issue 15; the
/// paper's cost, `mpc-paper`, is reported as it is).
#[test]
fn reduced_quick_every_mpc_keeps_260_n() {
    for kind in [ControllerKind::Mpc, ControllerKind::MpcPaper, ControllerKind::MpcOffsetFree] {
        let (r, summary) = quick_run(Scenario::reduced(), kind);
        assert!(
            r.commanded_tension_max <= 260.0 + 1e-9,
            "{}: {}",
            r.controller,
            r.commanded_tension_max
        );
        assert_eq!(r.limit_violations, 0);
        let (lo, hi) = true_tension_range(&summary);
        assert_eq!((r.true_tension_min, r.true_tension_max), (Some(lo), Some(hi)));
        eprintln!("{}: true tensions {lo:.2}..{hi:.2} N", r.controller);
        if kind != ControllerKind::MpcPaper {
            assert!(lo >= 90.0 && hi <= 270.0, "{}: true tensions {lo}..{hi} N", r.controller);
        }
    }
}

/// Issue 15's smoothness target on the reduced `mpc` run: the commanded tensions' total
/// variation at most 60 % of the 672 N/s of the paper's cost before the change.
#[test]
fn reduced_quick_commands_vary_less() {
    let (r, _) = quick_run(Scenario::reduced(), ControllerKind::Mpc);
    assert!(
        r.tension_total_variation_n_per_s <= 0.6 * 672.0,
        "{}",
        r.tension_total_variation_n_per_s
    );
}

#[test]
fn baseline_on_the_reduced_scenario_loses_its_wrench() {
    let (b, _) = quick_run(Scenario::reduced(), ControllerKind::Baseline);
    let (m, _) = quick_run(Scenario::reduced(), ControllerKind::Mpc);
    // Clamped into [100, 260] N, the baseline cannot produce the wrench it asks for.
    assert!(b.commanded_tension_max <= 260.0 + 1e-9);
    assert!(b.max_wrench_error > 1.0, "requested wrench lost: {} N", b.max_wrench_error);
    assert_eq!(m.max_wrench_error, 0.0, "the MPC asks for no wrench");
    // And it pays for it: the MPC keeps the platform closer to the path and upright.
    assert!(b.max_orientation_error_deg > m.max_orientation_error_deg);
}

#[cfg(feature = "formats")]
#[test]
fn scenario_files_round_trip_and_reject_bad_numbers() {
    let s = Scenario::payload();
    let text = toml::to_string(&s).unwrap();
    let dir = std::env::temp_dir().join(format!("cdpr-scenario-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("payload.toml");
    std::fs::write(&path, &text).unwrap();
    assert_eq!(Scenario::load(&path).unwrap(), s);
    std::fs::write(&path, text.replace("tension_max = 400.0", "tension_max = 50.0")).unwrap();
    let err = Scenario::load(&path).unwrap_err();
    let cdpr_sim::scenario::ScenarioError::Invalid { source, .. } = &err else { panic!("{err:?}") };
    assert!(source.to_string().contains("tension_min < tension_max"), "{source}");
    let unknown = Scenario::from_spec("no-such-scenario").unwrap_err();
    assert!(unknown.to_string().contains("unknown scenario"), "{unknown}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn short_scenario(target: [f64; 3], limits: (f64, f64)) -> Scenario {
    Scenario {
        format: 1,
        name: "random".into(),
        tension_min: Some(limits.0),
        tension_max: Some(limits.1),
        start: vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        initial_dwell: 0.2,
        segments: vec![cdpr_sim::scenario::Segment {
            to: vec![target[0], target[1], target[2], 0.0, 0.0, 0.0],
            duration: 1.0,
            dwell: 0.3,
        }],
        payloads: vec![],
        faults: vec![],
        quick_end: None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// Random targets inside and far outside the workspace, random limits (the start must
    /// stay feasible: tau_max >= 200 N), random noise seeds: every commanded tension of
    /// every step is within the limits.
    #[test]
    fn commanded_tensions_stay_within_the_limits(
        x in -3.0f64..3.0, y in -1.5f64..1.5, z in 0.3f64..2.8,
        tau_min in 50.0f64..120.0, tau_max in 200.0f64..450.0, seed in 0u64..1000,
    ) {
        let scenario = short_scenario([x, y, z], (tau_min, tau_max));
        let options = ExperimentSettings::default().seed(seed);
        // Issue 16: the plant stops the run when a true tension passes ten times the
        // limit; no run may, the safe stop after a trip included.
        let (r, summary) = run_fixed::<6, 8>(&presets::hrpcable(), &scenario, ControllerKind::Mpc, &options)
            .unwrap_or_else(|e| panic!("{e}"));
        for rec in &summary.records {
            for &t in rec.commanded_tensions.iter() {
                prop_assert!((tau_min - 1e-9..=tau_max + 1e-9).contains(&t), "tension {} at {} s", t, rec.time);
            }
        }
        prop_assert_eq!(r.limit_violations, 0);
    }
}
