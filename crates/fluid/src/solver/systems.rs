//! The linear systems of the solver: one momentum system per velocity component and
//! the pressure system, each with its multigrid hierarchy and CG scratch.
//!
//! The constant parts are assembled here: the viscous operator of each component
//! (its fine multigrid level, with the wall closures and the deferred couplings of
//! [`super::momentum::build_viscous`]). The parts that depend on Δt and the particle
//! fields (face coefficients, Poisson operator, coarse levels) are filled before the
//! first solve (`FluidSolver::ensure_coefficients`); ε starts at 1, everything else at 0.

use super::cg::{CgWork, Floating};
use super::config::SolverSettings;
use super::layout::Layout;
use super::momentum::build_viscous;
use super::multigrid::Multigrid;
use super::{InletFace, Momentum, PressureSys};

/// The three momentum systems: the multigrid hierarchy on each component's face box
/// with the viscous operator (kinematic viscosity `nu`) assembled on its fine level,
/// unknown faces as given, inlet faces fixed.
pub(super) fn momentum_systems(
    lay: &Layout,
    unknown: &[Vec<bool>; 3],
    solid: &[bool],
    inlets: &[InletFace],
    nu: f64,
    settings: &SolverSettings,
) -> [Momentum; 3] {
    let sweeps = settings.smoothing_sweeps;
    let second = settings.second_order_walls;
    [0, 1, 2].map(|a| {
        let nf = lay.nface(a);
        let mut is_inlet = vec![false; nf];
        for x in inlets.iter().filter(|x| x.axis == a) {
            is_inlet[x.face] = true;
        }
        let mut mg = Multigrid::new(lay.fd[a], lay.periodic, sweeps);
        let parts = build_viscous(
            lay,
            a,
            &unknown[a],
            solid,
            &is_inlet,
            nu,
            second,
            mg.fine_mut(),
        );
        Momentum {
            mg,
            cg: CgWork::new(nf),
            parts,
            eps_f: vec![1.0; nf],
            eps_old_f: vec![1.0; nf],
            kup_f: vec![0.0; nf],
            coef: vec![0.0; nf],
            rhs: vec![0.0; nf],
            unew: vec![0.0; nf],
            y: vec![0.0; nf],
        }
    })
}

/// The pressure system on the cells: its multigrid hierarchy (operator assembled with
/// the face coefficients later), CG scratch and the `floating` regions to project.
pub(super) fn pressure_system(lay: &Layout, floating: Floating, sweeps: usize) -> PressureSys {
    let ncell = lay.ncell;
    PressureSys {
        mg: Multigrid::new(lay.n, lay.periodic, sweeps),
        cg: CgWork::new(ncell),
        floating,
        rhs: vec![0.0; ncell],
        pnew: vec![0.0; ncell],
        r: vec![0.0; ncell],
        z: vec![0.0; ncell],
        d: vec![0.0; ncell],
        sd: vec![0.0; ncell],
        tmp: vec![0.0; ncell],
    }
}
