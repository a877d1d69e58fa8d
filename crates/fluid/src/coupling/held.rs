//! The drag held for each particle from the last exchange ([`Held`]) and the linear
//! form every DEM step reads of it ([`HeldForces`]).
//!
//! A held drag is valid while its particle stays within [`HELD_REACH`] cell sizes of
//! where it was at the exchange; its force is linear in the particle's velocity, so it
//! reaches the integrator as F₀ − γ v.

use colloidem_core::Vec3;

/// Distance (in cell sizes) a particle may move from where it was at the exchange and
/// still feel the drag held for it then (1 % of a cell: the trilinear interpolation of
/// the held fields changes by at most that fraction of a cell's difference).
pub const HELD_REACH: f64 = 0.01;

/// The drag on one particle held from the exchange: where it was, its drag coefficient,
/// the fluid velocity it sees, its pressure-gradient force and how that force responds
/// to the particle's velocity. The DEM step reads its linear form ([`HeldForces`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Held {
    pub(super) x: Vec3,
    /// β (N s/m).
    beta: f64,
    /// u_seen at x (m/s).
    u_seen: Vec3,
    /// −V_p ∇p at x (N), at the exchange.
    pub(super) pressure: Vec3,
    /// Response R of the held force to the particle's velocity (N s/m; see
    /// [`Held::response`]).
    response: f64,
    /// The particle's velocity at the exchange (m/s).
    pub(super) v0: Vec3,
}

/// What every DEM step reads of the held drags, per particle index: where each was held
/// (for the reach test) and its linear form F(v) = F₀ − γ v ([`Held::linear`]), in
/// arrays of their own. A step is then two streaming passes, the reach test and the
/// additions (a loop over the whole [`Held`] records, 144 B each, took ~80 instructions
/// and ~13 ns per particle, a quarter of a dilute chip's pair loop).
#[derive(Clone, Debug, Default)]
pub(super) struct HeldForces {
    pub(super) x: Vec<Vec3>,
    /// F₀ (N).
    pub(super) force0: Vec<Vec3>,
    /// γ (N s/m).
    pub(super) gamma: Vec<f64>,
}

impl HeldForces {
    pub(super) fn of(held: &[Held]) -> Self {
        let mut out = Self::default();
        for h in held {
            let (f0, gamma) = h.linear();
            out.x.push(h.x);
            out.force0.push(f0);
            out.gamma.push(gamma);
        }
        out
    }

    #[inline]
    pub(super) fn resize(&mut self, n: usize) {
        self.x.resize(n, Vec3::zeros());
        self.force0.resize(n, Vec3::zeros());
        self.gamma.resize(n, 0.0);
    }

    #[inline]
    pub(super) fn clear(&mut self) {
        self.x.clear();
        self.force0.clear();
        self.gamma.clear();
    }
}

impl Held {
    /// Values per particle in the checkpoint (the linear form is made from them).
    pub(super) const LEN: usize = 14;

    /// The held drag at `x` with coefficient `beta`, seen velocity `u_seen`, pressure
    /// force `pressure`, response `response` and velocity at the exchange `v0`.
    #[inline]
    pub(super) fn new(
        x: Vec3,
        beta: f64,
        u_seen: Vec3,
        pressure: Vec3,
        response: f64,
        v0: Vec3,
    ) -> Self {
        Self {
            x,
            beta,
            u_seen,
            pressure,
            response,
            v0,
        }
    }

    /// The linear form F(v) = F₀ − γ v: (F₀, γ), γ = β + R, F₀ = β u_seen − V_p ∇p_n +
    /// R v₀.
    #[inline]
    pub(super) fn linear(&self) -> (Vec3, f64) {
        (
            self.beta * self.u_seen + self.pressure + self.response * self.v0,
            self.beta + self.response,
        )
    }

    /// The drag at the exchange's fields, β (u_seen − v) (N).
    #[inline]
    pub(super) fn drag(&self, v: &Vec3) -> Vec3 {
        self.beta * (self.u_seen - v)
    }

    /// The response R (N s/m) of the held force to the particle's velocity v, so that
    /// F(v) = β (u_seen − v) − V_p ∇p_n − R (v − v₀), for a particle of hydrodynamic
    /// volume `volume` (m³) where the exchange is `k` (kg m⁻³ s⁻¹) and the voidage `eps`.
    /// In a cell where the exchange dominates the fluid's momentum balance, ε ∇p ≈
    /// −K (u − ⟨u_p⟩) (SPEC §5), so the pressure force follows the slip with r = V_p K/ε;
    /// and with the mixture's flux εu + φ⟨u_p⟩ held (continuity, SPEC §5), the fluid
    /// moves against the particles, δu = −c δ⟨u_p⟩ with c = φ/ε. The particle's own
    /// velocity stands in for its cell's mean: δ(u − v) = −(1 + c) δv, so R = β c +
    /// r (1 + c). Held fixed instead, the fields lag the particles by one exchange Δ: a
    /// collective mode of a mobile dense bed then changes per exchange by
    /// e^{−Δβ/m}(1 + c) − c (the pressure response alone leaves −c), unstable for c > 1
    /// once Δ ≫ m/β; with both responses the particles relax within the interval to
    /// the mixture's velocity and the mode decays. R vanishes in a dilute cell (c, r →
    /// 0) and the force is unchanged at the exchange itself (v = v₀), so the momentum
    /// balance is untouched.
    #[inline]
    pub(super) fn response(beta: f64, volume: f64, k: f64, eps: f64) -> f64 {
        let r = volume * k / eps;
        let c = (1.0 - eps) / eps;
        beta * c + r * (1.0 + c)
    }

    pub(super) fn to_values(self) -> [f64; Self::LEN] {
        let (x, u, p, w) = (self.x, self.u_seen, self.pressure, self.v0);
        [
            x.x,
            x.y,
            x.z,
            self.beta,
            u.x,
            u.y,
            u.z,
            p.x,
            p.y,
            p.z,
            self.response,
            w.x,
            w.y,
            w.z,
        ]
    }

    pub(super) fn from_values(v: &[f64]) -> Self {
        Self::new(
            Vec3::new(v[0], v[1], v[2]),
            v[3],
            Vec3::new(v[4], v[5], v[6]),
            Vec3::new(v[7], v[8], v[9]),
            v[10],
            Vec3::new(v[11], v[12], v[13]),
        )
    }
}
