//! Bad input gives clear errors that name the parameter (with its unit and valid range)
//! or the location, and a failed step leaves the state as it was.

mod common;

use colloidem_core::Vec3;
use colloidem_core::walls::{Wall, WallShape};
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, Schedule, uniform_grid};
use common::{MU, RHO, UBAR};

fn channel_grid() -> Grid {
    Grid::new(
        Vec3::zeros(),
        Vec3::new(100e-6, 20e-6, 10e-6),
        [20, 4, 2],
        [false, false, true],
    )
    .unwrap()
}

fn inlet_outlet(grid: Grid) -> FluidConfig {
    FluidConfig::new(grid, MU, RHO)
        .with_boundary(Boundary::VelocityInlet {
            face: Face::XMinus,
            velocity: Schedule::constant(UBAR),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        })
}

fn message(r: Result<FluidSolver, colloidem_core::error::Error>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => {
            let m = e.to_string();
            eprintln!("{m}");
            m
        }
    }
}

#[test]
fn cells_larger_than_the_domain() {
    // a grid with no cell along an axis (e.g. built from a cell size larger than the
    // domain, bypassing Grid::new)
    let grid = Grid {
        lo: Vec3::zeros(),
        hi: Vec3::new(100e-6, 20e-6, 10e-6),
        cells: [20, 0, 2],
        periodic: [false; 3],
    };
    let m = message(FluidSolver::new(FluidConfig::new(grid, MU, RHO), &[]));
    assert!(
        m.contains("grid.cells") && m.contains("larger than the domain") && m.contains("y"),
        "{m}"
    );
    // the cell-size helper names the axis and the valid range
    let m = uniform_grid(
        Vec3::zeros(),
        Vec3::new(100e-6, 20e-6, 10e-6),
        15e-6,
        [false; 3],
    )
    .unwrap_err()
    .to_string();
    eprintln!("{m}");
    assert!(
        m.contains("cell size") && m.contains("1.5e-5 m") && m.contains("z"),
        "{m}"
    );
    assert_eq!(
        uniform_grid(
            Vec3::zeros(),
            Vec3::new(100e-6, 20e-6, 10e-6),
            5e-6,
            [false; 3]
        )
        .unwrap()
        .cells,
        [20, 4, 2]
    );
}

#[test]
fn geometry_that_blocks_the_inlet_is_reported_with_its_location() {
    // a plug across the whole channel at 40–50 µm
    let plug = Wall::new(
        "plug",
        WallShape::SolidBox {
            lo: Vec3::new(40e-6, -1e-6, -1e-6),
            hi: Vec3::new(50e-6, 21e-6, 11e-6),
        },
    )
    .unwrap();
    let m = message(FluidSolver::new(inlet_outlet(channel_grid()), &[plug]));
    assert!(
        m.contains("boundaries[0]") && m.contains("velocity inlet on x-"),
        "{m}"
    );
    assert!(
        m.contains("blocked") && m.contains("x ∈ [4e-5, 4.5e-5] m") && m.contains("'plug'"),
        "{m}"
    );
    // a wall covering the inlet face itself
    let lid = Wall::new(
        "lid",
        WallShape::SolidBox {
            lo: Vec3::new(-1e-6, -1e-6, -1e-6),
            hi: Vec3::new(4e-6, 21e-6, 11e-6),
        },
    )
    .unwrap();
    let m = message(FluidSolver::new(inlet_outlet(channel_grid()), &[lid]));
    assert!(
        m.contains("completely blocked") && m.contains("x-") && m.contains("'lid'"),
        "{m}"
    );
    // a partial blockage is fine
    let half = Wall::new(
        "half",
        WallShape::SolidBox {
            lo: Vec3::new(40e-6, -1e-6, -1e-6),
            hi: Vec3::new(50e-6, 10e-6, 11e-6),
        },
    )
    .unwrap();
    let mut s = FluidSolver::new(inlet_outlet(channel_grid()), &[half]).unwrap();
    s.solve_steady(1e-10, 100).unwrap();
    assert!((s.superficial_velocity() / UBAR - 1.0).abs() < 1e-8);
}

