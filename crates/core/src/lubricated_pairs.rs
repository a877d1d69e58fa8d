//! The lubricated pairs of a force evaluation (SPEC §1.5, §2.6): each pair's exact
//! update of the squeeze-film damper over half a step, in the linear form the implicit
//! sweeps of [`crate::integrate::lubricate`] apply, and the store the force loop fills
//! and the sweeps read ([`LubricatedPairs`]).

use crate::Vec3;

/// Inverse masses (1/m_a, 1/m_b; 0 for a wall, m_b = ∞) and effective mass m* =
/// 1/(1/m_a + 1/m_b) of a lubricated pair of masses `m_a`, `m_b` (kg).
#[inline(always)]
pub(crate) fn damper_masses(m_a: f64, m_b: f64) -> ((f64, f64), f64) {
    let inv = (1.0 / m_a, if m_b.is_finite() { 1.0 / m_b } else { 0.0 });
    (inv, 1.0 / (inv.0 + inv.1))
}

/// [`damper_masses`] of the two bodies of a pair kind, computed once: the lubricated
/// pairs of the force loop take them instead of three divisions per pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DamperMasses {
    /// m_a, m_b (kg; ∞ for a wall).
    mass: (f64, f64),
    /// 1/m_a, 1/m_b (1/kg).
    pub(crate) inv: (f64, f64),
    /// m* (kg).
    pub(crate) m_eff: f64,
}

impl DamperMasses {
    pub(crate) fn new(m_a: f64, m_b: f64) -> Self {
        let (inv, m_eff) = damper_masses(m_a, m_b);
        Self {
            mass: (m_a, m_b),
            inv,
            m_eff,
        }
    }

    /// [`damper_masses`] of bodies of masses `m_i`, `m_j`: the stored values when these
    /// are the kind's masses (in either order; m* is symmetric in them), and whether they
    /// are; else computed.
    #[inline(always)]
    pub(crate) fn of(&self, m_i: f64, m_j: f64) -> (((f64, f64), f64), bool) {
        if (m_i, m_j) == self.mass {
            ((self.inv, self.m_eff), true)
        } else if (m_j, m_i) == self.mass {
            (((self.inv.1, self.inv.0), self.m_eff), true)
        } else {
            (damper_masses(m_i, m_j), false)
        }
    }
}

/// The damper of a lubricated pair of the kind's masses at or below the minimum gap
/// D_lub,min, where c = c(D_lub,min) is held (SPEC §2.6), over half of the step `dt`: c,
/// D and H are the same for every such pair (those in contact or closer than D_lub,min:
/// half of the lubricated pairs of the 10k benchmark bed, D_lub,min = 1 nm), computed
/// once instead of with a division and an exponential per pair. Symmetric in the two
/// masses, so either order takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct HeldDamper {
    /// The step it is for, s.
    pub(crate) dt: f64,
    /// The pair at D_lub,min (its c, D and H; partner, normal and partner's 1/m are each
    /// pair's own).
    pub(crate) pair: LubricatedPair,
}

/// A lubricated pair found by the force loop, with its exact update over a half step
/// h = dt/2 in the linear form that [`crate::integrate::lubricate`] applies twice per step.
///
/// The pair's relative normal velocity u relaxes under the damper c and the relative
/// normal acceleration a of the other forces (constant over h) exactly as u(h) = a τ +
/// (u₀ − a τ) e^{−h/τ}, τ = m*/c (SPEC §1.5, §2.6). With u = u₀ + a h just after the
/// kick of the other forces, the impulse m* (u(h) − u) on the first body is linear in a
/// and u: **J = D a − H u**, D = m* [(1 − e^{−h/τ}) τ − e^{−h/τ} h], H = m* (1 − e^{−h/τ}),
/// both computed here once (in the parallel loop) for the two half-step sweeps, so that a
/// sweep's chain from one pair to the next is one dot product, one product and one
/// difference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LubricatedPair {
    /// Index of the second particle, or `usize::MAX` for a wall.
    pub other: usize,
    /// Unit normal from the particle to the partner.
    pub normal: Vec3,
    /// Damping coefficient c (N s/m) at the current gap.
    pub coefficient: f64,
    /// 1/m of the partner (0 for a wall), 1/kg; the particle's is its
    /// [`LubricatedPairs`] range's (the same in all its pairs: 64 bytes a pair).
    pub partner_inv_mass: f64,
    /// D of the impulse J = D a − H u over h, kg s.
    pub drive: f64,
    /// H of the impulse J = D a − H u over h, kg.
    pub hold: f64,
}

