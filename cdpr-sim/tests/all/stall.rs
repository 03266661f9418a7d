//! Controller stalls as a decorator: the wrapped controller is not called in a stall, the
//! runner holds the last command and counts the missed deadlines, and outside the stalls
//! the decorator is invisible.

use cdpr_hw::ConstantTensions;
use cdpr_kinematics::control::{ControlError, Controller, ControllerInput, ControllerOutput};
use cdpr_sim::{Fault, PlantSettings, SimulationSettings, StallingController, Timing, simulate};

use crate::common::*;

/// Counts its calls, and commands `after` from `switch` on.
struct Counting {
    inner: ConstantTensions<6, 8>,
    after: T,
    switch: f64,
    calls: Vec<f64>,
}

impl Controller<6, 8> for Counting {
    fn period(&self) -> f64 {
        0.01
    }
    fn reference_len(&self) -> usize {
        3
    }
    fn step(
        &mut self,
        input: &ControllerInput<'_, 6, 8>,
    ) -> Result<ControllerOutput<6, 8>, ControlError> {
        self.calls.push(input.time);
        if input.time >= self.switch - 1e-9 {
            self.inner.set_tensions(self.after);
        }
        self.inner.step(input)
    }
    fn safe_hold(&self) -> T {
        T::repeat(123.0)
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "counting"
    }
}

fn counting(switch: f64) -> Counting {
    let hold = hold_tensions(&start());
    Counting {
        inner: ConstantTensions::new(hold, 0.01),
        after: hold.add_scalar(5.0),
        switch,
        calls: Vec::new(),
    }
}

#[test]
fn a_stall_is_a_half_open_interval_of_sampling_instants() {
    let faults = [
        Fault::LoadPinLost { cable: 0, time: 0.0 },
        Fault::ControllerStall { time: 0.1, duration: 0.03 },
    ];
    let c = StallingController::new(counting(0.0), &faults);
    assert_eq!(c.stalls(), &[(0.1, 0.13)], "only the stall faults");
    // The instants as the runner computes them (tick * 1 ms), and rounded either way.
    for (tick, stalled) in [(90, false), (100, true), (110, true), (120, true), (130, false)] {
        let t = tick as f64 * 1e-3;
        for t in [t, t - 1e-13, t + 1e-13] {
            assert_eq!(c.stalled(t), stalled, "t = {t}");
        }
    }
    assert_eq!((c.period(), c.reference_len(), c.name()), (0.01, 3, "counting"));
    assert_eq!(c.safe_hold(), T::repeat(123.0));
}

#[test]
fn in_a_stall_the_controller_is_not_called_and_the_command_holds() {
    let run = |faults: Vec<Fault>| {
        let mut plant = PlantSettings::new(model(), start()).noise_free();
        plant.faults = faults;
        let sim = SimulationSettings::new(plant, 0.2).timing(Timing::Deterministic);
        // The new tensions come at 0.1 s, the first instant of the stall.
        let mut c = counting(0.1);
        let s = simulate(&sim, &Hover(start()), &mut c).unwrap();
        (s, c.calls)
    };
    let (plain, plain_calls) = run(vec![]);
    let (stalled, calls) = run(vec![Fault::ControllerStall { time: 0.1, duration: 0.02 }]);
    assert_eq!(plain_calls.len(), 21);
    let missing: Vec<f64> = plain_calls
        .iter()
        .copied()
        .filter(|t| !calls.iter().any(|c| (c - t).abs() < 1e-9))
        .collect();
    assert_eq!(missing.len(), 2);
    assert!((missing[0] - 0.1).abs() < 1e-9 && (missing[1] - 0.11).abs() < 1e-9, "{missing:?}");
    assert_eq!(stalled.controller_steps, plain.controller_steps - 2);
    assert_eq!(stalled.controller_time.steps, plain.controller_time.steps - 2);
    assert_eq!((stalled.timing.missed_deadlines, plain.timing.missed_deadlines), (2, 0));
    assert!(stalled.trip.is_none(), "two misses are tolerated: {:?}", stalled.trip);
    // The old command holds through the stall; the new one arrives at 0.12 s, not 0.1 s.
    let hold = hold_tensions(&start());
    let at = |s: &cdpr_hw::RunSummary<6, 8>, ms: usize| s.records[ms].desired_tensions;
    assert_eq!(at(&stalled, 115), hold);
    assert_eq!(at(&plain, 115), hold.add_scalar(5.0));
    assert_eq!(at(&stalled, 120), hold.add_scalar(5.0));
    assert!(!stalled.records[100].controller_update && plain.records[100].controller_update);
    // Before the stall the two runs are the same run.
    assert_eq!(stalled.records[..100], plain.records[..100]);
}
