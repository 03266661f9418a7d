//! The sensors: load pins sampled at their own rate with bias and seeded noise (and the
//! faults that take them away), and quantised motor encoders.

use cdpr_hw::HwError;
use cdpr_hw::error::{finite, non_negative, positive};
use cdpr_hw::hardware::TensionReading;
use nalgebra::SVector;

use cdpr_rng::Rng;

/// The load pins.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LoadPinSettings<const M: usize> {
    /// Sample rate (Hz).
    pub rate: f64,
    /// Standard deviation of the Gaussian noise (N).
    pub noise_std: f64,
    /// Constant bias of each pin (N).
    pub bias: SVector<f64, M>,
}

impl<const M: usize> Default for LoadPinSettings<M> {
    /// 1 kHz, 1 N noise ([HRPCable's sensors](https://github.com/cdpr-rs/cdpr/blob/main/docs/hrpcable.md#sensors)), no bias.
    fn default() -> Self {
        LoadPinSettings { rate: 1000.0, noise_std: 1.0, bias: SVector::zeros() }
    }
}

impl<const M: usize> LoadPinSettings<M> {
    /// Sets the sample rate (Hz).
    pub fn rate(mut self, hz: f64) -> Self {
        self.rate = hz;
        self
    }
    /// Sets the standard deviation of the noise (N).
    pub fn noise_std(mut self, std: f64) -> Self {
        self.noise_std = std;
        self
    }
    /// Sets the constant bias of each pin (N).
    pub fn bias(mut self, bias: SVector<f64, M>) -> Self {
        self.bias = bias;
        self
    }
}

/// The motor encoders.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct EncoderSettings {
    /// Counts per motor revolution.
    pub counts_per_revolution: f64,
    /// Resolution of the reported velocity (rad/s); `None` reports it exactly.
    pub velocity_resolution: Option<f64>,
}

impl Default for EncoderSettings {
    /// 2^18 counts per revolution (an 18-bit single-turn servo encoder), 1e-3 rad/s.
    fn default() -> Self {
        EncoderSettings { counts_per_revolution: 262_144.0, velocity_resolution: Some(1e-3) }
    }
}

