//! Brownian noise of lubricated pairs (issue 27 §1, `colloidem_core::pair_noise`): the
//! relative diffusivity of pairs near contact, their separation distribution in a pair
//! potential, and determinism.

use std::f64::consts::PI;

use colloidem_core::Vec3;
use colloidem_core::brownian::Brownian;
use colloidem_core::colloid::{Family, PairGeometry};
use colloidem_core::domain::Domain;
use colloidem_core::flow::Flow;
use colloidem_core::interactions::{InteractionSpec, StericSpec};
use colloidem_core::materials;
use colloidem_core::properties::WaterConfig;
use colloidem_core::simulation::{LubricationSpec, Simulation, SimulationConfig};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;

/// Diameter of the spheres, m.
const DIAMETER: f64 = 500e-9;

/// The damper's minimum gap, m.
const MIN_GAP: f64 = 1e-9;

/// Pairs of spheres of [`DIAMETER`] in a periodic box of water at 20 °C at rest, one pair
/// per cell of a cubic lattice of `per_side`³ cells of 12 radii, the k-th pair along x at
/// gap `gap(k)`, with implicit lubrication (range a/2), steps of `dt_over_tau` × m/γ.
struct Pairs {
    sim: Simulation,
    /// m/γ of a sphere, s.
    tau: f64,
    /// γ = 6πηa, N s/m.
    gamma: f64,
    kt: f64,
    viscosity: f64,
}

impl Pairs {
    fn new(
        per_side: usize,
        gap: &dyn Fn(usize) -> f64,
        dt_over_tau: f64,
        seed: u64,
        interactions: Option<InteractionSpec>,
    ) -> Self {
        let a = 0.5 * DIAMETER;
        let species = Species::hard("p", DIAMETER, materials::get("aps").unwrap()).unwrap();
        let medium = WaterConfig::new(kelvin(20.0), 100.0);
        let water = medium.resolve().unwrap();
        let gamma = 6.0 * PI * water.viscosity * a;
        let tau = species.mass() / gamma;
        let spacing = 12.0 * a;
        let side = per_side as f64 * spacing;
        let config = SimulationConfig {
            medium,
            species: vec![species],
            walls: Vec::new(),
            domain: Domain::new(Vec3::zeros(), Vec3::repeat(side), [true; 3]).unwrap(),
            interactions,
            lubrication: Some(LubricationSpec {
                min_gap: MIN_GAP,
                range: None,
                explicit: false,
            }),
            flow: Some(Flow::Quiescent),
            gravity: Vec3::zeros(),
            dt: dt_over_tau * tau,
            seed,
            skin: Some(0.5 * a),
            // the Hertz bound is far below these steps; no two spheres touch
            allow_unstable_dt: true,
            inertia_scale: 1.0,
            events: None,
            brownian: Brownian::On,
            wall_mobility: Default::default(),
        };
        let mut sim = Simulation::new(config).unwrap();
        let mut x = Vec::new();
        for i in 0..per_side {
            for j in 0..per_side {
                for k in 0..per_side {
                    let c = (Vec3::new(i as f64, j as f64, k as f64) + Vec3::repeat(0.5)) * spacing;
                    let half = Vec3::new(a + 0.5 * gap(x.len() / 2), 0.0, 0.0);
                    x.extend([c - half, c + half]);
                }
            }
        }
        sim.add_particles(0, &x, None).unwrap();
        let kt = sim.water().thermal_energy();
        Self {
            sim,
            tau,
            gamma,
            kt,
            viscosity: water.viscosity,
        }
    }

    /// Each pair's gap (m), pairs by id (ids 2k and 2k + 1).
    fn gaps(&self) -> Vec<f64> {
        let p = self.sim.particles();
        let domain = self.sim.config().domain;
        let mut at = vec![Vec3::zeros(); p.len()];
        for k in 0..p.len() {
            at[p.id[k] as usize] = p.x[k];
        }
        at.chunks(2)
            .map(|c| domain.minimum_image(c[1] - c[0]).norm() - DIAMETER)
            .collect()
    }

