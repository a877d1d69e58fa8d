//! Where a run's time goes: wall-clock seconds per part of the step since the
//! simulation was built or restored, the breakdown a profile of a run starts from (as
//! LAMMPS prints after a run). Not part of the simulation's state: a restarted run
//! counts from zero, and nothing it computes depends on these numbers.

use std::time::Instant;

use serde::Serialize;

/// Seconds a fluid coupling spent in the parts of its exchanges
/// ([`crate::flow::FluidCoupling::timings`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct CouplingTimings {
    /// Exchanges so far.
    pub exchanges: u64,
    /// The fluid solves, s.
    pub fluid_solve: f64,
    /// The void fraction: solid volume per cell, its smoothing and ε, s.
    pub voidage: f64,
    /// The drag coefficients and their deposition, smoothed, into the exchange field, s.
    pub drag: f64,
    /// After the solve: the velocity the particles see (smoothed), ∇p, the drag held
    /// for each particle and the momentum balance, s.
    pub interpolation: f64,
}

impl std::ops::AddAssign for CouplingTimings {
    /// The sum of two couplings' parts (a run's fluid replaced by the next stage's).
    fn add_assign(&mut self, other: Self) {
        self.exchanges += other.exchanges;
        self.fluid_solve += other.fluid_solve;
        self.voidage += other.voidage;
        self.drag += other.drag;
        self.interpolation += other.interpolation;
    }
}

/// Seconds the simulation spent in the parts of its steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepTimings {
    /// Steps so far.
    pub steps: u64,
    /// The whole of the steps, s.
    pub total: f64,
    /// Neighbour-list rebuilds, s.
    pub neighbors: f64,
    /// The pair loop: contact, colloid and lubrication forces between particles and with
    /// the walls, s.
    pub pairs: f64,
    /// The fluid exchanges, the fluid solve included, s.
    pub exchange: f64,
    /// The hydrodynamic forces on the particles at every step, s.
    pub fluid_forces: f64,
    /// The coupling's own breakdown of `exchange` (None without a solved fluid), over
    /// every fluid the simulation was coupled to (a protocol stage that replaces the
    /// fluid, e.g. a filtration setting its inlet, keeps the parts of the one before).
    pub coupling: Option<CouplingTimings>,
}

impl StepTimings {
    /// The coupling's overhead (voidage, drag, interpolation and the forces on the
    /// particles: `exchange` without the fluid solve, plus `fluid_forces`) over the pair
    /// loop; None without a solved fluid or before any pair loop.
    pub fn coupling_overhead(&self) -> Option<f64> {
        let c = self.coupling?;
        (self.pairs > 0.0).then(|| (self.exchange - c.fluid_solve + self.fluid_forces) / self.pairs)
    }
}

/// Adds the seconds since `start` to `total` and returns now (for the next part).
pub fn lap(start: Instant, total: &mut f64) -> Instant {
    let now = Instant::now();
    *total += (now - start).as_secs_f64();
    now
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overhead_is_the_exchange_without_the_solve_plus_the_forces_over_the_pairs() {
        let t = StepTimings {
            steps: 10,
            total: 10.0,
            pairs: 4.0,
            exchange: 3.0,
            fluid_forces: 0.5,
            coupling: Some(CouplingTimings {
                exchanges: 1,
                fluid_solve: 2.5,
                ..Default::default()
            }),
            ..Default::default()
        };
        assert_eq!(t.coupling_overhead(), Some(0.25));
        assert_eq!(StepTimings::default().coupling_overhead(), None);
    }

    #[test]
    fn lap_accumulates() {
        let mut total = 0.0;
        let start = Instant::now();
        std::thread::sleep(std::time::Duration::from_millis(2));
        let next = lap(start, &mut total);
        assert!(total >= 2e-3 && next >= start);
    }
}