impl EncoderSettings {
    /// Sets the counts per motor revolution.
    pub fn counts_per_revolution(mut self, counts: f64) -> Self {
        self.counts_per_revolution = counts;
        self
    }
    /// Sets the resolution of the reported velocity (rad/s); `None` reports it exactly.
    pub fn velocity_resolution(mut self, resolution: Option<f64>) -> Self {
        self.velocity_resolution = resolution;
        self
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PinState {
    Normal,
    /// Frozen at its last value (still reported valid).
    Stuck,
    /// No valid value (a wire break).
    Lost,
}

/// The load pins: the latest sample of each, and when the next is due.
#[derive(Debug, Clone)]
pub(crate) struct LoadPins<const M: usize> {
    period: f64,
    /// Index of the next sample: sample `k` is taken at `k * period`.
    next: u64,
    state: [PinState; M],
    bias: SVector<f64, M>,
    noise: f64,
    reading: TensionReading<M>,
    rng: Rng,
}

impl<const M: usize> LoadPins<M> {
    /// Pins with no sample yet (the plant takes the first at its start), their noise
    /// seeded with `seed`. Fails naming the setting.
    pub(crate) fn new(settings: &LoadPinSettings<M>, seed: u64) -> Result<Self, HwError> {
        let rate = positive("plant.load_pins.rate", settings.rate)?;
        let noise = non_negative("plant.load_pins.noise_std", settings.noise_std)?;
        finite("plant.load_pins.bias", settings.bias.iter())?;
        Ok(LoadPins {
            period: 1.0 / rate,
            next: 0,
            state: [PinState::Normal; M],
            bias: settings.bias,
            noise,
            reading: TensionReading { tensions: SVector::zeros(), valid: [true; M], sequence: 0 },
            rng: Rng::new(seed),
        })
    }

    /// Whether the next sample is due at `time`, with the plant stepping by `step` (half a
    /// step early, so that a sample time `k * period` is not missed by rounding).
    pub(crate) fn due(&self, time: f64, step: f64) -> bool {
        time >= self.next as f64 * self.period - 0.5 * step
    }

    /// Takes a sample of the true `tensions`.
    pub(crate) fn sample(&mut self, tensions: &SVector<f64, M>) {
        self.reading.sequence += 1;
        for i in 0..M {
            // Draw for every pin at every sample, so the noise stream does not depend on
            // which faults are injected.
            let noise = self.noise * self.rng.normal();
            match self.state[i] {
                PinState::Normal => {
                    self.reading.tensions[i] = tensions[i] + self.bias[i] + noise;
                    self.reading.valid[i] = true;
                }
                PinState::Stuck => {}
                PinState::Lost => {
                    self.reading.tensions[i] = f64::NAN;
                    self.reading.valid[i] = false;
                }
            }
        }
        self.next += 1;
    }

    /// Pin `i` stops reporting valid values.
    pub(crate) fn lose(&mut self, i: usize) {
        self.state[i] = PinState::Lost;
    }

    /// Pin `i` freezes at its last value.
    pub(crate) fn stick(&mut self, i: usize) {
        self.state[i] = PinState::Stuck;
    }

    /// The latest sample.
    pub(crate) fn reading(&self) -> TensionReading<M> {
        self.reading
    }
}

/// The encoders: angles counted in whole counts (plus any glitch), velocities rounded.
#[derive(Debug, Clone)]
pub(crate) struct Encoders<const M: usize> {
    counts_per_radian: f64,
    velocity_resolution: Option<f64>,
    /// Counts added to each reading by an encoder glitch.
    glitch: [i64; M],
}

impl<const M: usize> Encoders<M> {
    /// Fails naming the setting.
    pub(crate) fn new(settings: &EncoderSettings) -> Result<Self, HwError> {
        let counts =
            positive("plant.encoder.counts_per_revolution", settings.counts_per_revolution)?;
        let velocity_resolution = settings
            .velocity_resolution
            .map(|r| positive("plant.encoder.velocity_resolution", r))
            .transpose()?;
        Ok(Encoders {
            counts_per_radian: counts / core::f64::consts::TAU,
            velocity_resolution,
            glitch: [0; M],
        })
    }

    /// The angles as counted (floor, as an incremental encoder, plus the glitch) and the
    /// velocities as reported, of the true `angles` and `velocities`.
    pub(crate) fn read(
        &self,
        angles: &SVector<f64, M>,
        velocities: &SVector<f64, M>,
    ) -> (SVector<f64, M>, SVector<f64, M>) {
        let position = SVector::from_fn(|i, _| {
            ((angles[i] * self.counts_per_radian).floor() + self.glitch[i] as f64)
                / self.counts_per_radian
        });
        let velocity = match self.velocity_resolution {
            Some(r) => velocities.map(|v| (v / r).round() * r),
            None => *velocities,
        };
        (position, velocity)
    }

    /// Encoder `i` reads `counts` more from now on (negative to end a glitch).
    pub(crate) fn glitch(&mut self, i: usize, counts: i64) {
        self.glitch[i] += counts;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pins_sample_at_their_rate_with_their_bias_and_noise() {
        let settings = LoadPinSettings::<3>::default()
            .rate(500.0)
            .noise_std(2.0)
            .bias(SVector::from([0.0, 1.0, -3.0]));
        let mut pins = LoadPins::new(&settings, 7).unwrap();
        let truth = SVector::from([100.0, 200.0, 300.0]);
        let h = 1e-4;
        let (mut sum, mut sum2, mut samples) = (SVector::<f64, 3>::zeros(), SVector::zeros(), 0);
        for k in 0..200_000u64 {
            let t = k as f64 * h;
            if pins.due(t, h) {
                pins.sample(&truth);
                samples += 1;
                let e = pins.reading().tensions - truth;
                sum += e;
                sum2 += e.component_mul(&e);
            }
        }
        // 20 s at 500 Hz, the first sample at t = 0.
        assert_eq!(samples, 10_000);
        assert_eq!(pins.reading().sequence, 10_000);
        for i in 0..3 {
            let mean = sum[i] / samples as f64;
            let std = (sum2[i] / samples as f64 - mean * mean).sqrt();
            // Standard errors: 2 / sqrt(1e4) = 0.02 N for the mean, 0.7 % for the std;
            // five of them.
            assert!((mean - settings.bias[i]).abs() < 0.1, "pin {i}: bias {mean}");
            assert!((std - 2.0).abs() < 0.07, "pin {i}: noise std {std}");
        }
    }

    #[test]
    fn lost_and_stuck_pins_and_a_noise_stream_that_ignores_them() {
        let settings = LoadPinSettings::<3>::default();
        let mut healthy = LoadPins::new(&settings, 3).unwrap();
        let mut faulty = LoadPins::new(&settings, 3).unwrap();
        let truth = SVector::from([150.0, 160.0, 170.0]);
        healthy.sample(&truth);
        faulty.sample(&truth);
        let frozen = faulty.reading().tensions[1];
        faulty.lose(0);
        faulty.stick(1);
        for _ in 0..10 {
            healthy.sample(&truth);
            faulty.sample(&truth);
            let (h, f) = (healthy.reading(), faulty.reading());
            assert!(f.tensions[0].is_nan() && !f.valid[0]);
            assert_eq!((f.tensions[1], f.valid[1]), (frozen, true));
            assert_eq!(f.tensions[2], h.tensions[2], "the third pin's noise is unchanged");
            assert_eq!(f.sequence, h.sequence, "a stuck pin still delivers samples");
        }
        assert!(healthy.reading().tensions[1] != frozen, "real pins show noise");
    }

    #[test]
    fn encoders_count_whole_counts_and_glitch_by_counts() {
        let mut enc = Encoders::<2>::new(
            &EncoderSettings::default().counts_per_revolution(4096.0).velocity_resolution(None),
        )
        .unwrap();
        let count = core::f64::consts::TAU / 4096.0;
        let angles = SVector::from([10.3 * count, -10.3 * count]);
        let velocities = SVector::from([0.12345, -7.0]);
        let (q, v) = enc.read(&angles, &velocities);
        // Floor, as an incremental count: 10 counts up, 11 counts down.
        assert!((q[0] - 10.0 * count).abs() < 1e-15 && (q[1] + 11.0 * count).abs() < 1e-15);
        assert_eq!(v, velocities, "no velocity resolution: exact");
        enc.glitch(1, 1000);
        let (q, _) = enc.read(&angles, &velocities);
        assert!((q[1] - 989.0 * count).abs() < 1e-12);
        enc.glitch(1, -1000);
        assert!((enc.read(&angles, &velocities).0[1] + 11.0 * count).abs() < 1e-15);

        let coarse =
            Encoders::<2>::new(&EncoderSettings::default().velocity_resolution(Some(0.01)))
                .unwrap();
        let (_, v) = coarse.read(&angles, &velocities);
        assert!((v[0] - 0.12).abs() < 1e-12 && (v[1] + 7.0).abs() < 1e-12, "{v:?}");
        let zero = EncoderSettings::default().velocity_resolution(Some(0.0));
        let e = Encoders::<2>::new(&zero).unwrap_err();
        assert!(e.to_string().contains("plant.encoder.velocity_resolution"), "{e}");
    }
}