    /// m* u²/kT of each pair, u the relative velocity along the line of centres and m* =
    /// m/2.
    fn relative_energies(&self) -> Vec<f64> {
        let p = self.sim.particles();
        let domain = self.sim.config().domain;
        let mut at = vec![(Vec3::zeros(), Vec3::zeros(), 0.0); p.len()];
        for k in 0..p.len() {
            at[p.id[k] as usize] = (p.x[k], p.v[k], p.mass[k]);
        }
        at.chunks(2)
            .map(|c| {
                let n = domain.minimum_image(c[1].0 - c[0].0).normalize();
                0.5 * c[0].2 * (c[1].1 - c[0].1).dot(&n).powi(2) / self.kt
            })
            .collect()
    }

    /// kT over the pair's resistance along the line of centres at gap `h`: the squeeze
    /// film 6πηR*²/h (R* = a/2, held below the minimum gap) in parallel with the two
    /// Stokes drags in series, γ/2.
    fn relative_diffusivity(&self, h: f64) -> f64 {
        let r = 0.25 * DIAMETER;
        let c = 6.0 * PI * self.viscosity * r * r / h.max(MIN_GAP);
        self.kt / (0.5 * self.gamma + c)
    }
}

fn mean_and_error(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The relative diffusivity along the line of centres of lubricated 500 nm spheres at a
/// gap of 25 nm (0.1 a; squeeze film 5 times the drags' γ/2) is kT/(γ/2 + 6πηR*²/h)
/// within 5 %, and their relative normal velocity u has m* ⟨u²⟩ = kT at the end of the
/// steps within 3 % (4.4e4 samples, independent at these windows: standard error 0.7 %,
/// asserted below 0.75 %), at steps of 100 m/γ (X = 300: one-step windows, 0.9 nm rms) and of m/6γ
/// (X = 0.5, the relative motion's relaxation time one step: windows of 200 steps, 0.5
/// nm rms, against the Ornstein–Uhlenbeck 2D(t − τ(1 − e^{−t/τ}))). Each sample is the
/// square of a window's gap change over 2D(h₀)(…) at its starting gap h₀; 2197 pairs, 20
/// windows: 4.4e4 samples, standard error 0.7 % (asserted below 1.25 %, so 5 % is at
/// least 4 of them); the gaps stay within 15–40 nm, small changes against themselves.
/// Measured 1.014 ± 0.007 and 1.003 ± 0.007 (m* ⟨u²⟩/kT 1.003 ± 0.007 at both). Checked to fail without the pair noise
/// (ratio 0.0004 at 100 m/γ, 0.114 at m/6γ) and with the unsplit damper variance
/// (kT/m*)(1 − e^{−2x_c}) in both half kicks (1.085 ± 0.007 at m/6γ; at 100 m/γ the
/// relative diffusion is so large that pairs collide at the second step and the run
/// stops).
#[test]
fn relative_diffusivity_is_kt_over_the_pair_resistance() {
    for (dt_over_tau, window, windows, warm) in [(100.0, 1, 20, 2), (1.0 / 6.0, 200, 20, 60)] {
        let mut pairs = Pairs::new(13, &|_| 25e-9, dt_over_tau, 11, None);
        let dt = pairs.sim.config().dt;
        let t = window as f64 * dt;
        // the relative motion's relaxation time m*/(γ/2 + c) at 25 nm
        let resistance = pairs.kt / pairs.relative_diffusivity(25e-9);
        let tau = 0.5 * pairs.tau * pairs.gamma / resistance;
        let shape = t - tau * (-(-t / tau).exp_m1());
        pairs.sim.step(warm).unwrap();
        let (mut samples, mut energies) = (Vec::new(), Vec::new());
        for _ in 0..windows {
            let before = pairs.gaps();
            pairs.sim.step(window).unwrap();
            for (h0, h1) in before.iter().zip(pairs.gaps()) {
                samples.push((h1 - h0).powi(2) / (2.0 * pairs.relative_diffusivity(*h0) * shape));
            }
            energies.extend(pairs.relative_energies());
        }
        let (ratio, err) = mean_and_error(&samples);
        let (energy, e_err) = mean_and_error(&energies);
        println!("dt = {dt_over_tau:.4} m/γ: m* u²/kT = {energy:.4} ± {e_err:.4}");
        assert!(
            e_err < 0.0075 && (energy - 1.0).abs() < 0.03,
            "equipartition: {energy}"
        );
        let gaps = pairs.gaps();
        let (lo, hi) = gaps
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), g| (l.min(*g), h.max(*g)));
        println!(
            "dt = {dt_over_tau:.4} m/γ: D/(kT/ζ) = {ratio:.4} ± {err:.4}, gaps {lo:.3e}..{hi:.3e} m"
        );
        assert!(err < 0.0125, "too few samples");
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "dt = {dt_over_tau} m/γ: {ratio}"
        );
    }
}