impl LubricatedPair {
    /// The pair of a particle with a partner `other` along `normal`, damper coefficient c
    /// (N s/m, ≥ 0) and its inverse 1/c (`coefficient`, as [`Lubrication`]'s
    /// `coefficient_and_inverse` gives them), over the half step `step`, with the inverse
    /// masses and effective mass of [`damper_masses`]: x = h/τ = c h/m* and its inverse
    /// by products alone.
    ///
    /// [`Lubrication`]: crate::colloid::lubrication::Lubrication
    pub(crate) fn new(
        other: usize,
        normal: Vec3,
        (coefficient, inv_coefficient): (f64, f64),
        (inv_mass, m_eff): ((f64, f64), f64),
        step: &HalfStep,
    ) -> Self {
        let x = coefficient * step.h * (inv_mass.0 + inv_mass.1);
        let inv_x = inv_coefficient * m_eff * step.inv_h;
        let (loss, drive) = relaxation_factors(x, inv_x);
        Self {
            other,
            normal,
            coefficient,
            partner_inv_mass: inv_mass.1,
            drive: m_eff * step.h * drive,
            hold: m_eff * loss,
        }
    }
}

/// The half step h = dt/2 of the implicit lubrication and 1/h, set once per evaluation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct HalfStep {
    /// dt = 2h, s.
    pub(crate) dt: f64,
    /// h, s.
    pub(crate) h: f64,
    /// 1/h, 1/s.
    pub(crate) inv_h: f64,
}

impl HalfStep {
    pub(crate) fn new(dt: f64) -> Self {
        Self {
            dt,
            h: 0.5 * dt,
            inv_h: 2.0 / dt,
        }
    }
}

/// Terms of the series of [`relaxation_factors`] below [`SERIES_BELOW`].
const SERIES_TERMS: usize = 5;

/// Where [`relaxation_factors`] changes from the series to the closed forms.
const SERIES_BELOW: f64 = 1e-3;

/// Coefficients c_m (m = 1..=N) of Σ c_m x^m: (−1)^{m+1}/m! for 1 − e^{−x}, and
/// (−1)^{m+1} m/(m + 1)! for (1 − e^{−x})/x − e^{−x} (`drive`).
const fn series_coefficients<const N: usize>(drive: bool) -> [f64; N] {
    let mut c = [0.0; N];
    let mut factorial = 1.0;
    let mut m = 1;
    while m <= N {
        factorial *= m as f64;
        let sign = if m % 2 == 1 { 1.0 } else { -1.0 };
        c[m - 1] = if drive {
            sign * m as f64 / (factorial * (m + 1) as f64)
        } else {
            sign / factorial
        };
        m += 1;
    }
    c
}

const LOSS_SERIES: [f64; SERIES_TERMS] = series_coefficients(false);
const DRIVE_SERIES: [f64; SERIES_TERMS] = series_coefficients(true);

/// Σ_{m=1..N} c_m x^m by Horner's rule.
#[inline(always)]
fn power_series(c: &[f64; SERIES_TERMS], x: f64) -> f64 {
    x * c.iter().rev().fold(0.0, |acc, &cm| cm + x * acc)
}

