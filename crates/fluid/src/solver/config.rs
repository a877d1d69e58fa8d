//! Configuration of the fluid solver: domain faces, time schedules, boundary conditions,
//! porous zones, solver settings and the per-step report (SPEC §5 "Boundaries",
//! "Porous membrane zone").

use std::fmt;
use std::str::FromStr;

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Error, Result};
use serde::{Deserialize, Serialize};

use crate::grid::Grid;

/// One of the six faces of the box domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Face {
    /// The face at x = lo.x ("x-").
    #[serde(rename = "x-", alias = "XMinus")]
    XMinus,
    /// The face at x = hi.x ("x+").
    #[serde(rename = "x+", alias = "XPlus")]
    XPlus,
    /// The face at y = lo.y ("y-").
    #[serde(rename = "y-", alias = "YMinus")]
    YMinus,
    /// The face at y = hi.y ("y+").
    #[serde(rename = "y+", alias = "YPlus")]
    YPlus,
    /// The face at z = lo.z ("z-").
    #[serde(rename = "z-", alias = "ZMinus")]
    ZMinus,
    /// The face at z = hi.z ("z+").
    #[serde(rename = "z+", alias = "ZPlus")]
    ZPlus,
}

impl Face {
    /// All six faces, in the order of [`Face::index`].
    pub const ALL: [Face; 6] = [
        Face::XMinus,
        Face::XPlus,
        Face::YMinus,
        Face::YPlus,
        Face::ZMinus,
        Face::ZPlus,
    ];

    /// The face normal to `axis` (0, 1, 2) on the upper (`true`) or lower side.
    pub fn new(axis: usize, upper: bool) -> Face {
        Face::ALL[2 * axis + upper as usize]
    }

    /// Axis normal to the face: 0 = x, 1 = y, 2 = z.
    pub fn axis(self) -> usize {
        self.index() / 2
    }

    /// Whether the face is at the upper end of its axis.
    pub fn upper(self) -> bool {
        self.index() % 2 == 1
    }

    /// Position in [`Face::ALL`]: 2·axis + upper.
    pub fn index(self) -> usize {
        match self {
            Face::XMinus => 0,
            Face::XPlus => 1,
            Face::YMinus => 2,
            Face::YPlus => 3,
            Face::ZMinus => 4,
            Face::ZPlus => 5,
        }
    }

    /// +1 on a lower face, −1 on an upper one: the sign of the axis component of a
    /// velocity that points into the domain.
    pub fn inward(self) -> f64 {
        if self.upper() { -1.0 } else { 1.0 }
    }

    /// Name as in configurations: "x-", "x+", "y-", "y+", "z-", "z+".
    pub fn name(self) -> &'static str {
        ["x-", "x+", "y-", "y+", "z-", "z+"][self.index()]
    }
}

impl fmt::Display for Face {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Face {
    type Err = Error;

    /// Parses "x-", "x+", … (also "-x", "+x", "xmin", "xmax" and the variant names).
    fn from_str(s: &str) -> Result<Self> {
        let t = s.trim().to_ascii_lowercase();
        let found = Face::ALL.into_iter().find(|f| {
            let n = f.name();
            let (axis, sign) = (&n[..1], &n[1..]);
            let variant = format!("{f:?}").to_ascii_lowercase();
            t == n
                || t == format!("{sign}{axis}")
                || t == format!("{axis}{}", if f.upper() { "max" } else { "min" })
                || t == variant
        });
        found.ok_or_else(|| Error::Invalid {
            parameter: "face".into(),
            reason: format!(
                "unknown face {s:?}: valid are \"x-\", \"x+\", \"y-\", \"y+\", \"z-\", \"z+\""
            ),
        })
    }
}

/// A value that is piecewise linear in time between `(times[i], values[i])` and constant
/// beyond both ends (SPEC §7: ramps, holds, backwash reversal, pressure steps).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// Knot times, s, strictly increasing.
    pub times: Vec<f64>,
    /// Values at the knots (unit of the quantity scheduled).
    pub values: Vec<f64>,
}

impl Schedule {
    /// A constant value.
    pub fn constant(value: f64) -> Self {
        Self {
            times: vec![0.0],
            values: vec![value],
        }
    }

    /// A checked schedule (see [`Schedule::validate`]).
    pub fn new(times: Vec<f64>, values: Vec<f64>) -> Result<Self> {
        let s = Self { times, values };
        s.validate("schedule", "1")?;
        Ok(s)
    }