/// Hamaker constant of the test's well, J.
const HAMAKER: f64 = 3e-20;

/// The confining pair law of [`separation_distribution_is_boltzmann`]: van der Waals
/// (Derjaguin, A = 3e-20 J) and a steric power law ε (σ/r)^n, ε = 5 kT, σ = 2a + 8 nm,
/// n = σ/2 nm: a well of −14.3 kT at a gap of 8.1 nm, 39 kT below the barrier at 2 nm and
/// 13 kT below its value at the damper's range.
fn well(kt: f64) -> InteractionSpec {
    let sigma = DIAMETER + 8e-9;
    InteractionSpec {
        families: vec![Family::Vdw, Family::Steric],
        hamaker_pp: Some(HAMAKER),
        steric: Some(StericSpec {
            strength: 5.0 * kt,
            sigma,
            exponent: sigma / 2e-9,
        }),
        ..InteractionSpec::default()
    }
}

/// The separation distribution of lubricated pairs in the well of [`well`] is the
/// Boltzmann distribution r² exp(−U(h)/kT) (r = 2a + h, the relative coordinate's
/// radial density) within its sampling error: per-bin z-scores, 1 nm bins from 5 to
/// 20 nm (99.8 % of the mass), each |z| < 4, and their χ² = Σ z² below 40 (15 bins: the
/// 99.97 % point of χ²₁₅; the bins share the normalisation, so it is conservative;
/// measured 9.5, max |z| 1.7). The standard errors are over the 1000 pairs, which are
/// independent: each pair's fraction of its samples in each bin, every 10 steps over
/// 20000 steps of 10 m/γ (20 relaxation times of the well), the pairs started at gaps
/// drawn from the distribution itself. In the long-step regime (X ≈ 30–90), where the
/// separation follows Brownian dynamics with D_n = kT/(γ/2 + c(h)) and the drift matters
/// fully: a step moves the gap by 0.15 nm, against the steric decay of 2 nm (at 20 m/γ,
/// 0.2 nm, the bin at the steric wall was 3.5 % high, z = 4). Checked to fail without
/// the pair drift (max |z| 18: too much weight at small gaps), without its 2(D_n − D_t)/r
/// term (max |z| 20: too much at large gaps, the two terms of similar size with opposite
/// signs here) and without the response correction (max |z| 14: too narrow).
#[test]
fn separation_distribution_is_boltzmann() {
    let medium = WaterConfig::new(kelvin(20.0), 100.0);
    let water = medium.resolve().unwrap();
    let kt = water.thermal_energy();
    let spec = well(kt);
    let (lo, width, bins) = (5e-9, 1e-9, 15);
    let aps = materials::get("aps").unwrap();
    let a = 0.5 * DIAMETER;
    let law = spec
        .pair_law(
            &aps,
            &aps,
            &water,
            PairGeometry::sphere_sphere(a, a).unwrap(),
        )
        .unwrap()
        .law;
    let u0 = law.energy(8.1e-9);
    let boltzmann = |h: f64| (2.0 * a + h).powi(2) * (-(law.energy(h) - u0) / kt).exp();
    // expected: ∫ r² e^{−U/kT} over each bin (400 points), normalised over the bins
    let mut expected: Vec<f64> = (0..bins)
        .map(|b| {
            (0..400)
                .map(|k| boltzmann(lo + width * (b as f64 + (k as f64 + 0.5) / 400.0)))
                .sum::<f64>()
        })
        .collect();
    let total: f64 = expected.iter().sum();
    expected.iter_mut().for_each(|e| *e /= total);
    // the pairs start at gaps drawn from the same distribution (its inverse on 3–40 nm
    // at quantiles of the golden-ratio sequence), so that only the velocities need warming
    let grid: Vec<f64> = (0..=37_000).map(|k| 3e-9 + 1e-12 * k as f64).collect();
    let mut cdf = vec![0.0];
    for w in grid.windows(2) {
        let last = *cdf.last().unwrap();
        cdf.push(last + boltzmann(0.5 * (w[0] + w[1])));
    }
    let end = *cdf.last().unwrap();
    let start = |k: usize| {
        let q = (0.5 + k as f64 * 0.5 * (5f64.sqrt() - 1.0)).fract() * end;
        grid[cdf.partition_point(|c| *c < q).min(grid.len() - 1)]
    };
    let mut pairs = Pairs::new(10, &start, 10.0, 23, Some(spec.clone()));
    pairs.sim.step(200).unwrap();
    let n_pairs = pairs.gaps().len();
    let mut counts = vec![vec![0u32; bins]; n_pairs];
    for _ in 0..2000 {
        pairs.sim.step(10).unwrap();
        for (c, h) in counts.iter_mut().zip(pairs.gaps()) {
            let b = ((h - lo) / width).floor();
            if (0.0..bins as f64).contains(&b) {
                c[b as usize] += 1;
            }
        }
    }
    let fractions: Vec<Vec<f64>> = counts
        .iter()
        .map(|c| {
            let n: u32 = c.iter().sum();
            c.iter().map(|&k| k as f64 / n as f64).collect()
        })
        .collect();
    let mut chi2 = 0.0;
    let mut worst = 0.0f64;
    for b in 0..bins {
        let per_pair: Vec<f64> = fractions.iter().map(|f| f[b]).collect();
        let (mean, err) = mean_and_error(&per_pair);
        let z = (mean - expected[b]) / err;
        println!(
            "{:4.1} nm: {mean:.5} ± {err:.5} against {:.5}: z = {z:+.2}",
            (lo + width * b as f64) * 1e9,
            expected[b]
        );
        chi2 += z * z;
        worst = worst.max(z.abs());
    }
    println!("chi2 = {chi2:.2} over {bins} bins, max |z| = {worst:.2}");
    assert!(worst < 4.0 && chi2 < 40.0, "max |z| {worst}, chi2 {chi2}");
}

