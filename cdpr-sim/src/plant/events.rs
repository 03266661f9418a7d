//! What happens to the plant during a run: payloads, external wrenches and faults, turned
//! at construction into one schedule of actions sorted by time.
//!
//! Everything an action needs is built with the schedule (a payload's robot, with its
//! mass, centre of mass and inertia combined), so that no action allocates during the run.

use cdpr_hw::HwError;
use cdpr_hw::error::{non_negative, positive};
use cdpr_model::Robot;
use nalgebra::{Matrix3, SVector, Vector3};

use crate::error::SimError;

/// A rigid payload fixed to the platform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// When it is added (s).
    pub time: f64,
    /// Its mass (kg).
    pub mass: f64,
    /// Its centre of mass relative to the platform reference point, platform frame (m).
    pub com: Vector3<f64>,
    /// Its inertia about its own centre of mass, platform frame (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// Something that happens to the plant (and not to the controller's model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantEvent<const N: usize> {
    /// A payload is added to the platform.
    Payload(Payload),
    /// An external wrench (base frame, at the reference point, pattern layout) acts on
    /// the platform during `[start, end)`.
    ExternalWrench {
        /// Start (s).
        start: f64,
        /// End (s).
        end: f64,
        /// The wrench (N, N m).
        wrench: SVector<f64, N>,
    },
}

/// An injected fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// The load pin of `cable` stops reporting valid values (wire break) from `time` on.
    LoadPinLost {
        /// 0-based cable index.
        cable: usize,
        /// When (s).
        time: f64,
    },
    /// The load pin of `cable` freezes at its last value from `time` on.
    LoadPinStuck {
        /// 0-based cable index.
        cable: usize,
        /// When (s).
        time: f64,
    },
    /// The encoder of `axis` reads `counts` off during `[time, time + duration)`.
    EncoderGlitch {
        /// 0-based axis index.
        axis: usize,
        /// When (s).
        time: f64,
        /// How long (s).
        duration: f64,
        /// The offset (counts).
        counts: i64,
    },
    /// `payout` metres of `cable` slip off the drum at `time` (the free length grows at
    /// once): the cable goes slack.
    CableSlack {
        /// 0-based cable index.
        cable: usize,
        /// When (s).
        time: f64,
        /// Slipped length (m).
        payout: f64,
    },
    /// The drive of `axis` faults at `time` with error `code` (it brakes to rest).
    DriveFault {
        /// 0-based axis index.
        axis: usize,
        /// When (s).
        time: f64,
        /// CiA-402 error code (0x603F).
        code: u16,
    },
    /// The outer controller produces no result during `[time, time + duration)`: every
    /// sampling instant in it is a missed deadline. Not a fault of the plant, which ignores
    /// it: [`simulate`](crate::simulate()) wraps the controller in a
    /// [`StallingController`](crate::StallingController) built from the fault list.
    ControllerStall {
        /// When (s).
        time: f64,
        /// How long (s).
        duration: f64,
    },
}

/// One change of the plant at a scheduled time. Indices are 0-based and checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Action<const N: usize> {
    /// The platform becomes the schedule's robot `k` (a payload added).
    Carry(usize),
    /// The external wrench changes by this much.
    Push(SVector<f64, N>),
    PinLost(usize),
    PinStuck(usize),
    /// Encoder `i` reads this many counts more (negative to end a glitch).
    Glitch(usize, i64),
    /// This much of cable `i` slips off its drum (m).
    Slip(usize, f64),
    DriveFault(usize, u16),
}

/// The actions of a run, sorted by time.
#[derive(Debug, Clone)]
pub(crate) struct Schedule<const N: usize> {
    actions: Vec<(f64, Action<N>)>,
    next: usize,
}