    /// Checks the schedule of parameter `name` whose values are in `unit`: at least one
    /// knot, as many values as times, finite numbers, strictly increasing times.
    pub fn validate(&self, name: &str, unit: &'static str) -> Result<()> {
        if self.times.is_empty() || self.times.len() != self.values.len() {
            return Err(Error::Invalid {
                parameter: name.into(),
                reason: format!(
                    "a schedule needs at least one knot and as many values as times; got {} times (s) and {} \
                     values ({unit})",
                    self.times.len(),
                    self.values.len()
                ),
            });
        }
        for (i, (&t, &v)) in self.times.iter().zip(&self.values).enumerate() {
            Check::new(&format!("{name}.times[{i}]"), "s", t).finite()?;
            Check::new(&format!("{name}.values[{i}]"), unit, v).finite()?;
            if i > 0 && t <= self.times[i - 1] {
                return Err(Error::Invalid {
                    parameter: format!("{name}.times"),
                    reason: format!(
                        "times must be strictly increasing (s): times[{i}] = {t:e} s is not after times[{}] = {:e} s",
                        i - 1,
                        self.times[i - 1]
                    ),
                });
            }
        }
        Ok(())
    }

    /// The value at time `t`, s (no allocation).
    pub fn value(&self, t: f64) -> f64 {
        let (ts, vs) = (&self.times, &self.values);
        let n = ts.len();
        if n == 0 {
            return 0.0;
        }
        if t <= ts[0] {
            return vs[0];
        }
        if t >= ts[n - 1] {
            return vs[n - 1];
        }
        // first knot strictly after t
        let i = ts.partition_point(|&x| x <= t);
        let (t0, t1, v0, v1) = (ts[i - 1], ts[i], vs[i - 1], vs[i]);
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }

    /// ∫ value dt over [`a`, `b`] (s times the value's unit; 0 when b ≤ a), exact for the
    /// piecewise-linear schedule held constant outside its knots: the trapezoids between
    /// a, the knots inside and b (e.g. the volume a feed delivers, φ A ∫u dt).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        if b <= a {
            return 0.0;
        }
        let mut total = 0.0;
        let (mut t_prev, mut v_prev) = (a, self.value(a));
        for &t in self.times.iter().filter(|&&t| a < t && t < b) {
            let v = self.value(t);
            total += 0.5 * (v_prev + v) * (t - t_prev);
            (t_prev, v_prev) = (t, v);
        }
        total + 0.5 * (v_prev + self.value(b)) * (b - t_prev)
    }
}

impl From<f64> for Schedule {
    fn from(value: f64) -> Self {
        Schedule::constant(value)
    }
}

/// A boundary condition on one face of the domain. Faces that are neither periodic nor
/// given a boundary here are no-slip walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Boundary {
    /// Prescribed mean normal velocity into the domain, m/s (negative = outflow, e.g.
    /// backwash reversal). It is the superficial velocity ε u·n of the fluid crossing the
    /// face, uniform over the face's open (non-solid) part; tangential velocity is zero.
    VelocityInlet {
        /// The face.
        face: Face,
        /// Mean normal velocity into the domain, m/s, against time.
        velocity: Schedule,
    },
    /// Prescribed pressure, Pa (e.g. a constant or scheduled transmembrane pressure);
    /// zero normal gradient of the velocity.
    PressureInlet {
        /// The face.
        face: Face,
        /// Pressure, Pa, against time.
        pressure: Schedule,
    },
    /// Fixed pressure, Pa; zero normal gradient of the velocity.
    PressureOutlet {
        /// The face.
        face: Face,
        /// Pressure, Pa.
        pressure: f64,
    },
}

impl Boundary {
    /// The face the condition is on.
    pub fn face(&self) -> Face {
        match self {
            Boundary::VelocityInlet { face, .. }
            | Boundary::PressureInlet { face, .. }
            | Boundary::PressureOutlet { face, .. } => *face,
        }
    }

    /// Whether this is an inlet (velocity or pressure).
    pub fn is_inlet(&self) -> bool {
        !matches!(self, Boundary::PressureOutlet { .. })
    }

    /// Whether the pressure is prescribed (a pressure inlet or outlet).
    pub fn is_pressure(&self) -> bool {
        !matches!(self, Boundary::VelocityInlet { .. })
    }

    /// Prescribed pressure at time `t` (pressure conditions only).
    pub(crate) fn pressure_at(&self, t: f64) -> f64 {
        match self {
            Boundary::PressureInlet { pressure, .. } => pressure.value(t),
            Boundary::PressureOutlet { pressure, .. } => *pressure,
            Boundary::VelocityInlet { .. } => 0.0,
        }
    }

