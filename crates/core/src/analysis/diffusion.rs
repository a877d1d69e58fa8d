//! Diffusion and deposition statistics (issue 27 §4): the mean-squared displacement of
//! particle trajectories, the diffusion coefficient fitted to it with its uncertainty,
//! and the single-collector efficiency η with its binomial confidence interval.
//!
//! **MSD.** Positions are `frames × particles` (the same particles in the same order in
//! every frame, e.g. sorted by id), unwrapped across periodic axes by summing each
//! step's minimum-image displacement (valid while a particle moves less than half the
//! period between frames). MSD(L) = ⟨|r(t + L) − r(t)|²⟩ over every particle and every
//! origin t, per axis.
//!
//! **D.** Least squares of MSD(t) = 2kDt + c over the chosen lags (k the number of axes
//! summed; c absorbs a position noise or the ballistic start), D the slope over 2k. The
//! MSD at overlapping origins and lags is correlated, so the residuals understate the
//! error: the uncertainty is the standard error of the same fit over B = min(n, 10)
//! disjoint groups of particles (particle k in group k mod B), independent when the
//! particles are.
//!
//! **η.** Of n particles released, k reach the collector: η = s k/n, with s the ratio of
//! the release area to the collector's projected area (1 when they are released over it),
//! and the Wilson (1927) score interval of k/n at confidence c, z = Φ⁻¹((1 + c)/2):
//!
//! ```text
//! (p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n),
//! ```
//!
//! which stays in [0, 1] and keeps its coverage at k = 0 or n, scaled by s.

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::domain::Domain;
use crate::error::{Check, Error, Result};

/// Unwrapped trajectories: `frames × particles` positions with periodic jumps removed.
fn unwrap(positions: &[Vec3], particles: usize, domain: Option<&Domain>) -> Vec<Vec3> {
    let mut out = positions.to_vec();
    if let Some(d) = domain {
        for f in 1..positions.len() / particles {
            for k in 0..particles {
                let (now, before) = (f * particles + k, (f - 1) * particles + k);
                out[now] = out[before] + d.minimum_image(positions[now] - positions[before]);
            }
        }
    }
    out
}

fn check_shape(positions: &[Vec3], particles: usize) -> Result<usize> {
    if particles == 0 || positions.is_empty() || positions.len() % particles != 0 {
        return Err(Error::Invalid {
            parameter: "positions".into(),
            reason: format!(
                "{} positions are not a whole number of frames of {particles} particles \
                 (give frames × particles, at least one of each)",
                positions.len()
            ),
        });
    }
    if let Some(x) = positions.iter().find(|x| !x.iter().all(|c| c.is_finite())) {
        return Err(Error::Invalid {
            parameter: "positions".into(),
            reason: format!("{x:?} is not finite"),
        });
    }
    Ok(positions.len() / particles)
}

fn check_lags(lags: &[usize], frames: usize) -> Result<()> {
    if lags.is_empty() {
        return Err(Error::Invalid {
            parameter: "lags".into(),
            reason: "no lag given".into(),
        });
    }
    if let Some(l) = lags.iter().find(|&&l| l == 0 || l >= frames) {
        return Err(Error::Invalid {
            parameter: "lags".into(),
            reason: format!("lag {l} frames: valid is 1 to {} (frames − 1)", frames - 1),
        });
    }
    Ok(())
}

/// MSD per axis (m²) at each of `lags` (frames), averaged over the particles `members`
/// (all when None) and every origin; `traj` unwrapped.
fn msd_of(
    traj: &[Vec3],
    particles: usize,
    lags: &[usize],
    members: Option<(usize, usize)>,
) -> Vec<[f64; 3]> {
    let frames = traj.len() / particles;
    let (start, stride) = members.unwrap_or((0, 1));
    lags.iter()
        .map(|&l| {
            let (mut s, mut n) = ([0.0; 3], 0usize);
            for t in 0..frames - l {
                for k in (start..particles).step_by(stride) {
                    let d = traj[(t + l) * particles + k] - traj[t * particles + k];
                    for a in 0..3 {
                        s[a] += d[a] * d[a];
                    }
                    n += 1;
                }
            }
            s.map(|v| v / n as f64)
        })
        .collect()
}

