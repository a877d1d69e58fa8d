//! The momentum equation of one velocity component on its staggered control volumes:
//! the constant viscous operator (links, wall terms), the per-step face coefficients
//! (ε, drag, Darcy, time derivative) and the right-hand side (old time level, explicit
//! convection, pressure gradient, exchange, body force, boundary values and the deferred
//! part of the second-order wall closure). Every row is integrated over its control
//! volume V_f = d_f A_a (d_f = h_a, or h_a/2 on a domain face).

use super::config::Face;
use super::layout::{FaceBc, Layout};
use super::stencil::Stencil;

/// The geometry-dependent part of one component's operator.
pub(crate) struct ViscousParts {
    /// (f, g, coef): rhs[f] += coef · u[g] for a fixed neighbour g carrying a
    /// prescribed (inlet) value.
    pub dirichlet: Vec<(u32, u32, f64)>,
    /// (f, o, coef): deferred part of the second-order wall closure, rhs[f] += coef · u[o].
    pub walls: Vec<(u32, u32, f64)>,
}

/// Fills the viscous links and wall terms of component `a` into `op` (links and bcd) and
/// returns the boundary couplings. `unknown[b]` marks the unknown faces of each axis;
/// `solid` the solid cells; `is_inlet_face[f]` the faces of component a on a velocity
/// inlet. `nu` is the kinematic viscosity.
#[allow(clippy::too_many_arguments)]
pub(crate) fn build_viscous(
    lay: &Layout,
    a: usize,
    unknown: &[bool],
    solid: &[bool],
    is_inlet_face: &[bool],
    nu: f64,
    second_order: bool,
    op: &mut Stencil,
) -> ViscousParts {
    let mut parts = ViscousParts {
        dirichlet: Vec::new(),
        walls: Vec::new(),
    };
    let h = lay.h;
    let d = lay.fd[a];
    for v in op.link.iter_mut() {
        v.fill(0.0);
    }
    op.bcd.fill(0.0);
    op.extra.fill(0.0);
    let area_a = lay.area(a);
    for f in 0..lay.nface(a) {
        if !unknown[f] {
            continue;
        }
        let q = lay.face_coords(a, f);
        let da = lay.cv_length(a, q[a]);
        for b in 0..3 {
            if b == a && lay.periodic[a] && lay.n[a] == 1 {
                continue;
            }
            if b != a && lay.periodic[b] && d[b] == 1 {
                continue;
            }
            let coef = if b == a {
                nu * area_a / h[a]
            } else {
                let c = 3 - a - b; // the third axis
                nu * da * h[c] / h[b]
            };
            for up in [true, false] {
                // whether the neighbour along ±b is a no-slip wall (velocity fixed to 0)
                let wall = match lay.face_step(a, q, b, up) {
                    Some(qn) => {
                        let g = lay.face(a, qn);
                        if unknown[g] {
                            if up {
                                op.link[b][f] = coef;
                            }
                            false
                        } else if b == a {
                            // fixed normal neighbour at distance h_a (wall face, solid face,
                            // inlet face)
                            op.bcd[f] += coef;
                            if is_inlet_face[g] {
                                parts.dirichlet.push((f as u32, g as u32, coef));
                            }
                            false
                        } else {
                            // fixed tangential neighbour: a solid row (wall at h_b/2) or the
                            // edge of a solid block (zero at distance h_b)
                            let (lo, hi) = lay.face_cells(a, qn);
                            let all_solid =
                                lo.is_none_or(|x| solid[x]) && hi.is_none_or(|x| solid[x]);
                            if !all_solid {
                                op.bcd[f] += coef;
                            }
                            all_solid
                        }
                    }
                    None => {
                        if b == a {
                            // a boundary face with a pressure condition: zero normal gradient
                            continue;
                        }
                        let face = Face::new(b, up);
                        match lay.bc[face.index()] {
                            FaceBc::Periodic => false,
                            FaceBc::Wall => true,
                            // velocity inlet: zero tangential velocity
                            FaceBc::Bc(_) => !is_pressure_face(lay, face),
                        }
                    }
                };
                if wall {
                    wall_term(
                        lay,
                        a,
                        q,
                        b,
                        up,
                        f,
                        coef,
                        unknown,
                        second_order,
                        op,
                        &mut parts,
                    );
                }
            }
        }
    }
    parts
}

/// Whether a domain face carries a pressure condition.
#[inline]
pub(crate) fn is_pressure_face(lay: &Layout, face: Face) -> bool {
    lay.pressure[face.index()]
}

/// A no-slip wall (or zero tangential inlet velocity) at half a cell from face `f`
/// along ±b: the linear closure adds 2·coef to the diagonal; the second-order
/// (quadratic) closure, when the face on the other side is an unknown, adds 3·coef and
/// defers +coef/3 · u(opposite) to the right-hand side.
#[allow(clippy::too_many_arguments)]
fn wall_term(
    lay: &Layout,
    a: usize,
    q: [usize; 3],
    b: usize,
    up: bool,
    f: usize,
    coef: f64,
    unknown: &[bool],
    second_order: bool,
    op: &mut Stencil,
    parts: &mut ViscousParts,
) {
    let opposite = lay
        .face_step(a, q, b, !up)
        .map(|qo| lay.face(a, qo))
        .filter(|&o| unknown[o]);
    match opposite {
        Some(o) if second_order => {
            op.bcd[f] += 3.0 * coef;
            parts.walls.push((f as u32, o as u32, coef / 3.0));
        }
        _ => op.bcd[f] += 2.0 * coef,
    }
}

