//! The configuration of a run: the DEM's [`SimulationConfig`] and, when the run is
//! coupled, its [`FluidSetup`]. One medium: the fluid's viscosity and density must be the
//! DEM medium's (the drag uses the DEM's, the fluid solve its own; two media would
//! disagree silently).

use colloidem_core::error::{Error, Result};
use colloidem_core::properties::water::Water;
use colloidem_core::simulation::{SimulationConfig, WallSpec};
use colloidem_core::walls::Wall;
use colloidem_fluid::coupling::CouplingConfig;
use colloidem_fluid::solver::{FluidConfig, FluidSolver};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The fluid of a coupled run: the solver's configuration, the walls that make its solid
/// cells and the coupling settings (stored under `"fluid"` in a run file's `/config`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSetup {
    /// The finite-volume solver (grid, boundaries, porous zones, settings).
    pub fluid: FluidConfig,
    /// Walls whose cells are solid.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Drag law, voidage, smoothing, exchange interval.
    pub coupling: CouplingConfig,
}

impl FluidSetup {
    /// The finite-volume solver of this setup: its configuration with the walls' cells
    /// solid (at rest, not yet solved).
    pub fn solver(&self) -> Result<FluidSolver> {
        let walls = self
            .walls
            .iter()
            .map(|w| Wall::new(w.name.clone(), w.shape.clone()))
            .collect::<Result<Vec<_>>>()?;
        FluidSolver::new(self.fluid.clone(), &walls)
    }

    /// Refuses a fluid whose viscosity or density is not the medium's (relative 1e-12:
    /// the same correlation evaluated twice agrees to round-off).
    pub fn check_medium(&self, water: &Water) -> Result<()> {
        let celsius = water.temperature - 273.15;
        for (what, unit, fluid, medium) in [
            ("viscosity", "Pa s", self.fluid.viscosity, water.viscosity),
            ("density", "kg/m^3", self.fluid.density, water.density),
        ] {
            if (fluid - medium).abs() > 1e-12 * medium.abs() {
                return Err(Error::Invalid {
                    parameter: "fluid".into(),
                    reason: format!(
                        "its {what} {fluid:e} {unit} differs from the simulation's medium ({medium:e} {unit} at \
                         {celsius} °C): build the fluid with the simulation's medium (one medium per run)"
                    ),
                });
            }
        }
        Ok(())
    }

    /// Whether a fluid of configuration `fluid` with `walls` can continue this one's state (flow, voidage,
    /// exchange fields, held drags): the same grid and the same walls. Its boundary
    /// conditions may differ (a backwash after a filtration).
    pub fn continues(&self, fluid: &FluidConfig, walls: &[WallSpec]) -> bool {
        let json = |w: &[WallSpec]| serde_json::to_value(w).ok();
        self.fluid.grid == fluid.grid && json(&self.walls) == json(walls)
    }
}

/// A run's configuration: the DEM and, coupled, its fluid. Its JSON form is the run
/// file's `/config`: the DEM configuration's keys with the fluid under `"fluid"`.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// Medium, species, walls, domain, colloid forces, lubrication, step, seed, events.
    pub simulation: SimulationConfig,
    /// The coupled fluid (None: a DEM-only run, or one with a prescribed flow).
    pub fluid: Option<FluidSetup>,
}

impl RunConfig {
    /// Parses the JSON form; an error names the field it is about (its path), e.g.
    /// `invalid configuration: fluid.grid.cells[0]: invalid value: -8`.
    pub fn from_json(json: &str) -> Result<Self> {
        let mut value: Value = parse("configuration", json)?;
        let fluid = value.as_object_mut().and_then(|o| o.remove("fluid"));
        let simulation = from_value("configuration", value)?;
        let fluid = match fluid {
            None | Some(Value::Null) => None,
            Some(f) => Some(from_value("configuration: fluid", f)?),
        };
        Ok(Self { simulation, fluid })
    }

    /// The JSON form (exact floats: it round-trips through [`RunConfig::from_json`]),
    /// the DEM keys in their declaration order and the fluid last.
    pub fn to_json(&self) -> String {
        // (serialising plain structs and numbers cannot fail)
        let dem = serde_json::to_string(&self.simulation).unwrap_or_default();
        match &self.fluid {
            None => dem,
            Some(f) => format!(
                "{},\"fluid\":{}}}",
                dem.strip_suffix('}').unwrap_or(&dem),
                serde_json::to_string(f).unwrap_or_default()
            ),
        }
    }
}

/// Deserializes `json`; an error names the field (its path) and what was expected,
/// without serde's position in the text.
pub fn parse<T: DeserializeOwned>(what: &str, json: &str) -> Result<T> {
    let mut de = serde_json::Deserializer::from_str(json);
    serde_path_to_error::deserialize(&mut de).map_err(|e| invalid(what, e))
}

fn from_value<T: DeserializeOwned>(what: &str, value: Value) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| invalid(what, e))
}

fn invalid(what: &str, e: serde_path_to_error::Error<serde_json::Error>) -> Error {
    let path = e.path().to_string();
    let text = e.into_inner().to_string();
    let reason = match text.rfind(" at line ") {
        Some(k) => &text[..k],
        None => &text,
    };
    Error::Invalid {
        parameter: if path == "." || path.is_empty() {
            what.to_string()
        } else {
            format!("{what}: {path}")
        },
        reason: reason.to_string(),
    }
}