/// 1 − e^{−x} and D/(m* h) = (1 − e^{−x})/x − e^{−x} of a damper over x = h/τ (its
/// inverse `inv_x` given, so that neither needs a division). Both lose
/// digits as x → 0 (1 − e^{−x} relative ε/x; the second's two terms cancel to x/2, ε/x²
/// relative), so below x = 1e-3 they are their series to x⁵ (truncation below 1e-17
/// relative), which also spares the weakly damped pairs their exponential. Above it the
/// closed forms lose at most 1e-10 of D, 1e-13 of the kick m* a h it multiplies.
#[inline(always)]
fn relaxation_factors(x: f64, inv_x: f64) -> (f64, f64) {
    if x < SERIES_BELOW {
        (
            power_series(&LOSS_SERIES, x),
            power_series(&DRIVE_SERIES, x),
        )
    } else {
        let decay = (-x).exp();
        let loss = 1.0 - decay;
        (loss, loss * inv_x - decay)
    }
}

/// Particles per block of the lubrication sweep ([`crate::integrate::lubricate`]): a pair
/// whose two particles lie in the same block of consecutive indices (or a wall pair) is
/// swept with its block, the blocks in parallel; the pairs across blocks after them. A
/// fixed number, so the sweep order — and the result — is the same for any thread count.
pub const LUBRICATION_BLOCK: usize = 1024;

/// The lubricated pairs of a force evaluation, for the implicit update
/// ([`crate::integrate::lubricate`]): one contiguous list per group of consecutive
/// particles (a block of the parallel loop, which fills the groups' lists in parallel;
/// every particle when serial), particle by particle in index order, each particle's
/// pairs with larger indices (owned by the lower index; normal from it to the partner;
/// ascending partner index) then its walls. The sweeps, in index order, read them as one
/// stream (a list per particle on the heap cost a dependent load per owner, the sweep's
/// hottest instructions).
#[derive(Clone, Debug, Default)]
pub struct LubricatedPairs {
    /// Particles per group.
    grain: usize,
    /// The pairs of each group.
    lists: Vec<Vec<LubricatedPair>>,
    /// Each particle's pairs in its group's list.
    ranges: Vec<PairRange>,
    /// Per group: copies of its pairs across [`LUBRICATION_BLOCK`]s with their owners, in
    /// owner order (compact, for the serial sweep of those pairs).
    cross: Vec<Vec<(usize, LubricatedPair)>>,
}

/// Where a particle's lubricated pairs lie in its group's list (`start..split` those
/// within its [`LUBRICATION_BLOCK`], `split..pairs` those across blocks, `pairs..end` the
/// walls), and its 1/m.
#[derive(Clone, Copy, Debug, Default)]
struct PairRange {
    start: u32,
    split: u32,
    pairs: u32,
    end: u32,
    /// 1/m of the particle, 1/kg (0 when it has no lubricated pair).
    inv_mass: f64,
}

impl LubricatedPairs {
    /// Sized for `n` particles in groups of `grain` (one group at least, also without
    /// particles: the serial loop's one task has its group); the lists are emptied by
    /// the groups' writers.
    pub(crate) fn prepare(&mut self, n: usize, grain: usize) {
        self.grain = grain.max(1);
        let groups = n.div_ceil(self.grain).max(1);
        self.lists.resize_with(groups, Vec::new);
        self.cross.resize_with(groups, Vec::new);
        self.ranges.resize(n, PairRange::default());
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.ranges.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }

    /// The writers of the groups, with the ranges of their particles.
    pub(crate) fn writers(&mut self) -> PairWriters<'_> {
        PairWriters {
            grain: self.grain,
            lists: &mut self.lists,
            cross: &mut self.cross,
            ranges: &mut self.ranges,
        }
    }

    /// Particle `i`'s pairs (of particles and walls) and the list they lie in.
    #[inline(always)]
    fn range(&self, i: usize) -> (&[LubricatedPair], PairRange) {
        (&self.lists[i / self.grain], self.ranges[i])
    }

    /// The lubricated pairs swept with particle `i`'s block (see [`LUBRICATION_BLOCK`]):
    /// its pairs within the block, then its walls; and its 1/m (1/kg).
    #[inline(always)]
    pub(crate) fn in_block(&self, i: usize) -> (&[LubricatedPair], &[LubricatedPair], f64) {
        let (list, r) = self.range(i);
        (
            &list[r.start as usize..r.split as usize],
            &list[r.pairs as usize..r.end as usize],
            r.inv_mass,
        )
    }

    /// Every lubricated pair of particle `i`: partners, then walls.
    pub(crate) fn of(&self, i: usize) -> &[LubricatedPair] {
        let (list, r) = self.range(i);
        &list[r.start as usize..r.end as usize]
    }

    /// Every lubricated pair across [`LUBRICATION_BLOCK`]s with its owner and the owner's
    /// 1/m (1/kg), in owner order.
    pub(crate) fn across_blocks(&self) -> impl Iterator<Item = (usize, f64, &LubricatedPair)> {
        self.cross
            .iter()
            .flatten()
            .map(|(a, lp)| (*a, self.ranges[*a].inv_mass, lp))
    }
}

