//! Configuration types: faces, schedules, serde; accessors of the solver.

mod common;

use colloidem_core::Vec3;
use colloidem_fluid::Grid;
use colloidem_fluid::solver::{Boundary, Face, FluidConfig, FluidSolver, PorousZone, Schedule};
use common::{MU, RHO};

#[test]
fn faces_parse_and_print() {
    for f in Face::ALL {
        assert_eq!(f.name().parse::<Face>().unwrap(), f);
        assert_eq!(f.to_string(), f.name());
        assert_eq!(Face::new(f.axis(), f.upper()), f);
        let json = serde_json::to_string(&f).unwrap();
        assert_eq!(json, format!("\"{}\"", f.name()));
        assert_eq!(serde_json::from_str::<Face>(&json).unwrap(), f);
    }
    assert_eq!("-y".parse::<Face>().unwrap(), Face::YMinus);
    assert_eq!("zmax".parse::<Face>().unwrap(), Face::ZPlus);
    assert_eq!(
        serde_json::from_str::<Face>("\"XPlus\"").unwrap(),
        Face::XPlus
    );
    let m = "w+".parse::<Face>().unwrap_err().to_string();
    assert!(m.contains("\"x-\""), "{m}");
}

#[test]
fn schedules_are_piecewise_linear_and_constant_beyond_the_ends() {
    // the study's backwash ramp, start (ms → mm/s): 0–0.5 ramp 0 → 4.5, hold, ramp → 22.5
    let s = Schedule::new(
        vec![0.0, 0.5e-3, 2.5e-3, 3e-3],
        vec![0.0, 4.5e-3, 4.5e-3, 22.5e-3],
    )
    .unwrap();
    assert_eq!(s.value(-1.0), 0.0);
    assert!((s.value(0.25e-3) - 2.25e-3).abs() < 1e-18);
    assert_eq!(s.value(1e-3), 4.5e-3);
    assert!((s.value(2.75e-3) - 13.5e-3).abs() < 1e-15);
    assert_eq!(s.value(1.0), 22.5e-3);
    assert_eq!(Schedule::constant(3.0).value(7.0), 3.0);
    assert_eq!(Schedule::from(2.0), Schedule::constant(2.0));
}

#[test]
fn configuration_round_trips_through_json() {
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(1e-4, 2e-5, 5e-6),
        [20, 4, 1],
        [false, false, true],
    )
    .unwrap();
    let cfg = FluidConfig::new(grid, MU, RHO)
        .with_boundary(Boundary::PressureInlet {
            face: Face::XMinus,
            pressure: Schedule::constant(1e3),
        })
        .with_boundary(Boundary::PressureOutlet {
            face: Face::XPlus,
            pressure: 0.0,
        })
        .with_porous(PorousZone {
            lo: Vec3::new(5e-5, 0.0, 0.0),
            hi: Vec3::new(6e-5, 2e-5, 5e-6),
            resistance: 2.4e9,
        });
    let json = serde_json::to_string(&cfg).unwrap();
    let back: FluidConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, cfg);
    // the shape the Python layer writes (defaults for body_force and settings)
    let py = r#"{"grid": {"lo": [0, 0, 0], "hi": [1e-4, 2e-5, 5e-6], "cells": [20, 4, 1], "periodic": [false, false, true]},
        "viscosity": 1e-3, "density": 1000.0,
        "boundaries": [{"VelocityInlet": {"face": "x-", "velocity": {"times": [0.0], "values": [4.5e-3]}}},
                       {"PressureOutlet": {"face": "x+", "pressure": 0.0}}],
        "porous": []}"#;
    let cfg: FluidConfig = serde_json::from_str(py).unwrap();
    let s = FluidSolver::new(cfg, &[]).unwrap();
    assert_eq!(s.grid().cells, [20, 4, 1]);
}

#[test]
fn hydrostatic_box_has_the_body_force_as_pressure_gradient() {
    // closed box (walls everywhere, no inlet or outlet) under ρ g: the fluid stays at rest
    // and ∇p = ρ g; the pressure has zero mean (no pressure reference).
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(2e-5, 3e-5, 2e-5),
        [4, 6, 4],
        [false; 3],
    )
    .unwrap();
    let f = Vec3::new(0.0, -9.81e3, 0.0);
    let mut s = FluidSolver::new(FluidConfig::new(grid, MU, RHO).with_body_force(f), &[]).unwrap();
    s.solve_steady(1e-12, 20).unwrap();
    let umax = s
        .cell_velocity()
        .iter()
        .map(|u| u.norm())
        .fold(0.0, f64::max);
    assert!(umax < 1e-15, "{umax}");
    for g in s.pressure_gradient() {
        assert!((g - f).norm() < 1e-9 * f.norm(), "{g}");
    }
    let mean = s.pressure().iter().sum::<f64>() / s.pressure().len() as f64;
    assert!(mean.abs() < 1e-9, "{mean}");
    // and the same by transient steps
    let mut t = 0.0;
    for _ in 0..3 {
        s.step(1e-6, t).unwrap();
        t += 1e-6;
    }
    let umax = s
        .cell_velocity()
        .iter()
        .map(|u| u.norm())
        .fold(0.0, f64::max);
    assert!(umax < 1e-12, "{umax}");
}
