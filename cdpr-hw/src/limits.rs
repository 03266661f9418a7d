//! Limit decorators for drives, in the style of openrr's `arci` (a wrapper that implements
//! the same trait and enforces one limit).
//!
//! Wrap any backend: `VelocityLimiter::new(AccelerationLimiter::new(plant, ...), ...)`. The
//! outer wrapper acts first, so in this order the speed is clamped, then the change ramped
//! (the other order would ramp towards a speed the inner clamp then cuts, and lag behind
//! on the way down).
//! The wrappers forward [`TensionSensors`] and [`Backend`] too, so the wrapped value is still
//! a complete backend for the runner ([`inner`](VelocityLimiter::inner) reaches what else
//! the wrapped backend offers).

use nalgebra::SVector;

use crate::error::{Result, positive};
use crate::hardware::{
    Backend, DriveFault, DriveFeedback, TensionReading, TensionSensors, WinchDrives,
};

/// Clamps every velocity command to `[-limit_i, limit_i]`; a non-finite command becomes 0.
#[derive(Debug, Clone)]
pub struct VelocityLimiter<D, const M: usize> {
    inner: D,
    limit: SVector<f64, M>,
    limited: u64,
}

impl<D, const M: usize> VelocityLimiter<D, M> {
    /// Wraps `inner` with per-axis speed limits (rad/s, finite and positive).
    pub fn new(inner: D, limit: SVector<f64, M>) -> Result<Self> {
        for v in limit.iter() {
            positive("velocity_limiter.limit", *v)?;
        }
        Ok(VelocityLimiter { inner, limit, limited: 0 })
    }
    /// How many commands had at least one axis clamped.
    pub fn limited(&self) -> u64 {
        self.limited
    }
    /// The wrapped backend.
    pub fn inner(&self) -> &D {
        &self.inner
    }
    /// The wrapped backend, mutably.
    pub fn inner_mut(&mut self) -> &mut D {
        &mut self.inner
    }
    /// Unwraps.
    pub fn into_inner(self) -> D {
        self.inner
    }
}

impl<D: WinchDrives<M>, const M: usize> WinchDrives<M> for VelocityLimiter<D, M> {
    fn read_drives(&mut self) -> DriveFeedback<M> {
        self.inner.read_drives()
    }
    fn command_velocity(&mut self, velocity: &SVector<f64, M>) {
        let mut any = false;
        let v = SVector::from_fn(|i, _| {
            let v = velocity[i];
            let c = if v.is_finite() { v.clamp(-self.limit[i], self.limit[i]) } else { 0.0 };
            any |= c != v;
            c
        });
        self.limited += any as u64;
        self.inner.command_velocity(&v);
    }
    fn enable(&mut self) -> Result<()> {
        self.inner.enable()
    }
    fn disable(&mut self) {
        self.inner.disable()
    }
    fn fault(&self) -> Option<DriveFault> {
        self.inner.fault()
    }
    fn reset_faults(&mut self) {
        self.inner.reset_faults()
    }
}

/// Limits the change of the velocity command between cycles to `limit_i * period`
/// (rad/s^2 times the command period); a non-finite command becomes 0 (then ramped).
#[derive(Debug, Clone)]
pub struct AccelerationLimiter<D, const M: usize> {
    inner: D,
    step: SVector<f64, M>,
    last: SVector<f64, M>,
    limited: u64,
}

impl<D, const M: usize> AccelerationLimiter<D, M> {
    /// Wraps `inner` with per-axis acceleration limits (rad/s^2) for commands sent every
    /// `period` seconds (the cycle time of cyclic synchronous velocity mode).
    pub fn new(inner: D, limit: SVector<f64, M>, period: f64) -> Result<Self> {
        for v in limit.iter() {
            positive("acceleration_limiter.limit", *v)?;
        }
        let period = positive("acceleration_limiter.period", period)?;
        Ok(AccelerationLimiter { inner, step: limit * period, last: SVector::zeros(), limited: 0 })
    }
    /// How many commands had at least one axis limited.
    pub fn limited(&self) -> u64 {
        self.limited
    }
    /// The wrapped backend.
    pub fn inner(&self) -> &D {
        &self.inner
    }
    /// The wrapped backend, mutably.
    pub fn inner_mut(&mut self) -> &mut D {
        &mut self.inner
    }
    /// Unwraps.
    pub fn into_inner(self) -> D {
        self.inner
    }
}