/// The mean-squared displacement per axis (m²) at each lag of `lags` (in frames, 1 to
/// frames − 1) of `positions` (`frames × particles`, m), over every particle and origin;
/// periodic jumps of `domain` removed first.
pub fn msd(
    positions: &[Vec3],
    particles: usize,
    lags: &[usize],
    domain: Option<&Domain>,
) -> Result<Vec<[f64; 3]>> {
    let frames = check_shape(positions, particles)?;
    check_lags(lags, frames)?;
    Ok(msd_of(
        &unwrap(positions, particles, domain),
        particles,
        lags,
        None,
    ))
}

/// A diffusion coefficient fitted to a mean-squared displacement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiffusionFit {
    /// D, m²/s.
    pub coefficient: f64,
    /// Its standard error over groups of particles, m²/s.
    pub std_error: f64,
    /// The fit's intercept c, m².
    pub intercept: f64,
    /// Groups of particles the error is from.
    pub groups: usize,
}

/// Slope and intercept of the least-squares line through (t, y).
fn line(t: &[f64], y: &[f64]) -> (f64, f64) {
    let n = t.len() as f64;
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = t.iter().zip(y).map(|(a, b)| (a - mt) * (b - my)).sum();
    let sxx: f64 = t.iter().map(|a| (a - mt) * (a - mt)).sum();
    let slope = sxy / sxx;
    (slope, my - slope * mt)
}

/// D (module docs) from `positions` (`frames × particles`, m) stored every `frame_dt` s,
/// fitted over `lags` (frames; at least two distinct lags), summing the axes `axes`
/// (e.g. [0, 1, 2], or [2] for the normal to a wall at z); at least 2 particles for the
/// error.
pub fn diffusion_coefficient(
    positions: &[Vec3],
    particles: usize,
    frame_dt: f64,
    lags: &[usize],
    axes: &[usize],
    domain: Option<&Domain>,
) -> Result<DiffusionFit> {
    let frames = check_shape(positions, particles)?;
    check_lags(lags, frames)?;
    let dt = Check::new("frame_dt", "s", frame_dt).positive()?;
    if lags.iter().all(|&l| l == lags[0]) {
        return Err(Error::Invalid {
            parameter: "lags".into(),
            reason: "a line through the MSD needs at least two distinct lags".into(),
        });
    }
    if axes.is_empty()
        || axes.iter().any(|&a| a > 2)
        || (1..axes.len()).any(|i| axes[..i].contains(&axes[i]))
    {
        return Err(Error::Invalid {
            parameter: "axes".into(),
            reason: format!("{axes:?}: give distinct axes among 0, 1, 2"),
        });
    }
    if particles < 2 {
        return Err(Error::Invalid {
            parameter: "positions".into(),
            reason:
                "one particle: the error is estimated over groups of particles, give at least 2"
                    .into(),
        });
    }
    let traj = unwrap(positions, particles, domain);
    let t: Vec<f64> = lags.iter().map(|&l| l as f64 * dt).collect();
    let k = axes.len() as f64;
    let fit = |members: Option<(usize, usize)>| {
        let m = msd_of(&traj, particles, lags, members);
        let y: Vec<f64> = m.iter().map(|v| axes.iter().map(|&a| v[a]).sum()).collect();
        let (slope, c) = line(&t, &y);
        (slope / (2.0 * k), c)
    };
    let (coefficient, intercept) = fit(None);
    let groups = particles.min(10);
    let per: Vec<f64> = (0..groups).map(|g| fit(Some((g, groups))).0).collect();
    let mean = per.iter().sum::<f64>() / groups as f64;
    let var = per.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (groups as f64 - 1.0);
    Ok(DiffusionFit {
        coefficient,
        std_error: (var / groups as f64).sqrt(),
        intercept,
        groups,
    })
}

/// erf(x) by its Taylor series (|x| ≤ 3.2: terms below 1e-17 of the sum, cancellation
/// ~1e-12 at the largest x).
fn erf(x: f64) -> f64 {
    let (x2, mut term, mut sum) = (x * x, x, x);
    for n in 1..200 {
        term *= -x2 / n as f64;
        let t = term / (2 * n + 1) as f64;
        sum += t;
        if t.abs() < 1e-17 * sum.abs() {
            break;
        }
    }
    sum * 2.0 / std::f64::consts::PI.sqrt()
}

