//! Throughput benchmark on a dense settled bed, side by side with LIGGGHTS
//! (`benches/compare_liggghts.sh` drives it; results in `benches/RESULTS.md`).
//!
//! Reads a LIGGGHTS `write_data` file (`atom_style granular`: `id type diameter density
//! x y z ix iy iz`, then `Velocities`: `id vx vy vz wx wy wz`), builds the same case —
//! Hertz + tangential history + rolling friction, E = 3.6e6 Pa, ν = 0.45, e = 0.95,
//! μ = 0.5, μ_r = 0.1, ρ = 1000 kg/m³, x,y periodic, a plane wall at z = 0 with the same
//! material, body force 7.2e4 m/s² along −z (no buoyancy: the medium density is set to
//! ~0 so that the engine's buoyant weight equals LIGGGHTS' `fix gravity`), dt = 1e-8 s —
//! and times `--steps` steps after one warm-up step (neighbour build + first forces),
//! like LIGGGHTS' "Loop time", which excludes its setup.
//!
//! ```text
//! cargo run --release -p colloidem-core --example bench_bed -- \
//!     --data bed10k.data --steps 5000 --threads 1 [--replicate-y 4] \
//!     [--colloid] [--lubrication] [--skin 1.25e-6] [--order file|morton]
//! ```
//!
//! Particles are loaded through [`Simulation::from_checkpoint`] (a settled bed has
//! overlaps of a few % of the radius, above `add_particles`' insertion tolerance, and
//! `add_particles`' O(N²) overlap check would dominate at 200k). Contact histories start
//! empty (LIGGGHTS keeps them in its restart; the springs rebuild within the warm-up).
//!
//! Prints one `RESULT key=value ...` line (parsed by the script) and a readable summary:
//! particle-steps/s, steps/s, contacts per particle (pair-only and with the wall), peak
//! RSS and the RSS growth from just before the engine is built to the end of the run
//! (engine memory; the parsed input is already resident at the baseline).

use std::io::BufRead;
use std::time::Instant;

use colloidem_core::Vec3;
use colloidem_core::domain::Domain;
use colloidem_core::forces::force_block;
use colloidem_core::interactions::InteractionSpec;
use colloidem_core::materials::{self, Material};
use colloidem_core::neighbor::{NeighborList, morton_order};
use colloidem_core::particles::ParticleSet;
use colloidem_core::properties::{WaterConfig, ZetaModel};
use colloidem_core::simulation::{LubricationSpec, Simulation, SimulationConfig, WallSpec};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;
use colloidem_core::walls::WallShape;

/// Model of the LIGGGHTS peer input `in.bench_bed`.
const YOUNG: f64 = 3.6e6;
const POISSON: f64 = 0.45;
const RESTITUTION: f64 = 0.95;
const FRICTION: f64 = 0.5;
const ROLLING_FRICTION: f64 = 0.1;
const DT: f64 = 1e-8;
const GRAVITY: f64 = 7.2e4;
/// LIGGGHTS' `neighbor 1.25e-6 bin` (0.25 d).
const LIGGGHTS_SKIN: f64 = 1.25e-6;

struct Args {
    data: String,
    steps: u64,
    threads: Option<usize>,
    replicate: [usize; 2],
    colloid: bool,
    lubrication: bool,
    skin: Option<f64>,
    rolling_friction: f64,
    morton: bool,
    tag: String,
}

fn usage() -> ! {
    eprintln!(
        "usage: bench_bed --data FILE [--steps N=1000] [--threads T (default RAYON_NUM_THREADS or all)] \
         [--replicate-x K] [--replicate-y K] [--colloid] [--lubrication] \
         [--skin METRES (default 1.25e-6 = LIGGGHTS'; 'engine' = the engine default)] \
         [--rolling-friction MU_R=0.1] [--order morton|file] [--tag TEXT]"
    );
    std::process::exit(2)
}