    /// Kind, as the user sees it in errors.
    pub(crate) fn kind(&self) -> &'static str {
        match self {
            Boundary::VelocityInlet { .. } => "velocity inlet",
            Boundary::PressureInlet { .. } => "pressure inlet",
            Boundary::PressureOutlet { .. } => "pressure outlet",
        }
    }
}

/// A porous zone (e.g. the membrane, SPEC §5): the box `[lo, hi]` carries the Darcy sink
/// −(ν/k) u with the permeability k = thickness/`resistance`, the thickness being the
/// zone's extent along the flow axis (the axis normal to the inlet/outlet faces; without
/// inlets or outlets, the zone's thinnest axis). Cells partly inside get the sink in
/// proportion to the volume they share with the zone, so the zone's total resistance is
/// exactly `resistance` whether or not its faces lie on cell faces. The zone may extend
/// beyond the domain laterally, not along the flow axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PorousZone {
    /// Lower corner, m.
    pub lo: Vec3,
    /// Upper corner, m.
    pub hi: Vec3,
    /// Total hydraulic resistance R over the zone's thickness, 1/m (Δp = η R u_s).
    pub resistance: f64,
}

/// Numerical settings; the defaults suit the validation cases (tight tolerances).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSettings {
    /// Relative residual (‖r‖₂/‖b‖₂) at which the pressure Poisson solve of a transient
    /// step stops.
    pub pressure_tolerance: f64,
    /// Relative residual at which each implicit momentum solve stops.
    pub momentum_tolerance: f64,
    /// Cap on the iterations of one linear solve (a solve that hits it is an error).
    pub max_linear_iterations: usize,
    /// Red–black Gauss–Seidel sweeps before and after each coarse-grid correction.
    pub smoothing_sweeps: usize,
    /// Include the convective term ∇·(ε u u) (explicit). Off gives the unsteady Stokes
    /// (Brinkman) equations.
    pub convection: bool,
    /// Second-order no-slip closure for the velocity tangential to a wall (quadratic
    /// extrapolation through the wall, applied as a deferred correction). Off gives the
    /// classic half-cell linear closure of OpenFOAM's `noSlip`.
    pub second_order_walls: bool,
    /// Rotational form of the incremental pressure correction (Timmermans et al. 1996,
    /// Guermond & Shen 2004): p^{n+1} = p^n + φ − ρν ∇·(εu*)/ε². It removes the viscous
    /// splitting error (exactly in periodic flow), so large time steps (ν Δt/h² ≫ 1)
    /// converge to the steady state in few steps; the steady fixed point is the same.
    pub rotational: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            pressure_tolerance: 1e-10,
            momentum_tolerance: 1e-10,
            max_linear_iterations: 1000,
            smoothing_sweeps: 2,
            convection: true,
            second_order_walls: true,
            rotational: true,
        }
    }
}

impl SolverSettings {
    fn validate(&self) -> Result<()> {
        Check::new("settings.pressure_tolerance", "1", self.pressure_tolerance)
            .between_open(0.0, 1.0)?;
        Check::new("settings.momentum_tolerance", "1", self.momentum_tolerance)
            .between_open(0.0, 1.0)?;
        Check::new(
            "settings.max_linear_iterations",
            "1",
            self.max_linear_iterations as f64,
        )
        .within(1.0, 1e7)?;
        Check::new(
            "settings.smoothing_sweeps",
            "1",
            self.smoothing_sweeps as f64,
        )
        .within(1.0, 20.0)?;
        Ok(())
    }
}

fn zero_vec() -> Vec3 {
    Vec3::zeros()
}

/// Everything the fluid solver needs besides the walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidConfig {
    /// The grid (periodic axes have no boundary conditions).
    pub grid: Grid,
    /// Dynamic viscosity η, Pa s.
    pub viscosity: f64,
    /// Density ρ_f, kg/m³.
    pub density: f64,
    /// Inlets and outlets; every other non-periodic face is a no-slip wall.
    pub boundaries: Vec<Boundary>,
    /// Porous zones (Darcy sinks).
    #[serde(default)]
    pub porous: Vec<PorousZone>,
    /// Body force on the fluid, N/m³, entering like −∇p (ε f in the momentum equation):
    /// e.g. the mean pressure gradient that drives a periodic channel (f = −dp/dx), or
    /// ρ_f g.
    #[serde(default = "zero_vec")]
    pub body_force: Vec3,
    /// Numerical settings.
    #[serde(default)]
    pub settings: SolverSettings,
}