/// z with P(|Z| ≤ z) = `confidence` for a standard normal Z (bisection on erf(z/√2),
/// to 1e-12), confidence in (0, 0.99999].
pub fn normal_quantile(confidence: f64) -> Result<f64> {
    let c = Check::new("confidence", "1", confidence).finite()?;
    if !(c > 0.0 && c <= 0.99999) {
        return Err(Error::OutOfRange {
            parameter: "confidence".into(),
            unit: "1",
            value: c,
            valid: "0 < confidence ≤ 0.99999".into(),
        });
    }
    let (mut lo, mut hi) = (0.0, 4.5);
    while hi - lo > 1e-13 {
        let mid = 0.5 * (lo + hi);
        if erf(mid / std::f64::consts::SQRT_2) < c {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// A single-collector efficiency and its confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollectorEfficiency {
    /// η = s k/n.
    pub eta: f64,
    /// Lower bound of the interval.
    pub lower: f64,
    /// Upper bound of the interval.
    pub upper: f64,
}

/// η of `attached` collected particles of `released` (module docs), the release area
/// `area_ratio` times the collector's projected area, with the Wilson interval at
/// `confidence` (e.g. 0.95).
pub fn collector_efficiency(
    attached: u64,
    released: u64,
    area_ratio: f64,
    confidence: f64,
) -> Result<CollectorEfficiency> {
    if released == 0 || attached > released {
        return Err(Error::Invalid {
            parameter: "attached".into(),
            reason: format!(
                "{attached} of {released} released: valid is 0 ≤ attached ≤ released, released ≥ 1"
            ),
        });
    }
    let s = Check::new("area_ratio", "1", area_ratio).positive()?;
    let (lower, upper) = wilson_interval(attached, released, normal_quantile(confidence)?)?;
    Ok(CollectorEfficiency {
        eta: s * attached as f64 / released as f64,
        lower: s * lower,
        upper: s * upper,
    })
}

/// The Wilson score interval (module docs) of the binomial fraction k/n at `z` standard
/// deviations (1.96: 95 %), n ≥ 1.
pub fn wilson_interval(k: u64, n: u64, z: f64) -> Result<(f64, f64)> {
    if n == 0 || k > n {
        return Err(Error::Invalid {
            parameter: "k".into(),
            reason: format!("{k} of {n}: valid is 0 ≤ k ≤ n, n ≥ 1"),
        });
    }
    let z = Check::new("z", "1", z).non_negative()?;
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let z2n = z * z / nf;
    let centre = (p + 0.5 * z2n) / (1.0 + z2n);
    let half = z / (1.0 + z2n) * (p * (1.0 - p) / nf + 0.25 * z2n / nf).sqrt();
    Ok(((centre - half).max(0.0), (centre + half).min(1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brownian::kick_normals;

    /// A lattice random walk of known D: 400 particles, 2001 frames, each step a normal
    /// displacement of variance 2DΔt per axis (the Brownian kicks' own normals), D = 1e-12
    /// m²/s, Δt = 1 ms, across a periodic box of 20 µm (about 90 µm walked: the unwrapping
    /// must work). MSD(L) = 2DLΔt per axis within 3 standard errors of non-overlapping
    /// windows; the
    /// fitted D within 3 of its standard errors of 1e-12 and that error within a factor 2 of
    /// the expected 1e-12 √(2/(3 · 400 · 2000/L̄)) order (0.5 %); checked to fail without the
    /// unwrapping (D off by orders) and with the fit's 2k replaced by 2.
    #[test]
    fn random_walk_of_known_diffusivity() {
        let (d, dt, particles, frames): (f64, f64, usize, usize) = (1e-12, 1e-3, 400, 2001);
        let domain = Domain::new(Vec3::zeros(), Vec3::repeat(20e-6), [true; 3]).unwrap();
        let s = (2.0 * d * dt).sqrt();
        let mut x = vec![Vec3::repeat(10e-6); particles];
        let mut positions = Vec::with_capacity(particles * frames);
        for f in 0..frames {
            for (k, xk) in x.iter_mut().enumerate() {
                if f > 0 {
                    let z = kick_normals(11, f as u64, k as u64, 0);
                    *xk += Vec3::new(z[0], z[1], z[2]) * s;
                }
                let mut w = *xk;
                domain.wrap(&mut w);
                positions.push(w);
            }
        }
        let lags = [1, 2, 5, 10, 20];
        let m = msd(&positions, particles, &lags, Some(&domain)).unwrap();
        for (l, v) in lags.iter().zip(&m) {
            let want = 2.0 * d * *l as f64 * dt;
            let samples = (particles * (frames - 1) / l) as f64;
            for (a, va) in v.iter().enumerate() {
                // non-overlapping samples have variance 2 want² each (overlapping origins
                // lower it to about 2/3 of that)
                let err = want * (2.0 / samples).sqrt();
                assert!(
                    (va - want).abs() < 3.0 * err,
                    "lag {l} axis {a}: {}",
                    va / want
                );
            }
        }
        let fit =
            diffusion_coefficient(&positions, particles, dt, &lags, &[0, 1, 2], Some(&domain))
                .unwrap();
        assert!((fit.coefficient - d).abs() < 3.0 * fit.std_error, "{fit:?}");
        assert!(
            fit.std_error > 0.001 * d && fit.std_error < 0.02 * d,
            "{fit:?}"
        );
        let z =
            diffusion_coefficient(&positions, particles, dt, &lags, &[2], Some(&domain)).unwrap();
        assert!((z.coefficient - d).abs() < 3.0 * z.std_error, "{z:?}");
    }

    /// Bad input: shapes, lags, axes, a single particle, the step; each names its parameter.
    #[test]
    fn bad_input_names_the_parameter() {
        let x = vec![Vec3::zeros(); 6];
        let name = |e: Error| match e {
            Error::Invalid { parameter, .. } | Error::OutOfRange { parameter, .. } => parameter,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(msd(&x, 4, &[1], None).unwrap_err()), "positions");
        assert_eq!(name(msd(&x, 2, &[3], None).unwrap_err()), "lags");
        assert_eq!(name(msd(&x, 2, &[], None).unwrap_err()), "lags");
        assert_eq!(
            name(diffusion_coefficient(&x, 2, 1.0, &[1, 1], &[0], None).unwrap_err()),
            "lags"
        );
        assert_eq!(
            name(diffusion_coefficient(&x, 2, 1.0, &[1, 2], &[3], None).unwrap_err()),
            "axes"
        );
        assert_eq!(
            name(diffusion_coefficient(&x, 2, 1.0, &[1, 2], &[0, 0], None).unwrap_err()),
            "axes"
        );
        assert_eq!(
            name(diffusion_coefficient(&x, 1, 1.0, &[1, 2], &[0], None).unwrap_err()),
            "positions"
        );
        assert_eq!(
            name(diffusion_coefficient(&x, 2, 0.0, &[1, 2], &[0], None).unwrap_err()),
            "frame_dt"
        );
        assert_eq!(
            name(collector_efficiency(3, 2, 1.0, 0.95).unwrap_err()),
            "attached"
        );
        assert_eq!(
            name(collector_efficiency(1, 2, 1.0, 1.0).unwrap_err()),
            "confidence"
        );
        assert_eq!(
            name(collector_efficiency(1, 2, 0.0, 0.95).unwrap_err()),
            "area_ratio"
        );
    }

    /// The normal quantile at 0.95 and 0.99 (1.959963985, 2.575829304 from tables, to
    /// 1e-8), and Wilson intervals computed by hand: 10 of 100 at 95 % is (0.055 229,
    /// 0.174 366); 0 of 10 is (0, 0.277 533), z²/(n + z²); 50 of 50 mirrors it at
    /// (1 − 0.071 348, 1) = (0.928 652, 1); η scaled by the area ratio with its interval.
    #[test]
    fn wilson_interval_against_hand_values() {
        assert!((normal_quantile(0.95).unwrap() - 1.959_963_985).abs() < 1e-8);
        assert!((normal_quantile(0.99).unwrap() - 2.575_829_304).abs() < 1e-8);
        let e = collector_efficiency(10, 100, 1.0, 0.95).unwrap();
        assert_eq!(e.eta, 0.1);
        assert!(
            (e.lower - 0.055_229).abs() < 2e-6 && (e.upper - 0.174_366).abs() < 2e-6,
            "{e:?}"
        );
        let e = collector_efficiency(0, 10, 1.0, 0.95).unwrap();
        assert_eq!(e.lower, 0.0);
        assert!((e.upper - 0.277_533).abs() < 2e-6, "{e:?}");
        let e = collector_efficiency(50, 50, 1.0, 0.95).unwrap();
        let z2 = 1.959_963_985f64.powi(2);
        assert!(
            (e.lower - 50.0 / (50.0 + z2)).abs() < 1e-9 && e.upper == 1.0,
            "{e:?}"
        );
        let e = collector_efficiency(10, 100, 2.5, 0.95).unwrap();
        assert!((e.eta - 0.25).abs() < 1e-15 && (e.lower - 2.5 * 0.055_229).abs() < 1e-5);
    }
}