fn parse_args() -> Args {
    let mut a = Args {
        data: String::new(),
        steps: 1000,
        threads: std::env::var("RAYON_NUM_THREADS")
            .ok()
            .and_then(|s| s.parse().ok()),
        replicate: [1, 1],
        colloid: false,
        lubrication: false,
        skin: Some(LIGGGHTS_SKIN),
        rolling_friction: ROLLING_FRICTION,
        morton: true,
        tag: String::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut val = || it.next().unwrap_or_else(|| usage());
        match k.as_str() {
            "--data" => a.data = val(),
            "--steps" => a.steps = val().parse().unwrap_or_else(|_| usage()),
            "--threads" => a.threads = Some(val().parse().unwrap_or_else(|_| usage())),
            "--replicate-x" => a.replicate[0] = val().parse().unwrap_or_else(|_| usage()),
            "--replicate-y" => a.replicate[1] = val().parse().unwrap_or_else(|_| usage()),
            "--colloid" => a.colloid = true,
            "--lubrication" => a.lubrication = true,
            "--skin" => {
                let v = val();
                a.skin = if v == "engine" {
                    None
                } else {
                    Some(v.parse().unwrap_or_else(|_| usage()))
                }
            }
            "--rolling-friction" => a.rolling_friction = val().parse().unwrap_or_else(|_| usage()),
            "--order" => {
                a.morton = match val().as_str() {
                    "morton" => true,
                    "file" => false,
                    _ => usage(),
                }
            }
            "--tag" => a.tag = val(),
            _ => usage(),
        }
    }
    if a.data.is_empty() || a.replicate.contains(&0) {
        usage();
    }
    a
}

/// A bed read from a LIGGGHTS data file.
struct Bed {
    lo: Vec3,
    hi: Vec3,
    diameter: f64,
    density: f64,
    /// (id, x, v, w)
    atoms: Vec<(u64, Vec3, Vec3, Vec3)>,
}

fn read_bed(path: &str) -> Result<Bed, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lo = Vec3::zeros();
    let mut hi = Vec3::zeros();
    let mut section = "";
    let mut atoms: Vec<(u64, Vec3, Vec3, Vec3)> = Vec::new();
    let mut index = std::collections::HashMap::new();
    let (mut diameter, mut density) = (f64::NAN, f64::NAN);
    let num = |s: &str| s.parse::<f64>().map_err(|e| format!("{path}: {s:?}: {e}"));
    // the first line is the title
    for line in std::io::BufReader::new(file).lines().skip(1) {
        let line = line.map_err(|e| format!("{path}: {e}"))?;
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        match t {
            "Atoms" | "Velocities" => {
                section = if t == "Atoms" { "atoms" } else { "vel" };
                continue;
            }
            _ if t.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) => {
                section = "skip"; // another section (none expected)
                continue;
            }
            _ => {}
        }
        let f: Vec<&str> = t.split_whitespace().collect();
        match section {
            "" => {
                for (k, axis) in ["xlo xhi", "ylo yhi", "zlo zhi"].iter().enumerate() {
                    if t.ends_with(axis) {
                        lo[k] = num(f[0])?;
                        hi[k] = num(f[1])?;
                    }
                }
            }
            "atoms" => {
                if f.len() < 7 {
                    return Err(format!("{path}: bad Atoms line {t:?}"));
                }
                let id: u64 = f[0].parse().map_err(|_| format!("{path}: bad id {t:?}"))?;
                let (d, rho) = (num(f[2])?, num(f[3])?);
                if diameter.is_nan() {
                    (diameter, density) = (d, rho);
                } else if (d / diameter - 1.0).abs() > 1e-9 || (rho / density - 1.0).abs() > 1e-9 {
                    return Err(format!("{path}: only monodisperse beds are supported"));
                }
                let x = Vec3::new(num(f[4])?, num(f[5])?, num(f[6])?);
                index.insert(id, atoms.len());
                atoms.push((id, x, Vec3::zeros(), Vec3::zeros()));
            }
            "vel" => {
                if f.len() < 7 {
                    return Err(format!("{path}: bad Velocities line {t:?}"));
                }
                let id: u64 = f[0].parse().map_err(|_| format!("{path}: bad id {t:?}"))?;
                let &k = index
                    .get(&id)
                    .ok_or_else(|| format!("{path}: velocity of unknown atom {id}"))?;
                atoms[k].2 = Vec3::new(num(f[1])?, num(f[2])?, num(f[3])?);
                atoms[k].3 = Vec3::new(num(f[4])?, num(f[5])?, num(f[6])?);
            }
            _ => {}
        }
    }
    if atoms.is_empty() {
        return Err(format!("{path}: no atoms"));
    }
    Ok(Bed {
        lo,
        hi,
        diameter,
        density,
        atoms,
    })
}

/// `VmRSS` / `VmHWM` of this process, bytes.
fn rss(field: &str) -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with(field))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// User + system CPU time of this process (all threads) so far, s (from /proc/self/stat,
/// clock ticks of 10 ms).
fn cpu_time() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // fields after the ")" that ends the command name: state is field 3, utime 14, stime 15
    let rest = s.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}