fn bits(sim: &Simulation) -> Vec<u64> {
    let p = sim.particles();
    (0..p.len())
        .flat_map(|k| [p.x[k], p.v[k], p.w[k]])
        .flat_map(|v| [v.x, v.y, v.z])
        .map(f64::to_bits)
        .chain(p.id.iter().copied())
        .collect()
}

/// With the pair noise on, 1 and 2 threads give bit-identical trajectories (2197 pairs in
/// the well of [`well`], 4394 particles: above the parallel threshold of the passes and of
/// the force loop, reordered along the Morton curve at the first step; 30 steps of 10
/// m/γ), and a run restarted from a checkpoint continues bit-identically (15 + 15 steps
/// against 30, compared through the whole checkpoint). Checked to fail with the thread
/// count mixed into the pair noise's key, and with the key's step counted from the
/// simulation's construction instead of the run's steps.
#[test]
fn pair_noise_is_the_same_for_any_thread_count_and_after_a_restart() {
    let kt = WaterConfig::new(kelvin(20.0), 100.0)
        .resolve()
        .unwrap()
        .thermal_energy();
    let build = || {
        Pairs::new(
            13,
            &|k| 6e-9 + 1e-10 * (k % 40) as f64,
            10.0,
            5,
            Some(well(kt)),
        )
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut pairs = build();
                pairs.sim.step(30).unwrap();
                bits(&pairs.sim)
            })
    };
    let one = run(1);
    assert!(one == run(2), "the trajectory depends on the thread count");
    let mut pairs = build();
    pairs.sim.step(15).unwrap();
    let ckpt = pairs.sim.checkpoint();
    let mut restored = Simulation::from_checkpoint(pairs.sim.config().clone(), ckpt).unwrap();
    pairs.sim.step(15).unwrap();
    restored.step(15).unwrap();
    assert!(
        bits(&restored) == bits(&pairs.sim),
        "the restart changed the trajectory"
    );
    assert_eq!(restored.checkpoint(), pairs.sim.checkpoint());
    assert!(bits(&pairs.sim) == one);
}