impl<D: WinchDrives<M>, const M: usize> WinchDrives<M> for AccelerationLimiter<D, M> {
    fn read_drives(&mut self) -> DriveFeedback<M> {
        self.inner.read_drives()
    }
    fn command_velocity(&mut self, velocity: &SVector<f64, M>) {
        let mut any = false;
        for i in 0..M {
            let v = if velocity[i].is_finite() { velocity[i] } else { 0.0 };
            let dv = (v - self.last[i]).clamp(-self.step[i], self.step[i]);
            any |= self.last[i] + dv != velocity[i];
            self.last[i] += dv;
        }
        self.limited += any as u64;
        self.inner.command_velocity(&self.last);
    }
    fn enable(&mut self) -> Result<()> {
        // Drives come up at rest.
        self.last = SVector::zeros();
        self.inner.enable()
    }
    fn disable(&mut self) {
        self.last = SVector::zeros();
        self.inner.disable()
    }
    fn fault(&self) -> Option<DriveFault> {
        self.inner.fault()
    }
    fn reset_faults(&mut self) {
        self.inner.reset_faults()
    }
}

macro_rules! forward_sensors_and_backend {
    ($t:ident) => {
        impl<D: TensionSensors<M>, const M: usize> TensionSensors<M> for $t<D, M> {
            fn read_tensions(&mut self) -> TensionReading<M> {
                self.inner.read_tensions()
            }
        }
        impl<D: Backend<N, M>, const N: usize, const M: usize> Backend<N, M> for $t<D, M> {
            fn advance_to(&mut self, time: f64) {
                self.inner.advance_to(time)
            }
        }
    };
}

forward_sensors_and_backend!(VelocityLimiter);
forward_sensors_and_backend!(AccelerationLimiter);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hardware::AxisState;

    /// Records the last command.
    #[derive(Default)]
    struct Probe {
        last: SVector<f64, 2>,
    }

    impl WinchDrives<2> for Probe {
        fn read_drives(&mut self) -> DriveFeedback<2> {
            DriveFeedback {
                position: SVector::zeros(),
                velocity: SVector::zeros(),
                state: [AxisState::OperationEnabled; 2],
                error_code: [0; 2],
            }
        }
        fn command_velocity(&mut self, v: &SVector<f64, 2>) {
            self.last = *v;
        }
        fn enable(&mut self) -> Result<()> {
            Ok(())
        }
        fn disable(&mut self) {}
        fn fault(&self) -> Option<DriveFault> {
            None
        }
        fn reset_faults(&mut self) {}
    }

    #[test]
    fn velocity_limiter_clamps_and_zeroes_non_finite() {
        let mut d = VelocityLimiter::new(Probe::default(), SVector::from([10.0, 20.0])).unwrap();
        d.command_velocity(&SVector::from([15.0, -5.0]));
        assert_eq!(d.inner().last, SVector::from([10.0, -5.0]));
        d.command_velocity(&SVector::from([f64::NAN, f64::NEG_INFINITY]));
        assert_eq!(d.inner().last, SVector::<f64, 2>::zeros());
        d.command_velocity(&SVector::from([1.0, 2.0]));
        assert_eq!(d.limited(), 2);
        assert!(VelocityLimiter::new(Probe::default(), SVector::from([0.0, 1.0])).is_err());
    }

    #[test]
    fn acceleration_limiter_ramps_at_the_limit() {
        let mut d =
            AccelerationLimiter::new(Probe::default(), SVector::from([1000.0, 1000.0]), 1e-3)
                .unwrap();
        // 1000 rad/s^2 at 1 kHz: at most 1 rad/s per cycle.
        for k in 1..=5 {
            d.command_velocity(&SVector::from([100.0, -0.5]));
            assert!((d.inner().last[0] - k as f64).abs() < 1e-12);
            assert_eq!(d.inner().last[1], -0.5);
        }
        d.command_velocity(&SVector::from([f64::NAN, -0.5]));
        assert!((d.inner().last[0] - 4.0).abs() < 1e-12); // ramps towards 0
        // Composition: both limits hold.
        let mut both = VelocityLimiter::new(
            AccelerationLimiter::new(Probe::default(), SVector::from([1000.0, 1000.0]), 1e-3)
                .unwrap(),
            SVector::from([2.5, 2.5]),
        )
        .unwrap();
        for _ in 0..10 {
            both.command_velocity(&SVector::from([100.0, 100.0]));
        }
        assert_eq!(both.inner().inner().last, SVector::from([2.5, 2.5]));
        // Down again at once: no lag from a ramp beyond the clamp.
        both.command_velocity(&SVector::from([0.0, 0.0]));
        assert_eq!(both.inner().inner().last, SVector::from([1.5, 1.5]));
    }
}
