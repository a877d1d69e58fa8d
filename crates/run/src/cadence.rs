//! When a run's periodic operations are due: frames, fluid frames, checkpoints and a
//! protocol's interval hook. Each is due at a time; it is due once the simulated time is
//! within half a step of it (times are sums of steps: exact equality would miss by
//! round-off), and its next time is the due time plus its interval, so that the
//! operations keep their grid of times over any number of stops and restarts.
//!
//! Invariant: the cadence is part of the session a checkpoint stores, and a run
//! continued from it meets the same due times as the uninterrupted run.

use serde::{Deserialize, Serialize};

/// Whether an operation due at `at` (s) is due at `time` (s) for steps of `dt` (s).
pub fn due(time: f64, at: f64, dt: f64) -> bool {
    time >= at - 0.5 * dt
}

/// The due times (s; infinite: never, `null` in JSON) of a run's operations and their
/// intervals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cadence {
    /// Interval of the frames, s (None: no run file).
    pub frame_every: Option<f64>,
    /// Interval of the checkpoints, s (None: only at the start and the end).
    pub checkpoint_every: Option<f64>,
    /// Interval of the fluid frames, s (None: none).
    pub fluid_every: Option<f64>,
    /// The next frame, s.
    #[serde(with = "never_as_null")]
    pub next_frame: f64,
    /// The next checkpoint, s.
    #[serde(with = "never_as_null")]
    pub next_ckpt: f64,
    /// The next fluid frame, s (written with the particle frame of its time).
    #[serde(with = "never_as_null")]
    pub next_fluid: f64,
    /// The next interval hook of the running protocol stage, s.
    #[serde(with = "never_as_null")]
    pub next_hook: f64,
    /// The step of the last frame written (−1: none).
    pub last_frame: i64,
}

/// An infinite due time (never) as JSON `null`, which JSON has for it.
mod never_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(t: &f64, s: S) -> Result<S::Ok, S::Error> {
        if t.is_finite() {
            s.serialize_f64(*t)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

impl Default for Cadence {
    fn default() -> Self {
        Self {
            frame_every: None,
            checkpoint_every: None,
            fluid_every: None,
            next_frame: f64::INFINITY,
            next_ckpt: f64::INFINITY,
            next_fluid: f64::INFINITY,
            next_hook: f64::INFINITY,
            last_frame: -1,
        }
    }
}

impl Cadence {
    /// The time the steps run to before something is due: the earliest of `until`,
    /// `stop_at` and the next frame, checkpoint and hook.
    pub fn target(&self, until: f64, stop_at: f64) -> f64 {
        until
            .min(self.next_frame)
            .min(self.next_ckpt)
            .min(self.next_hook)
            .min(stop_at)
    }

    /// Steps of `dt` from `time` to `target`: at least one.
    pub fn steps_to(time: f64, target: f64, dt: f64) -> u64 {
        ((target - time) / dt).round().max(1.0) as u64
    }

    /// Moves the fluid frame past `time`: every interval due by then is taken by the
    /// frame just written.
    pub fn fluid_written(&mut self, time: f64, dt: f64) {
        if let Some(every) = self.fluid_every {
            while self.next_fluid <= time + 0.5 * dt {
                self.next_fluid += every;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A time that misses a due time by round-off is due; one half a step early is not.
    #[test]
    fn due_within_half_a_step() {
        let dt = 1e-9;
        let t: f64 = (0..1000).map(|_| dt).sum();
        assert_ne!(t, 1e-6);
        assert!(due(t, 1e-6, dt));
        assert!(!due(1e-6 - 0.6 * dt, 1e-6, dt));
        assert!(due(1e-6 - 0.4 * dt, 1e-6, dt));
    }

    /// The steps run to the earliest due operation, never fewer than one; the fluid
    /// frame skips every interval its frame covers.
    #[test]
    fn target_and_fluid_frames() {
        let c = Cadence {
            next_frame: 3e-6,
            next_ckpt: 2e-6,
            next_hook: 5e-6,
            ..Cadence::default()
        };
        assert_eq!(c.target(4e-6, f64::INFINITY), 2e-6);
        assert_eq!(c.target(1e-6, f64::INFINITY), 1e-6);
        assert_eq!(c.target(4e-6, 1.5e-6), 1.5e-6);
        assert_eq!(Cadence::steps_to(0.0, 2e-6, 1e-9), 2000);
        assert_eq!(Cadence::steps_to(2e-6, 2e-6, 1e-9), 1);
        let mut c = Cadence {
            fluid_every: Some(1e-6),
            next_fluid: 1e-6,
            ..Cadence::default()
        };
        c.fluid_written(3.2e-6, 1e-9);
        assert!((c.next_fluid - 4e-6).abs() < 1e-18, "{}", c.next_fluid);
    }
}
