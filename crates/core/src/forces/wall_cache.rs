//! The wall cache of the force loop: which walls each particle can reach, refreshed with
//! the neighbour lists, so that most wall queries are skipped or limited to the walls
//! listed ([`WallClearance`]).
//!
//! Invariant: a wall is left out only when it is out of reach (the distance to a fixed
//! surface changes by at most the displacement), so the cache changes which queries run,
//! never a force: the walls queried are still visited in ascending order.

use super::ForceContext;
use crate::Vec3;
use crate::particles::ParticleSet;
use crate::walls::WallContact;

/// Which walls each particle can reach, so that the wall queries can be skipped or
/// limited: at a refresh, each particle's position x₀, the walls within its reach plus a
/// margin m (reach = radius + the model's range), and its slack s = min over their
/// contacts of (distance − reach) (s = m when none is that close). The distance to a
/// fixed surface changes by at most the displacement, so a particle with |x − x₀| < s is
/// out of reach of every wall, and one with |x − x₀| < m out of reach of every wall but
/// those listed (a wrap through a periodic side is a displacement of a box length: every
/// wall is queried).
#[derive(Clone, Debug, Default)]
pub(super) struct WallClearance {
    /// Positions at the refresh, m.
    origin: Vec<Vec3>,
    /// s² (0: never skip), m².
    slack2: Vec<f64>,
    /// m², m².
    margin2: f64,
    /// `near[offsets[i]..offsets[i + 1]]`: the walls within reach + m of particle i at the
    /// refresh, ascending.
    offsets: Vec<u32>,
    near: Vec<u32>,
    /// Scratch buffer of the wall queries.
    scratch: Vec<WallContact>,
}

impl WallClearance {
    /// Whether the cache was refreshed for `n` particles (the count may have changed
    /// without a rebuild of the lists only through a refresh being due anyway).
    #[inline]
    pub(super) fn covers(&self, n: usize) -> bool {
        self.origin.len() == n
    }

    /// Recomputes the walls within reach and the slacks of every particle (margin:
    /// `ctx.neighbors.skin()`).
    pub(super) fn refresh(&mut self, p: &ParticleSet, ctx: &ForceContext<'_>) {
        let margin = ctx.neighbors.skin();
        self.margin2 = margin * margin;
        self.origin.clear();
        self.origin.extend_from_slice(&p.x);
        self.slack2.clear();
        self.offsets.clear();
        self.offsets.push(0);
        self.near.clear();
        for i in 0..p.len() {
            let si = p.species[i] as usize;
            let mut slack = margin;
            for (w, wall) in ctx.walls.iter().enumerate() {
                let model = &ctx.wall_models[si * ctx.walls.len() + w];
                let reach = p.radius[i] + model.range().max(0.0);
                wall.contacts(&p.x[i], reach + margin, &mut self.scratch);
                if !self.scratch.is_empty() {
                    self.near.push(w as u32);
                }
                for c in &self.scratch {
                    slack = slack.min(c.distance - reach);
                }
            }
            self.slack2
                .push(if slack > 0.0 { slack * slack } else { 0.0 });
            self.offsets.push(self.near.len() as u32);
        }
    }

    /// The walls particle `i` at `x` may reach: Some(none) within its slack of where it
    /// was at the refresh, Some(those listed then, ascending) within the margin, else None
    /// (every wall).
    #[inline(always)]
    pub(super) fn walls_in_reach(&self, i: usize, x: &Vec3) -> Option<&[u32]> {
        let moved2 = (x - self.origin[i]).norm_squared();
        if moved2 < self.slack2[i] {
            Some(&[])
        } else {
            (moved2 < self.margin2)
                .then(|| &self.near[self.offsets[i] as usize..self.offsets[i + 1] as usize])
        }
    }
}