/// Resets the peak RSS (`VmHWM`) to the current RSS (Linux ≥ 4.0).
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Share of the contact pairs (overlap > 0) of `p` whose two particles lie in different
/// blocks of `block` consecutive indices, for each block size of `blocks` (the pairs that
/// the parallel force loop passes through slots, see `forces::force_block`).
fn cross_block_shares(domain: &Domain, p: &ParticleSet, blocks: &[usize]) -> Vec<f64> {
    let a_max = p.radius.iter().copied().fold(0.0, f64::max);
    let mut lists = NeighborList::new(1e-3 * a_max).expect("skin");
    lists
        .build(domain, &p.x, &p.radius, 0.0)
        .expect("neighbour lists");
    let mut across = vec![0u64; blocks.len()];
    let mut total = 0u64;
    for i in 0..p.len() {
        for &j in lists.upper_neighbors(i) {
            let j = j as usize;
            let d = domain.minimum_image(p.x[j] - p.x[i]);
            if d.norm() < p.radius[i] + p.radius[j] {
                total += 1;
                for (c, &b) in across.iter_mut().zip(blocks) {
                    *c += u64::from(i / b != j / b);
                }
            }
        }
    }
    across
        .iter()
        .map(|&c| c as f64 / total.max(1) as f64)
        .collect()
}

fn material(name: &str, zeta_mv: f64, density: f64, rolling_friction: f64) -> Material {
    let mut m = materials::get(name).expect("built-in material");
    m.zeta = ZetaModel::Fixed(zeta_mv * 1e-3);
    m.mechanical.young = YOUNG;
    m.mechanical.poisson = POISSON;
    m.mechanical.restitution = RESTITUTION;
    m.mechanical.friction = FRICTION;
    m.mechanical.rolling_friction = rolling_friction;
    m.mechanical.density = density;
    m
}