/// Inputs of the right-hand side of component `a`.
pub(crate) struct RhsInputs<'a> {
    pub lay: &'a Layout,
    pub a: usize,
    pub unknown: &'a [bool],
    /// Velocity of this component at the old level (or current iterate).
    pub u: &'a [f64],
    /// Superficial face fluxes A ε u of the three axes (old level).
    pub flux: [&'a [f64]; 3],
    pub eps_f: &'a [f64],
    /// ε of the old level on the faces.
    pub eps_old_f: &'a [f64],
    pub kup_f: &'a [f64],
    pub p: &'a [f64],
    /// Pressure on each domain face with a pressure condition ([`Face::index`] order).
    pub pbc: [f64; 6],
    pub inv_dt: f64,
    pub rho: f64,
    pub body: f64,
    pub convection: bool,
}

/// rhs ← integrated right-hand side of component `a` on its unknown faces (0 elsewhere);
/// the boundary couplings are added by [`add_couplings`].
pub(crate) fn assemble_rhs(inp: &RhsInputs<'_>, rhs: &mut [f64]) {
    let lay = inp.lay;
    let a = inp.a;
    let area = lay.area(a);
    let (plo_bc, phi_bc) = (
        inp.pbc[Face::new(a, false).index()],
        inp.pbc[Face::new(a, true).index()],
    );
    super::par::for_box(lay.fd[a], rhs, |q, f, r| {
        if !inp.unknown[f] {
            *r = 0.0;
            return;
        }
        let (lo, hi) = lay.face_cells(a, q);
        let vol = lay.cv_length(a, q[a]) * area;
        let mut plo = lo.map_or(plo_bc, |c| inp.p[c]);
        let mut phi = hi.map_or(phi_bc, |c| inp.p[c]);
        if inp.convection {
            // inflow through a pressure face (an unknown boundary face): the fluid enters
            // from rest, so the face's pressure is its total pressure and the static
            // pressure is p_b − ½ρu_n² (explicit in u^n)
            let dynamic = 0.5 * inp.rho * inp.u[f] * inp.u[f];
            match (lo, hi) {
                (None, _) if inp.u[f] > 0.0 => plo -= dynamic,
                (_, None) if inp.u[f] < 0.0 => phi -= dynamic,
                _ => {}
            }
        }
        let ef = inp.eps_f[f];
        let mut v = vol
            * (inp.eps_old_f[f] * inp.u[f] * inp.inv_dt + inp.kup_f[f] + ef * inp.body / inp.rho)
            - area * ef * (phi - plo) / inp.rho;
        if inp.convection {
            v -= convection(inp, q, f);
        }
        *r = v;
    });
}

/// Integrated convective flux Σ Φ ū over the control volume of face f (component a) at
/// face-grid coordinates q.
#[inline]
fn convection(inp: &RhsInputs<'_>, q: [usize; 3], f: usize) -> f64 {
    let lay = inp.lay;
    let a = inp.a;
    let u = inp.u;
    let uf = u[f];
    let mut s = 0.0;
    // along a: control-volume faces at the cell centres
    if !(lay.periodic[a] && lay.n[a] == 1) {
        let qa = inp.flux[a];
        match lay.face_step(a, q, a, true) {
            Some(qn) => {
                let g = lay.face(a, qn);
                s += 0.25 * (qa[f] + qa[g]) * (uf + u[g]);
            }
            None => s += qa[f] * uf,
        }
        match lay.face_step(a, q, a, false) {
            Some(qn) => {
                let g = lay.face(a, qn);
                s -= 0.25 * (qa[f] + qa[g]) * (uf + u[g]);
            }
            None => s -= qa[f] * uf,
        }
    }
    // the cells beside the face (coordinates)
    let hi = (q[a] < lay.n[a]).then_some(q);
    let lo = if q[a] > 0 {
        let mut c = q;
        c[a] -= 1;
        Some(c)
    } else if lay.periodic[a] {
        let mut c = q;
        c[a] = lay.n[a] - 1;
        Some(c)
    } else {
        None
    };
    // across the other axes: control-volume faces on the cell edges
    for b in 0..3 {
        if b == a || (lay.periodic[b] && lay.n[b] == 1) {
            continue;
        }
        let qb = inp.flux[b];
        for up in [true, false] {
            let mut phi = 0.0;
            for cc in [lo, hi].into_iter().flatten() {
                let (fl, fu) = lay.cell_faces(b, cc);
                phi += 0.5 * qb[if up { fu } else { fl }];
            }
            let ub = match lay.face_step(a, q, b, up) {
                Some(qn) => 0.5 * (uf + u[lay.face(a, qn)]),
                None => {
                    // a pressure face: zero gradient where the fluid leaves, no
                    // tangential velocity where it enters (from rest)
                    let inflow = if up { phi < 0.0 } else { phi > 0.0 };
                    if lay.pressure[Face::new(b, up).index()] && !inflow {
                        uf
                    } else {
                        0.0
                    }
                }
            };
            if up {
                s += phi * ub;
            } else {
                s -= phi * ub;
            }
        }
    }
    s
}

/// Adds the boundary couplings: prescribed neighbour values (from `u_fixed`, the new
/// level) and the deferred wall closure (from `u_lag`).
pub(crate) fn add_couplings(parts: &ViscousParts, u_fixed: &[f64], u_lag: &[f64], rhs: &mut [f64]) {
    for &(f, g, c) in &parts.dirichlet {
        rhs[f as usize] += c * u_fixed[g as usize];
    }
    for &(f, o, c) in &parts.walls {
        rhs[f as usize] += c * u_lag[o as usize];
    }
}