#[test]
fn inconsistent_boundary_conditions() {
    // no outlet
    let cfg = FluidConfig::new(channel_grid(), MU, RHO).with_boundary(Boundary::VelocityInlet {
        face: Face::XMinus,
        velocity: Schedule::constant(UBAR),
    });
    let m = message(FluidSolver::new(cfg, &[]));
    assert!(
        m.contains("no outlet") && m.contains("PressureOutlet"),
        "{m}"
    );
    // a condition on a periodic face
    let cfg = inlet_outlet(channel_grid()).with_boundary(Boundary::PressureOutlet {
        face: Face::ZPlus,
        pressure: 0.0,
    });
    let m = message(FluidSolver::new(cfg, &[]));
    assert!(m.contains("boundaries[2]") && m.contains("periodic"), "{m}");
    // two conditions on one face
    let cfg = inlet_outlet(channel_grid()).with_boundary(Boundary::PressureOutlet {
        face: Face::XMinus,
        pressure: 0.0,
    });
    let m = message(FluidSolver::new(cfg, &[]));
    assert!(m.contains("already has a condition"), "{m}");
    // a pressure-driven flow given as two outlets (an outlet passed as the inlet): the
    // pressure drop and flux would be undefined; two outlets at one pressure are fine
    let two = |p_in: f64| {
        FluidConfig::new(channel_grid(), MU, RHO)
            .with_boundary(Boundary::PressureOutlet {
                face: Face::XMinus,
                pressure: p_in,
            })
            .with_boundary(Boundary::PressureOutlet {
                face: Face::XPlus,
                pressure: 0.0,
            })
    };
    let m = message(FluidSolver::new(two(100.0), &[]));
    assert!(
        m.contains("different pressures")
            && m.contains("x- at 1e2 Pa")
            && m.contains("PressureInlet"),
        "{m}"
    );
    assert!(FluidSolver::new(two(0.0), &[]).is_ok());
    // a schedule whose times do not increase
    let bad = Schedule {
        times: vec![0.0, 1e-3, 1e-3],
        values: vec![0.0, UBAR, 2.0 * UBAR],
    };
    let cfg = FluidConfig::new(channel_grid(), MU, RHO)
        .with_boundary(Boundary::VelocityInlet {
            face: Face::XMinus,
            velocity: bad,
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        });
    let m = message(FluidSolver::new(cfg, &[]));
    assert!(
        m.contains("velocity.times")
            && m.contains("strictly increasing")
            && m.contains("times[2] = 1e-3 s"),
        "{m}"
    );
    assert!(Schedule::new(vec![0.0, 1.0], vec![1.0]).is_err());
    // physical parameters
    let m = message(FluidSolver::new(
        FluidConfig::new(channel_grid(), -1e-3, RHO),
        &[],
    ));
    assert!(
        m.contains("viscosity") && m.contains("Pa s") && m.contains("> 0"),
        "{m}"
    );
}

#[test]
fn bad_particle_fields_and_steps() {
    let mut s = FluidSolver::new(inlet_outlet(channel_grid()), &[]).unwrap();
    let n = s.grid().len();
    let ok_v = vec![Vec3::zeros(); n];
    let m = s
        .set_particle_fields(&vec![1.0; n - 1], &vec![0.0; n], &ok_v)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("voidage") && m.contains(&format!("{n} cells")),
        "{m}"
    );
    let mut eps = vec![1.0; n];
    eps[7] = 0.0;
    let m = s
        .set_particle_fields(&eps, &vec![0.0; n], &ok_v)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("voidage[7]") && m.contains("> 0 and <= 1"),
        "{m}"
    );
    let m = s.step(0.0, 0.0).unwrap_err().to_string();
    assert!(m.contains("dt") && m.contains("> 0 s"), "{m}");
}

#[test]
fn non_finite_residual_is_an_error_and_keeps_the_state() {
    let mut s = FluidSolver::new(inlet_outlet(channel_grid()), &[]).unwrap();
    s.step(1e-6, 0.0).unwrap();
    let (u0, p0) = (s.cell_velocity().to_vec(), s.pressure().to_vec());
    let n = s.grid().len();
    // finite inputs whose product K ⟨u_p⟩ overflows
    s.set_particle_fields(
        &vec![1.0; n],
        &vec![1e300; n],
        &vec![Vec3::new(1e300, 0.0, 0.0); n],
    )
    .unwrap();
    let m = s.step(1e-6, 1e-6).unwrap_err().to_string();
    eprintln!("{m}");
    assert!(
        m.contains("non-finite residual") && m.contains("momentum (x)") && m.contains("t = 2e-6 s"),
        "{m}"
    );
    assert_eq!(s.cell_velocity(), &u0[..]);
    assert_eq!(s.pressure(), &p0[..]);
    // with sane fields the solver carries on
    s.set_particle_fields(&vec![1.0; n], &vec![0.0; n], &vec![Vec3::zeros(); n])
        .unwrap();
    s.step(1e-6, 1e-6).unwrap();
}