impl FluidConfig {
    /// A configuration with no boundaries (all non-periodic faces are walls), no porous
    /// zone, no body force and default settings.
    pub fn new(grid: Grid, viscosity: f64, density: f64) -> Self {
        Self {
            grid,
            viscosity,
            density,
            boundaries: Vec::new(),
            porous: Vec::new(),
            body_force: Vec3::zeros(),
            settings: SolverSettings::default(),
        }
    }

    /// Adds a boundary condition.
    pub fn with_boundary(mut self, boundary: Boundary) -> Self {
        self.boundaries.push(boundary);
        self
    }

    /// Adds a porous zone.
    pub fn with_porous(mut self, zone: PorousZone) -> Self {
        self.porous.push(zone);
        self
    }

    /// Sets the body force, N/m³.
    pub fn with_body_force(mut self, force: Vec3) -> Self {
        self.body_force = force;
        self
    }

    /// Sets the numerical settings.
    pub fn with_settings(mut self, settings: SolverSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Checks the parameters and the consistency of the boundary conditions.
    pub(crate) fn validate(&self) -> Result<()> {
        let g = &self.grid;
        g.check_size()?;
        const AXES: [&str; 3] = ["x", "y", "z"];
        for a in 0..3 {
            Check::new(&format!("grid.lo.{}", AXES[a]), "m", g.lo[a]).finite()?;
            Check::new(&format!("grid.hi.{}", AXES[a]), "m", g.hi[a]).finite()?;
            let extent = g.hi[a] - g.lo[a];
            Check::new(&format!("grid.hi.{0} - grid.lo.{0}", AXES[a]), "m", extent).positive()?;
            if g.cells[a] == 0 {
                return Err(Error::Invalid {
                    parameter: "grid.cells".into(),
                    reason: format!(
                        "axis {} has 0 cells: the cell is larger than the domain ({extent:e} m along {}); at least \
                         1 cell per axis is needed",
                        AXES[a], AXES[a]
                    ),
                });
            }
        }
        Check::new("viscosity", "Pa s", self.viscosity).positive()?;
        Check::new("density", "kg/m^3", self.density).positive()?;
        for a in 0..3 {
            Check::new(
                &format!("body_force.{}", AXES[a]),
                "N/m^3",
                self.body_force[a],
            )
            .finite()?;
        }
        self.settings.validate()?;
        let mut taken: [Option<usize>; 6] = [None; 6];
        for (i, b) in self.boundaries.iter().enumerate() {
            let f = b.face();
            let name = format!("boundaries[{i}] ({} on {f})", b.kind());
            if g.periodic[f.axis()] {
                return Err(Error::Invalid {
                    parameter: name,
                    reason: format!(
                        "face {f} is on a periodic axis ({}); remove the condition or the periodicity",
                        AXES[f.axis()]
                    ),
                });
            }
            if let Some(j) = taken[f.index()] {
                return Err(Error::Invalid {
                    parameter: name,
                    reason: format!(
                        "face {f} already has a condition (boundaries[{j}]); one condition per face"
                    ),
                });
            }
            taken[f.index()] = Some(i);
            match b {
                Boundary::VelocityInlet { velocity, .. } => {
                    velocity.validate(&format!("{name}.velocity"), "m/s")?
                }
                Boundary::PressureInlet { pressure, .. } => {
                    pressure.validate(&format!("{name}.pressure"), "Pa")?
                }
                Boundary::PressureOutlet { pressure, .. } => {
                    Check::new(&format!("{name}.pressure"), "Pa", *pressure).finite()?;
                }
            }
        }
        let inlets: Vec<String> = self
            .boundaries
            .iter()
            .filter(|b| b.is_inlet())
            .map(|b| format!("{} on {}", b.kind(), b.face()))
            .collect();
        let has_outlet = self
            .boundaries
            .iter()
            .any(|b| matches!(b, Boundary::PressureOutlet { .. }));
        if !inlets.is_empty() && !has_outlet {
            return Err(Error::Invalid {
                parameter: "boundaries".into(),
                reason: format!(
                    "no outlet: the {} need(s) a PressureOutlet on another face (the pressure reference through which \
                     the fluid leaves)",
                    inlets.join(", ")
                ),
            });
        }
        // outlets at different pressures drive a flow through faces that are all called
        // outlets: the pressure drop and the flux of the run would be undefined
        let outlets: Vec<(Face, f64)> = self
            .boundaries
            .iter()
            .filter_map(|b| match b {
                Boundary::PressureOutlet { face, pressure } => Some((*face, *pressure)),
                _ => None,
            })
            .collect();
        if outlets.iter().any(|o| o.1 != outlets[0].1) {
            let list: Vec<String> = outlets
                .iter()
                .map(|(f, p)| format!("{f} at {p:e} Pa"))
                .collect();
            return Err(Error::Invalid {
                parameter: "boundaries".into(),
                reason: format!(
                    "pressure outlets at different pressures ({}): give the upstream face as a PressureInlet",
                    list.join(", ")
                ),
            });
        }
        for (i, z) in self.porous.iter().enumerate() {
            for a in 0..3 {
                Check::new(&format!("porous[{i}].lo.{}", AXES[a]), "m", z.lo[a]).finite()?;
                Check::new(
                    &format!("porous[{i}].hi.{0} - porous[{i}].lo.{0}", AXES[a]),
                    "m",
                    z.hi[a] - z.lo[a],
                )
                .positive()?;
            }
            Check::new(&format!("porous[{i}].resistance"), "1/m", z.resistance).positive()?;
        }
        Ok(())
    }
}

/// A uniform grid with cubic-ish cells of edge `cell` (m): `round(extent/cell)` cells per
/// axis. A cell larger than the domain along an axis is an error naming the axis.
pub fn uniform_grid(lo: Vec3, hi: Vec3, cell: f64, periodic: [bool; 3]) -> Result<Grid> {
    Check::new("cell size", "m", cell).positive()?;
    let mut cells = [0usize; 3];
    for a in 0..3 {
        let extent = hi[a] - lo[a];
        Check::new(
            &format!("domain extent along {}", ["x", "y", "z"][a]),
            "m",
            extent,
        )
        .positive()?;
        if cell > extent * (1.0 + 1e-9) {
            return Err(Error::OutOfRange {
                parameter: "cell size".into(),
                unit: "m",
                value: cell,
                valid: format!(
                    "<= the domain extent along {} ({extent:e} m)",
                    ["x", "y", "z"][a]
                ),
            });
        }
        cells[a] = ((extent / cell).round() as usize).max(1);
    }
    Grid::new(lo, hi, cells, periodic)
}

/// What one transient step or one steady solve did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Pressure iterations: PCG iterations of the Poisson solve (transient), or outer
    /// Schur-complement CG iterations summed over the outer loop (steady).
    pub pressure_iterations: usize,
    /// Momentum PCG iterations, summed over the three components (and, for a steady
    /// solve, over all inner solves).
    pub momentum_iterations: usize,
    /// Outer iterations of a steady solve (1 for a transient step).
    pub outer_iterations: usize,
    /// Transient: final relative residual of the pressure solve. Steady: relative change
    /// of the velocity over the last outer iteration (max |Δu| / max |u|).
    pub residual: f64,
    /// max over cells of |∇·(ε u) + ∂ε/∂t|, 1/s, after the step.
    pub max_divergence: f64,
    /// `max_divergence` relative to the largest cell throughflow (max over cells of the
    /// summed |ε u_f A_f| of its faces, divided by the cell volume): ~1e-12 or less means
    /// mass is conserved to round-off and solver tolerance.
    pub relative_divergence: f64,
    /// Transient steps taken for this step: more than 1 when the step exceeded the
    /// explicit convection's bound (`FluidSolver::convective_time_step`); 0 for a steady
    /// solve.
    pub substeps: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integral of a ramp and hold against hand values: a ramp 0 → 2 over 1 s then
    /// 2 held: ∫₀^1.5 = 1 + 1 = 2; inside one piece ∫_{0.25}^{0.75} = 0.5 (the mean 1 over
    /// 0.5 s); before the first knot the first value is held; an empty interval is 0.
    #[test]
    fn schedule_integral_is_exact_for_pieces() {
        let s = Schedule::new(vec![0.0, 1.0], vec![0.0, 2.0]).unwrap();
        assert!((s.integral(0.0, 1.5) - 2.0).abs() < 1e-15);
        assert!((s.integral(0.25, 0.75) - 0.5).abs() < 1e-15);
        let late = Schedule::new(vec![1.0, 2.0], vec![3.0, 3.0]).unwrap();
        assert!((late.integral(0.0, 1.0) - 3.0).abs() < 1e-15);
        assert_eq!(s.integral(1.0, 1.0), 0.0);
        assert_eq!(s.integral(2.0, 1.0), 0.0);
    }
}