/// The mutable parts of [`LubricatedPairs`] of a range of groups, cut in two for two
/// tasks like the particles (at a multiple of the grain).
pub(crate) struct PairWriters<'a> {
    grain: usize,
    lists: &'a mut [Vec<LubricatedPair>],
    cross: &'a mut [Vec<(usize, LubricatedPair)>],
    ranges: &'a mut [PairRange],
}

impl<'a> PairWriters<'a> {
    pub(crate) fn split_at(self, particles: usize) -> (Self, Self) {
        debug_assert_eq!(particles % self.grain, 0);
        let groups = particles / self.grain;
        let (lists, lists_rest) = self.lists.split_at_mut(groups);
        let (cross, cross_rest) = self.cross.split_at_mut(groups);
        let (ranges, ranges_rest) = self.ranges.split_at_mut(particles);
        let grain = self.grain;
        (
            Self {
                grain,
                lists,
                cross,
                ranges,
            },
            Self {
                grain,
                lists: lists_rest,
                cross: cross_rest,
                ranges: ranges_rest,
            },
        )
    }

    /// The writer of the one group of these (emptied).
    pub(crate) fn group(self) -> GroupWriter<'a> {
        debug_assert!(self.lists.len() <= 1);
        let (list, cross) = match (self.lists.first_mut(), self.cross.first_mut()) {
            (Some(list), Some(cross)) => (list, cross),
            _ => unreachable!("a task of particles has its group"),
        };
        list.clear();
        cross.clear();
        GroupWriter {
            list,
            cross,
            ranges: self.ranges,
        }
    }
}

/// Fills one group's list, particle by particle in index order.
pub(crate) struct GroupWriter<'a> {
    pub(crate) list: &'a mut Vec<LubricatedPair>,
    cross: &'a mut Vec<(usize, LubricatedPair)>,
    ranges: &'a mut [PairRange],
}