fn main() {
    let args = parse_args();
    if let Some(t) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .expect("rayon pool");
    }
    let threads = rayon::current_num_threads();
    let bed = read_bed(&args.data).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    // replicate along x, y (periodic): the 200k bed is the 50k bed 4× along y
    let (lo, mut hi) = (bed.lo, bed.hi);
    let len = bed.hi - bed.lo;
    hi.x = lo.x + len.x * args.replicate[0] as f64;
    hi.y = lo.y + len.y * args.replicate[1] as f64;
    let domain = Domain::new(lo, hi, [true, true, false]).expect("box");
    let mut x = Vec::with_capacity(bed.atoms.len() * args.replicate[0] * args.replicate[1]);
    for kx in 0..args.replicate[0] {
        for ky in 0..args.replicate[1] {
            let shift = Vec3::new(kx as f64 * len.x, ky as f64 * len.y, 0.0);
            for (_, p, v, w) in &bed.atoms {
                let mut p = p + shift;
                domain.wrap(&mut p);
                x.push((p, *v, *w));
            }
        }
    }
    drop(bed.atoms);
    let n = x.len();
    let radius = 0.5 * bed.diameter;

    // the same case in colloidem
    let ps = material("aps", -37.0, bed.density, args.rolling_friction);
    let wall = material("pdms", -23.0, bed.density, args.rolling_friction);
    let mut medium = WaterConfig::new(kelvin(20.0), 100.0);
    // LIGGGHTS' fix gravity has no buoyancy; the engine applies (m − ρ_f V) g
    medium.density = Some(1e-12);
    let config = SimulationConfig {
        medium,
        species: vec![Species::hard("bed", bed.diameter, ps).expect("species")],
        walls: vec![WallSpec {
            name: "floor".into(),
            shape: WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::new(0.0, 0.0, 1.0),
            },
            material: wall,
            contact_only: false,
        }],
        domain,
        interactions: args.colloid.then(|| InteractionSpec {
            hamaker_pp: Some(1.4e-20),
            hamaker_pw: Some(0.6e-20),
            ..Default::default()
        }),
        lubrication: args.lubrication.then_some(LubricationSpec {
            explicit: false,
            min_gap: 1e-9,
            range: None,
        }),
        flow: None,
        gravity: Vec3::new(0.0, 0.0, -GRAVITY),
        dt: DT,
        seed: 1,
        skin: args.skin,
        allow_unstable_dt: false,
        inertia_scale: 1.0,
        events: None,
        brownian: Default::default(),
        wall_mobility: Default::default(),
    };
    let rss_base = rss("VmRSS:");
    reset_peak_rss();
    let t_setup = Instant::now();
    let empty = Simulation::new(config.clone()).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    let timestep = empty.suggest_timestep(0.01).expect("timestep report");
    let mut state = empty.checkpoint();
    drop(empty);
    let s = &config.species[0];
    let (mass, inertia) = (s.mass(), s.inertia());
    let mut p = ParticleSet::default();
    for (xi, vi, wi) in &x {
        p.push(0, *xi, *vi, *wi, radius, mass, inertia);
    }
    if args.morton {
        // LIGGGHTS sorts its atoms spatially (atom_modify sort, every 1000 steps)
        let order = morton_order(&domain, &p.x, 2.0 * radius);
        p.permute(&order);
    }
    state.histories = vec![Vec::new(); n];
    state.particles = p;
    let mut sim = Simulation::from_checkpoint(config, state).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    drop(x);
    sim.step(1).unwrap_or_else(|e| {
        eprintln!("error in the warm-up step: {e}");
        std::process::exit(1)
    });
    let setup_s = t_setup.elapsed().as_secs_f64();

    let cpu0 = cpu_time();
    let t = Instant::now();
    sim.step(args.steps).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    let wall_s = t.elapsed().as_secs_f64();
    let cpu_s = cpu_time() - cpu0;

    let counts = sim.contact_counts();
    let total: u64 = counts.iter().map(|&c| c as u64).sum();
    let on_wall = sim.particles().x.iter().filter(|x| x.z < radius).count() as u64;
    let peak = rss("VmHWM:");
    let psps = n as f64 * args.steps as f64 / wall_s;
    let engine_bytes = peak.saturating_sub(rss_base);
    let ke = sim.particles().kinetic_energy();
    // the bits of the final state, to check that a change to the engine leaves the
    // trajectory unchanged (FNV-1a over positions, velocities and angular velocities)
    let state = {
        let p = sim.particles();
        let bits =
            p.x.iter()
                .chain(&p.v)
                .chain(&p.w)
                .flat_map(|v| v.iter().map(|c| c.to_bits()));
        bits.fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b).wrapping_mul(0x0100_0000_01b3)
        })
    };
    let block = force_block(n, threads);
    let mut blocks = vec![256, 512, 1024, 2048, 4096];
    if !blocks.contains(&block) {
        blocks.push(block);
    }
    let shares = cross_block_shares(&domain, sim.particles(), &blocks);
    println!(
        "bench_bed: {n} particles ({}), {} steps, {threads} thread(s), skin {:e} m{}{}{}",
        args.data,
        args.steps,
        sim.config().skin.unwrap_or(0.1 * radius),
        if args.colloid { ", xDLVO" } else { "" },
        if args.lubrication {
            ", lubrication"
        } else {
            ""
        },
        if args.morton {
            ", Morton order"
        } else {
            ", file order"
        },
    );
    println!(
        "  loop {wall_s:.3} s ({:.3e} particle-steps/s, {:.1} steps/s, {:.1} ns per particle-step); setup + warm-up step {setup_s:.2} s",
        psps,
        args.steps as f64 / wall_s,
        1e9 / psps
    );
    println!(
        "  loop CPU time {cpu_s:.2} s (all threads): {:.3e} particle-steps per CPU second; {:.2} cores busy on average",
        n as f64 * args.steps as f64 / cpu_s,
        cpu_s / wall_s
    );
    println!(
        "  contacts/particle {:.3} pair-only ({:.3} with the wall); kinetic energy {ke:.3e} J; stable dt bound {:.3e} s ({:?})",
        (total - on_wall.min(total)) as f64 / n as f64,
        total as f64 / n as f64,
        timestep.stable,
        timestep.limited_by
    );
    println!(
        "  contact pairs across blocks of consecutive indices (the parallel loop's slots; its block on {threads} thread(s): {block}): {}",
        blocks
            .iter()
            .zip(&shares)
            .map(|(b, s)| format!("{b}: {:.1} %", 100.0 * s))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "  peak RSS {:.1} MB; engine memory (peak RSS − RSS before the engine) {:.1} MB = {:.0} B/particle",
        peak as f64 / 1e6,
        engine_bytes as f64 / 1e6,
        engine_bytes as f64 / n as f64
    );
    println!(
        "RESULT tag={} n={n} steps={} threads={threads} colloid={} lubrication={} wall_s={wall_s:.4} psps={psps:.4e} steps_per_s={:.2} \
         contacts_pair={:.4} contacts_all={:.4} peak_rss_mb={:.2} engine_mb={:.2} engine_b_per_particle={:.1} setup_s={setup_s:.3} cpu_s={cpu_s:.2} cross_block={:.4} state={state:016x}",
        if args.tag.is_empty() { "-" } else { &args.tag },
        args.steps,
        args.colloid as u8,
        args.lubrication as u8,
        args.steps as f64 / wall_s,
        (total - on_wall.min(total)) as f64 / n as f64,
        total as f64 / n as f64,
        peak as f64 / 1e6,
        engine_bytes as f64 / 1e6,
        engine_bytes as f64 / n as f64,
        shares[blocks.iter().position(|&b| b == block).unwrap_or(0)],
    );
}