impl<const N: usize> Schedule<N> {
    /// The schedule of `events` and `faults` for a platform that starts as `robot`, and
    /// the robots its payloads turn the platform into: `robots[0]` is `robot`, `robots[k]`
    /// carries the first `k` payloads in time. Fails naming the field at fault (a negative
    /// time, an index beyond the cables, ...).
    pub(crate) fn new<const M: usize>(
        robot: &Robot<N, M>,
        events: &[PlantEvent<N>],
        faults: &[Fault],
    ) -> Result<(Vec<Robot<N, M>>, Self), SimError> {
        let mut robots = vec![robot.clone()];
        let mut actions: Vec<(f64, Action<N>)> = Vec::new();
        let check_time = |field, t: f64| non_negative(field, t);
        let check_index = |field, i: usize| {
            if i < M {
                Ok(i)
            } else {
                Err(HwError::InvalidSetting {
                    field,
                    value: i as f64,
                    reason: "index beyond the number of cables",
                })
            }
        };
        let mut payloads: Vec<Payload> = events
            .iter()
            .filter_map(|e| if let PlantEvent::Payload(p) = e { Some(*p) } else { None })
            .collect();
        payloads.sort_by(|a, b| a.time.total_cmp(&b.time));
        let mut model = robot.model().clone();
        for p in &payloads {
            check_time("plant.events.payload.time", p.time)?;
            positive("plant.events.payload.mass", p.mass)?;
            let platform = &mut model.platform;
            let total = platform.mass + p.mass;
            let com = (platform.com * platform.mass + p.com * p.mass) / total;
            // Parallel axis theorem: each inertia moved from its own centre to the new one.
            let shift = |m: f64, d: Vector3<f64>| {
                (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
            };
            platform.inertia = platform.inertia
                + shift(platform.mass, platform.com - com)
                + p.inertia
                + shift(p.mass, p.com - com);
            platform.mass = total;
            platform.com = com;
            robots.push(Robot::new(model.clone())?);
            actions.push((p.time, Action::Carry(robots.len() - 1)));
        }
        for e in events {
            if let PlantEvent::ExternalWrench { start, end, wrench } = *e {
                check_time("plant.events.external_wrench.start", start)?;
                if end.is_nan() || end < start {
                    return Err(HwError::InvalidSetting {
                        field: "plant.events.external_wrench.end",
                        value: end,
                        reason: "must not precede the start",
                    }
                    .into());
                }
                if let Some(&value) = wrench.iter().find(|v| !v.is_finite()) {
                    return Err(HwError::InvalidSetting {
                        field: "plant.events.external_wrench.wrench",
                        value,
                        reason: "must be finite",
                    }
                    .into());
                }
                actions.push((start, Action::Push(wrench)));
                actions.push((end, Action::Push(-wrench)));
            }
        }
        for f in faults {
            match *f {
                Fault::LoadPinLost { cable, time } => actions.push((
                    check_time("plant.faults.time", time)?,
                    Action::PinLost(check_index("plant.faults.cable", cable)?),
                )),
                Fault::LoadPinStuck { cable, time } => actions.push((
                    check_time("plant.faults.time", time)?,
                    Action::PinStuck(check_index("plant.faults.cable", cable)?),
                )),
                Fault::EncoderGlitch { axis, time, duration, counts } => {
                    let axis = check_index("plant.faults.axis", axis)?;
                    let time = check_time("plant.faults.time", time)?;
                    let duration = non_negative("plant.faults.duration", duration)?;
                    // Bounded so that overlapping glitches cannot overflow the offset.
                    if counts.unsigned_abs() > i32::MAX as u64 {
                        return Err(HwError::InvalidSetting {
                            field: "plant.faults.counts",
                            value: counts as f64,
                            reason: "must be within +-(2^31 - 1)",
                        }
                        .into());
                    }
                    actions.push((time, Action::Glitch(axis, counts)));
                    actions.push((time + duration, Action::Glitch(axis, -counts)));
                }
                Fault::CableSlack { cable, time, payout } => actions.push((
                    check_time("plant.faults.time", time)?,
                    Action::Slip(
                        check_index("plant.faults.cable", cable)?,
                        non_negative("plant.faults.payout", payout)?,
                    ),
                )),
                Fault::DriveFault { axis, time, code } => actions.push((
                    check_time("plant.faults.time", time)?,
                    Action::DriveFault(check_index("plant.faults.axis", axis)?, code),
                )),
                Fault::ControllerStall { .. } => {}
            }
        }
        // Stable sort: simultaneous actions keep their order of declaration.
        actions.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok((robots, Schedule { actions, next: 0 }))
    }

    /// The next action scheduled before `now`, if any; each action is returned once.
    pub(crate) fn due(&mut self, now: f64) -> Option<Action<N>> {
        let &(time, action) = self.actions.get(self.next)?;
        if time < now {
            self.next += 1;
            Some(action)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdpr_model::presets;

    fn robot() -> Robot<6, 8> {
        Robot::new(presets::hrpcable()).unwrap()
    }

    fn drain(s: &mut Schedule<6>, now: f64) -> Vec<Action<6>> {
        std::iter::from_fn(|| s.due(now)).collect()
    }

    #[test]
    fn actions_come_in_time_order_and_simultaneous_ones_as_declared() {
        let w = SVector::<f64, 6>::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let events = [PlantEvent::ExternalWrench { start: 0.2, end: 0.5, wrench: w }];
        let faults = [
            Fault::DriveFault { axis: 3, time: 0.3, code: 0x2310 },
            Fault::LoadPinStuck { cable: 1, time: 0.2 },
            Fault::EncoderGlitch { axis: 2, time: 0.1, duration: 0.3, counts: 7 },
            Fault::ControllerStall { time: 0.0, duration: 1.0 },
            Fault::LoadPinLost { cable: 0, time: 0.2 },
        ];
        let (_, mut s) = Schedule::new(&robot(), &events, &faults).unwrap();
        assert_eq!(drain(&mut s, 0.1), vec![], "strictly before `now`");
        assert_eq!(drain(&mut s, 0.15), vec![Action::Glitch(2, 7)]);
        assert_eq!(
            drain(&mut s, 0.25),
            // At 0.2 s: the wrench (an event) before the faults, faults in their order.
            vec![Action::Push(w), Action::PinStuck(1), Action::PinLost(0)]
        );
        assert_eq!(drain(&mut s, 0.45), vec![Action::DriveFault(3, 0x2310), Action::Glitch(2, -7)]);
        assert_eq!(drain(&mut s, 10.0), vec![Action::Push(-w)], "the wrench ends; no stall");
        assert_eq!(s.due(f64::INFINITY), None);
    }

    #[test]
    fn payloads_combine_mass_centre_and_inertia() {
        let base = robot();
        let p0 = base.model().platform.clone();
        let payload = Payload {
            time: 1.0,
            mass: 10.0,
            com: Vector3::new(0.0, 0.0, 0.3),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.3)),
        };
        // Declared later but earlier in time: robots follow time, not declaration.
        let first =
            Payload { time: 0.5, mass: 1.0, com: Vector3::zeros(), inertia: Matrix3::zeros() };
        let events = [PlantEvent::Payload(payload), PlantEvent::Payload(first)];
        let (robots, mut s) = Schedule::new(&base, &events, &[]).unwrap();
        assert_eq!(robots.len(), 3);
        assert_eq!(drain(&mut s, 2.0), vec![Action::Carry(1), Action::Carry(2)]);
        let p = &robots[2].model().platform;
        let m = p0.mass + 1.0 + 10.0;
        assert!((p.mass - m).abs() < 1e-12);
        // All three parts at once (the schedule adds them one by one).
        let com = (p0.com * p0.mass + payload.com * 10.0) / m;
        assert!((p.com - com).norm() < 1e-12);
        // Inertia about the reference point, summed over the parts, then moved to the
        // combined centre: `I_G = I_O - m (|c|^2 I - c c^T)` (the schedule moves each part
        // to each new centre instead).
        let parallel = |mass: f64, d: Vector3<f64>| {
            (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass
        };
        let about_origin =
            p0.inertia + parallel(p0.mass, p0.com) + payload.inertia + parallel(10.0, payload.com);
        let expected = about_origin - parallel(m, com);
        assert!((p.inertia - expected).amax() < 1e-9, "{:?} vs {expected:?}", p.inertia);
    }

    #[test]
    fn bad_events_and_faults_name_their_field() {
        let r = robot();
        let bad_wrench =
            [PlantEvent::ExternalWrench { start: 0.5, end: 0.1, wrench: SVector::zeros() }];
        let field = |e: SimError| match e {
            SimError::Hw(HwError::InvalidSetting { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let e = Schedule::new(&r, &bad_wrench, &[]).unwrap_err();
        assert_eq!(field(e), "plant.events.external_wrench.end");
        let cases = [
            (Fault::LoadPinLost { cable: 8, time: 0.0 }, "plant.faults.cable"),
            (Fault::DriveFault { axis: 9, time: 0.0, code: 1 }, "plant.faults.axis"),
            (Fault::LoadPinStuck { cable: 0, time: -1.0 }, "plant.faults.time"),
            (Fault::CableSlack { cable: 0, time: 0.0, payout: -0.1 }, "plant.faults.payout"),
            (
                Fault::EncoderGlitch { axis: 0, time: 0.0, duration: f64::NAN, counts: 1 },
                "plant.faults.duration",
            ),
            (
                Fault::EncoderGlitch { axis: 0, time: 0.0, duration: 0.1, counts: i64::MIN },
                "plant.faults.counts",
            ),
        ];
        for (fault, name) in cases {
            assert_eq!(field(Schedule::new(&r, &[], &[fault]).unwrap_err()), name, "{fault:?}");
        }
    }
}
