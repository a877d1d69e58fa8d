//! The restartable state of the solver: setting it, saving it to a [`FluidState`] and
//! continuing from one.
//!
//! Only the state proper is stored (velocities, pressure, the last pressure increment,
//! voidage, boundary pressures, clock); the operators are rebuilt from it, so a restored
//! solver continues bit-identically.

use colloidem_core::error::{Error, Result};
use colloidem_core::flow::FluidState;

use super::FluidSolver;

impl FluidSolver {
    /// Sets the state (staggered velocities, pressure), e.g. from a checkpoint. Fixed faces
    /// (walls, solid cells, inlets) are overwritten by their boundary values on the next step.
    pub fn set_state(&mut self, face_velocity: [&[f64]; 3], pressure: &[f64]) -> Result<()> {
        for a in 0..3 {
            if face_velocity[a].len() != self.lay.nface(a) {
                return Err(Error::Invalid {
                    parameter: format!("face_velocity[{a}]"),
                    reason: format!(
                        "{} values given, {} faces expected",
                        face_velocity[a].len(),
                        self.lay.nface(a)
                    ),
                });
            }
        }
        if pressure.len() != self.lay.ncell {
            return Err(Error::Invalid {
                parameter: "pressure".into(),
                reason: format!(
                    "{} values given, {} cells expected",
                    pressure.len(),
                    self.lay.ncell
                ),
            });
        }
        for a in 0..3 {
            for (f, (d, s)) in self.u[a].iter_mut().zip(face_velocity[a]).enumerate() {
                *d = if self.unknown[a][f] { *s } else { 0.0 };
            }
        }
        self.p.copy_from_slice(pressure);
        self.update_cell_velocity();
        Ok(())
    }

    /// Appends the restartable state to `out` (names `solver.*`): the staggered
    /// velocities, pressure, the last pressure increment (the warm start of the next
    /// solve), the voidage of the last step, the boundary pressures, time and step count.
    /// The operators are rebuilt from them, so a restored solver continues bit-identically.
    pub fn save_state(&self, out: &mut FluidState) {
        for a in 0..3 {
            out.push(&format!("solver.u{a}"), self.u[a].clone());
        }
        out.push("solver.p", self.p.clone());
        out.push("solver.phi", self.phi.clone());
        out.push("solver.eps", self.eps.clone());
        out.push("solver.eps_old", self.eps_old.clone());
        out.push("solver.pbc", [self.pbc, self.pbc_old].concat());
        out.push("solver.clock", vec![self.time, self.steps as f64]);
    }

    /// Continues from a state of [`FluidSolver::save_state`] of a solver built from the
    /// same configuration.
    pub fn restore_state(&mut self, state: &FluidState) -> Result<()> {
        for a in 0..3 {
            let u = state.get(&format!("solver.u{a}"), self.lay.nface(a))?;
            self.u[a].copy_from_slice(u);
        }
        let n = self.lay.ncell;
        self.p.copy_from_slice(state.get("solver.p", n)?);
        self.phi.copy_from_slice(state.get("solver.phi", n)?);
        self.eps.copy_from_slice(state.get("solver.eps", n)?);
        self.eps_old
            .copy_from_slice(state.get("solver.eps_old", n)?);
        let pbc = state.get("solver.pbc", 12)?;
        self.pbc.copy_from_slice(&pbc[..6]);
        self.pbc_old.copy_from_slice(&pbc[6..]);
        let clock = state.get("solver.clock", 2)?;
        self.time = clock[0];
        self.steps = clock[1] as usize;
        self.coef_key = None;
        self.fields_dirty = true;
        self.update_cell_velocity();
        Ok(())
    }
}
