//! Unit tests of the force loop's pair models.

use super::*;

/// A model of two polystyrene spheres of radii `a`, `b` (mass density 1000 kg/m³)
/// with the damper of range a/2 and D_lub,min = 1 nm, for the step `dt`.
fn lubricated_model(a: f64, b: f64, dt: f64) -> (PairModel, (f64, f64)) {
    use crate::colloid::PairGeometry;
    use crate::materials::Mechanical;
    let ps = Mechanical {
        young: 3.6e9,
        poisson: 0.45,
        restitution: 0.6,
        friction: 0.5,
        rolling_friction: 0.01,
        density: 1000.0,
    };
    let mass = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * ps.density;
    let hertz = HertzPair::new(&ps, a, mass(a), &ps, b, mass(b)).unwrap();
    let geometry = PairGeometry::sphere_sphere(a, b).unwrap();
    let lub = Lubrication::new(1e-3, geometry, 1e-9, 0.5 * a).unwrap();
    let model =
        PairModel::new(hertz, None, None, Some(lub), 1e-26).with_damper(mass(a), mass(b), dt);
    (model, (mass(a), mass(b)))
}

/// At or below the minimum gap the model's ready-made damper is the one computed for
/// the pair, bit for bit, in either order of the masses; bodies of other masses, or
/// another step, get theirs computed (and differ).
#[test]
fn held_damper_at_the_minimum_gap_is_the_computed_one() {
    let (a, dt) = (2.5e-6, 1e-8);
    let (model, (m_a, m_b)) = lubricated_model(a, 1.5 * a, dt);
    let lub = model.lubrication.unwrap();
    let n = Vec3::new(0.0, 0.6, 0.8);
    let step = HalfStep::new(dt);
    let computed = |gap: f64, masses: (f64, f64), step: &HalfStep| {
        let at = lub.coefficient_and_inverse(gap);
        LubricatedPair::new(3, n, at, damper_masses(masses.0, masses.1), step)
    };
    for gap in [-2e-8, -1e-10, 0.0, 0.5e-9, 1e-9] {
        for masses in [(m_a, m_b), (m_b, m_a)] {
            let got = model.lubricated(&lub, (3, n), gap, masses, &step);
            assert_eq!(got, computed(gap, masses, &step), "gap {gap:e}");
            assert_eq!(got, computed(1e-9, masses, &step));
        }
    }
    // above the minimum gap, another mass and another step: computed
    let (m_c, other) = (2.0 * m_a, HalfStep::new(0.5 * dt));
    for (gap, masses, step) in [
        (3e-9, (m_a, m_b), &step),
        (0.0, (m_c, m_b), &step),
        (0.0, (m_a, m_b), &other),
    ] {
        let got = model.lubricated(&lub, (3, n), gap, masses, step);
        assert_eq!(got, computed(gap, masses, step));
        assert_ne!(got.hold, model.held.unwrap().pair.hold);
    }
}