impl GroupWriter<'_> {
    /// Where the next particle's pairs begin.
    pub(crate) fn start(&self) -> usize {
        self.list.len()
    }

    /// Ends the particle pairs of particle `i` (the `k`-th of the group), begun at
    /// `start`: marks where they leave its [`LUBRICATION_BLOCK`] and copies those across
    /// blocks. Its walls come next, until [`Self::close`].
    #[inline(always)]
    pub(crate) fn end_pairs(&mut self, (k, i): (usize, usize), start: usize) {
        let block_end = (i / LUBRICATION_BLOCK + 1) * LUBRICATION_BLOCK;
        let pairs = self.list.len();
        let own = &self.list[start..];
        // most particles have no pair across blocks: tested on the last pair alone
        let split = if own.last().is_none_or(|lp| lp.other < block_end) {
            pairs
        } else {
            let split = start + own.partition_point(|lp| lp.other < block_end);
            self.cross
                .extend(self.list[split..pairs].iter().map(|lp| (i, *lp)));
            split
        };
        self.ranges[k] = PairRange {
            start: start as u32,
            split: split as u32,
            pairs: pairs as u32,
            end: pairs as u32,
            inv_mass: 0.0,
        };
    }

    /// Ends the walls of the `k`-th particle, of mass `mass` (kg): with its 1/m when it
    /// has any lubricated pair (no division for the others, every particle of a run
    /// without lubrication).
    pub(crate) fn close(&mut self, k: usize, mass: f64) {
        let r = &mut self.ranges[k];
        r.end = self.list.len() as u32;
        if r.end > r.start {
            // as `damper_masses`' 1/m_a, bit for bit
            r.inv_mass = 1.0 / mass;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_damper_masses_are_the_computed_ones_in_either_order() {
        let (m_a, m_b) = (6.5e-14, 2.7e-13);
        let kind = DamperMasses::new(m_a, m_b);
        assert_eq!(kind.of(m_a, m_b), (damper_masses(m_a, m_b), true));
        assert_eq!(kind.of(m_b, m_a), (damper_masses(m_b, m_a), true));
        // masses of another kind are computed, not taken from the stored ones
        assert_eq!(kind.of(m_a, m_a), (damper_masses(m_a, m_a), false));
        assert_ne!(kind.of(m_a, m_a).0, kind.of(m_a, m_b).0);
        let wall = DamperMasses::new(m_a, f64::INFINITY);
        let (((inv_a, inv_wall), m_wall), _) = wall.of(m_a, f64::INFINITY);
        assert_eq!(
            (inv_a, inv_wall, m_wall),
            (1.0 / m_a, 0.0, 1.0 / (1.0 / m_a))
        );
        // m* = m_a m_b/(m_a + m_b) to rounding
        let ((_, m_eff), _) = kind.of(m_b, m_a);
        assert!((m_eff - m_a * m_b / (m_a + m_b)).abs() <= 1e-15 * m_eff);
    }

    /// The stored linear form J = D a − H u is the exact relaxation of the damper over
    /// h = dt/2: u(h) = a τ + (u − a h − a τ) e^{−x}, x = h/τ, τ = m*/c, J = m* (u(h) −
    /// u) = m* [a h g(x) − u (1 − e^{−x})], g = (1 − e^{−x})/x − e^{−x}, from weak (x =
    /// 1e-8) through moderate (5e-4 and 2e-3, either side of where
    /// [`relaxation_factors`] changes form; 0.05, 0.5) to strong (4) damping, approaching
    /// and separating. The reference g is its Taylor series summed to 30 terms for x ≤ 0.1
    /// (the closed form cancels there) and the closed form above, 1 − e^{−x} is
    /// `exp_m1`'s. Tolerance: 1e-12 relative to J, or 1e-13 of the pair's momentum scale
    /// m* (|a| h + |u|) (the closed forms' loss just above x = 1e-3; the series alone
    /// meet 1e-16).
    #[test]
    fn stored_impulse_is_the_exact_relaxation_over_half_a_step() {
        let (m_a, m_b, dt) = (2.0e-14, 3.0e-14, 1e-9);
        let h = 0.5 * dt;
        let masses = damper_masses(m_a, m_b);
        let m_eff = masses.1;
        let g = |x: f64| {
            if x > 0.1 {
                let e = (-x).exp();
                return (1.0 - e) / x - e;
            }
            // Σ_{m≥1} (−1)^{m+1} m x^m/(m + 1)!
            let (mut sum, mut power, mut factorial) = (0.0, 1.0, 1.0);
            for m in 1..=30 {
                power *= -x;
                factorial *= (m + 1) as f64;
                sum -= m as f64 * power / factorial;
            }
            sum
        };
        for x in [1e-8, 5e-4, 2e-3, 0.05, 0.5, 4.0] {
            let c = x * m_eff / h;
            let n = Vec3::new(0.0, 0.0, 1.0);
            let lp = LubricatedPair::new(1, n, (c, 1.0 / c), masses, &HalfStep::new(dt));
            let loss = -(-x).exp_m1();
            for (a, u) in [
                (3.0e2, -1.0e-3),
                (-2.0e2, 4.0e-4),
                (0.0, 2.0e-3),
                (5.0e1, 0.0),
            ] {
                let exact = m_eff * (a * h * g(x) - u * loss);
                let got = lp.drive * a - lp.hold * u;
                let scale = m_eff * (a.abs() * h + u.abs());
                assert!(
                    (got - exact).abs() <= (1e-12 * exact.abs()).max(1e-13 * scale),
                    "x {x}, a {a}, u {u}: {got:e} against {exact:e}"
                );
            }
        }
    }
}
