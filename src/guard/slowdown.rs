//! Local slow-down: time-scale only the stretch of a joint trajectory around an unsafe run,
//! the fallback where reorientation finds no headroom (TOPP-RA's idea — slow the path where
//! a constraint binds — with the GSFS as the constraint, but jerk-continuous).

use crate::grasp::Gsfs;
use crate::predict::Predictor;
use crate::robot::JointLimits;
use crate::trajectory::hermite5;

/// Settings of the local slow-down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowdownOptions {
    /// Largest slow-down factor `G` on the plateau (default 4, as the uniform fallback).
    pub max_factor: f64,
    /// Ramp lengths tried (s); the one with the least added time wins.
    pub ramps: [f64; 4],
    /// The plateau reaches this far (s) beyond the unsafe run on each side (default 0.02).
    pub pad: f64,
}

impl Default for SlowdownOptions {
    fn default() -> Self {
        Self {
            max_factor: 4.0,
            ramps: [0.1, 0.2, 0.4, 0.8],
            pad: 0.02,
        }
    }
}

/// A stretch that was slowed down (sample indices of the trajectory it was planned on).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stretch {
    /// First sample of the stretch (kept).
    pub start: usize,
    /// Last sample of the stretch (kept, now `added` samples later).
    pub end: usize,
    /// Samples added (the added duration is `added · dt`).
    pub added: usize,
    /// Peak slow-down factor `G` on the plateau.
    pub factor: f64,
    /// Length of the ramp into the plateau (s; 0 when the stretch starts at rest).
    pub ramp_in: f64,
    /// Length of the ramp out of it (s; 0 when the stretch ends at rest).
    pub ramp_out: f64,
}

/// Why no local slow-down was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SlowdownError {
    /// The run touches the trajectory's first or last sample (a stretch needs a kept sample
    /// on each side), or the trajectory is not `dof`-shaped.
    #[error("the unsafe run reaches the trajectory's first or last sample")]
    AtEdge,
    /// No factor up to the maximum makes the stretch safe inside the limits.
    #[error(
        "slowing the stretch down locally (up to ×{max_factor}) does not make it safe inside the joint limits"
    )]
    Infeasible {
        /// The largest factor tried.
        max_factor: f64,
    },
}

/// The weight `w` of the slow-down and its integral, in original time.
#[derive(Debug, Clone, Copy)]
struct Profile {
    /// Stretch start, plateau start, plateau end, stretch end (s, original time from the
    /// trajectory's first sample).
    us: f64,
    p0: f64,
    p1: f64,
    ue: f64,
    /// `G − 1`.
    k: f64,
}

/// Quintic smoothstep, its derivative and its integral from 0, at `x ∈ [0, 1]`.
fn smooth(x: f64) -> (f64, f64, f64) {
    let x = x.clamp(0.0, 1.0);
    let (x2, x3) = (x * x, x * x * x);
    (
        x3 * (10.0 - 15.0 * x + 6.0 * x2),
        30.0 * x2 * (1.0 - x) * (1.0 - x),
        x2 * x2 * (2.5 - 3.0 * x + x2),
    )
}

impl Profile {
    /// `w(u)`, `w'(u)` (1/s) and `∫_{us}^{u} w` (s). A ramp of length 0 (a stretch that
    /// starts or ends where the robot is at rest) is a step of `w`.
    fn weight(&self, u: f64) -> (f64, f64, f64) {
        let (r0, r1) = (self.p0 - self.us, self.ue - self.p1);
        if u < self.p0 && r0 > 0.0 {
            let (s, ds, is) = smooth((u - self.us) / r0);
            (s, ds / r0, r0 * is)
        } else if u <= self.p1 || r1 <= 0.0 {
            (1.0, 0.0, 0.5 * r0 + (u.min(self.p1) - self.p0).max(0.0))
        } else {
            let (s, ds, is) = smooth((self.ue - u) / r1);
            (
                s,
                -ds / r1,
                0.5 * r0 + (self.p1 - self.p0) + r1 * (0.5 - is),
            )
        }
    }

    /// `∫w` over the stretch (s).
    fn area(&self) -> f64 {
        (self.p1 - self.p0) + 0.5 * ((self.p0 - self.us) + (self.ue - self.p1))
    }

    /// The original time `u` at new time `us + tau`, Newton's method safeguarded by the
    /// bracket `[us + tau/G, us + tau]` (`1 ≤ g ≤ G`); `guess` is a start inside it.
    fn invert(&self, tau: f64, guess: f64) -> f64 {
        let g_max = 1.0 + self.k;
        let (mut lo, mut hi) = (self.us + tau / g_max, (self.us + tau).min(self.ue));
        let mut u = guess.clamp(lo, hi);
        for _ in 0..50 {
            let (w, _, i) = self.weight(u);
            let f = (u - self.us) + self.k * i - tau;
            if f > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let next = u - f / (1.0 + self.k * w);
            let next = if next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
            if (next - u).abs() <= 1e-15 * (1.0 + u.abs()) || hi - lo <= 1e-14 {
                return next;
            }
            u = next;
        }
        u
    }
}

/// The workspace of the local slow-down: the stretch's new samples, allocated once per
/// trajectory length and reused.
///
/// The path is kept; only its timing changes. On the stretch `[u_s, u_e]` (original time) the
/// new time runs `g(u) ≥ 1` times slower than the original, `dτ/du = g(u)`, with
/// `g = 1 + (G − 1)·w(u)`: `w` rises from 0 to 1 over a ramp of length `r` by the quintic
/// smoothstep `6x⁵ − 15x⁴ + 10x³`, holds 1 on a plateau over the unsafe run, and falls back
/// over a ramp of the same length. The new state at new time `τ` is the original's at
/// `u(τ)`:
///
/// - `q̃ = q(u)`, `q̃' = q'(u)/g`, `q̃'' = q''(u)/g² − q'(u)·g'(u)/g³`
///
/// (chain rule; `q, q', q''` by quintic Hermite interpolation of the original samples). At
/// the stretch's edges `g = 1` and `g' = g'' = 0`, so position, velocity, acceleration and
/// jerk are continuous there, and every sample outside the stretch keeps its state (those
/// after it shifted by the added time). Velocities scale by `1/g` and the path accelerations
/// by `1/g²`: the inertial wrench shrinks toward the static one where the plateau holds.
///
/// The added duration is `(G − 1)·W` with `W = ∫w = plateau + r`; `G` is chosen so that it
/// is a whole number `m` of samples (the grid stays uniform), and the smallest `m` for which
/// every sample of the stretch is safe (margin `≤ −safety`) and inside every joint limit
/// (position, velocity, acceleration, central-difference jerk) is found by bisection, for
/// each of a few ramp lengths; the shortest wins.
#[derive(Debug, Clone)]
pub struct LocalSlowdown {
    limits: JointLimits,
    dt: f64,
    dof: usize,
    opts: SlowdownOptions,
    /// New samples of the best stretch found (row-major, `dof` per sample).
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
    margins: Vec<f64>,
    /// Scratch for a candidate.
    cq: Vec<f64>,
    cdq: Vec<f64>,
    cddq: Vec<f64>,
    cm: Vec<f64>,
}

/// Borrowed state of the trajectory a stretch is planned on.
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a> {
    /// Positions (rad), row-major.
    pub q: &'a [f64],
    /// Velocities (rad/s).
    pub dq: &'a [f64],
    /// Accelerations (rad/s²).
    pub ddq: &'a [f64],
    /// Margin of every sample.
    pub margins: &'a [f64],
}

impl LocalSlowdown {
    /// A workspace for trajectories of `limits.len()` joints sampled every `dt` (s).
    pub fn new(limits: &JointLimits, dt: f64, opts: SlowdownOptions) -> Self {
        Self {
            limits: limits.clone(),
            dt,
            dof: limits.len(),
            opts,
            q: Vec::new(),
            dq: Vec::new(),
            ddq: Vec::new(),
            margins: Vec::new(),
            cq: Vec::new(),
            cdq: Vec::new(),
            cddq: Vec::new(),
            cm: Vec::new(),
        }
    }

    /// The new samples of the last stretch [`LocalSlowdown::plan`] found, replacing samples
    /// `start..=end` (`end − start + 1 + added` samples): positions, velocities,
    /// accelerations (rad, rad/s, rad/s²; row-major) and margins.
    pub fn stretch_samples(&self) -> (&[f64], &[f64], &[f64], &[f64]) {
        (&self.q, &self.dq, &self.ddq, &self.margins)
    }

    /// The shortest local slow-down around the unsafe run `run = (first, last)` (sample
    /// indices) of `traj` that makes every sample of its stretch safe by `safety` and keeps
    /// it inside every joint limit; its samples are then in
    /// [`LocalSlowdown::stretch_samples`]. Unsafe samples of `traj.margins` near the run
    /// are covered by the plateau too.
    pub fn plan(
        &mut self,
        predictor: &mut Predictor,
        gsfs: &Gsfs,
        traj: Samples<'_>,
        run: (usize, usize),
        safety: f64,
    ) -> Result<Stretch, SlowdownError> {
        let (dof, dt) = (self.dof, self.dt);
        let n = traj.margins.len();
        if dof == 0
            || n < 3
            || [traj.q.len(), traj.dq.len(), traj.ddq.len()]
                .iter()
                .any(|&l| l != n * dof)
            || run.0 == 0
            || run.1 + 1 >= n
            || run.0 > run.1
        {
            return Err(SlowdownError::AtEdge);
        }
        let pad = (self.opts.pad / dt).round() as usize;
        let mut best: Option<Stretch> = None;
        let unsafe_at = |i: usize| traj.margins.get(i).is_some_and(|&m| m > -safety);
        for ramp in self.opts.ramps {
            let r = ((ramp / dt).round() as usize).max(2);
            // The plateau covers the run and every unsafe sample its ramps would reach. A
            // side where the robot is at rest within a ramp's length needs no ramp: the
            // stretch starts (or ends) there, slowed at once.
            let (mut a, mut b) = (run.0.saturating_sub(pad), run.1 + pad);
            let (mut s, mut e);
            loop {
                s = (a.saturating_sub(r)..a)
                    .rev()
                    .find(|&i| self.at_rest(traj, i))
                    .unwrap_or(a.saturating_sub(r));
                e = (b + 1..=(b + r).min(n - 1))
                    .find(|&i| self.at_rest(traj, i))
                    .unwrap_or(b + r);
                if self.at_rest(traj, s) {
                    a = s;
                }
                if e < n && self.at_rest(traj, e) {
                    b = e;
                }
                let (na, nb) = (
                    (s..a).find(|&i| unsafe_at(i)),
                    (b + 1..=e.min(n - 1)).rev().find(|&i| unsafe_at(i)),
                );
                if na.is_none() && nb.is_none() {
                    break;
                }
                a = na.unwrap_or(a);
                b = nb.unwrap_or(b);
                if a == 0 || b + 1 >= n {
                    break;
                }
            }
            let ramped_in = s < a;
            let ramped_out = b < e;
            if (ramped_in && a < r + 1) || e + 1 > n || (ramped_out && e + 1 >= n) || a == b {
                continue;
            }
            let (s, e) = (s, e);
            let prof = |m: usize| {
                let p = Profile {
                    us: s as f64 * dt,
                    p0: a as f64 * dt,
                    p1: b as f64 * dt,
                    ue: e as f64 * dt,
                    k: 0.0,
                };
                Profile {
                    k: m as f64 * dt / p.area(),
                    ..p
                }
            };
            let area = prof(0).area();
            let m_max = (((self.opts.max_factor - 1.0) * area) / dt).floor() as usize;
            if m_max == 0 {
                continue;
            }
            // The smallest safe m: doubling from 1 until one is safe, then bisection between
            // the last unsafe and the first safe one. (Not from the largest down: a large
            // factor steepens the ramps, whose added accelerations can break a limit or
            // make the object slip where a moderate factor is safe.)
            let limit = best.map_or(m_max, |b| b.added.saturating_sub(1).min(m_max));
            let (mut lo, mut hi) = (0usize, 0usize); // lo unsafe (0: untested), hi safe
            let mut m = 1;
            while m <= limit {
                if self.candidate(predictor, gsfs, traj, s, e, prof(m), safety) {
                    hi = m;
                    break;
                }
                lo = m;
                m = if m == limit {
                    limit + 1
                } else {
                    (2 * m).min(limit)
                };
            }
            if hi == 0 {
                continue;
            }
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if self.candidate(predictor, gsfs, traj, s, e, prof(mid), safety) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            // Keep the samples of `hi` (the last candidate evaluated may be another).
            if !self.candidate(predictor, gsfs, traj, s, e, prof(hi), safety) {
                continue;
            }
            std::mem::swap(&mut self.q, &mut self.cq);
            std::mem::swap(&mut self.dq, &mut self.cdq);
            std::mem::swap(&mut self.ddq, &mut self.cddq);
            std::mem::swap(&mut self.margins, &mut self.cm);
            best = Some(Stretch {
                start: s,
                end: e,
                added: hi,
                factor: 1.0 + prof(hi).k,
                ramp_in: (a - s) as f64 * dt,
                ramp_out: (e - b) as f64 * dt,
            });
        }
        best.ok_or(SlowdownError::Infeasible {
            max_factor: self.opts.max_factor,
        })
    }

    /// True when sample `i` of `traj` is at rest (every joint's velocity within 1e-6 rad/s
    /// and acceleration within 1e-3 rad/s²): a slow-down may start or end there at once.
    fn at_rest(&self, traj: Samples<'_>, i: usize) -> bool {
        let row = i * self.dof..(i + 1) * self.dof;
        match (traj.dq.get(row.clone()), traj.ddq.get(row)) {
            (Some(v), Some(a)) => {
                v.iter().all(|x| x.abs() <= 1e-6) && a.iter().all(|x| x.abs() <= 1e-3)
            }
            _ => false,
        }
    }

    /// Builds the stretch `s..=e` slowed by `p` into the candidate buffers and checks it:
    /// true when every new sample is safe and inside the limits.
    #[allow(clippy::too_many_arguments)]
    fn candidate(
        &mut self,
        predictor: &mut Predictor,
        gsfs: &Gsfs,
        traj: Samples<'_>,
        s: usize,
        e: usize,
        p: Profile,
        safety: f64,
    ) -> bool {
        let count = self.build(traj, s, e, p);
        self.check(predictor, gsfs, traj, s, e, count, safety)
    }

    /// The new samples of the stretch `s..=e` of `traj` slowed by `p`, into the candidate
    /// buffers; returns their count.
    fn build(&mut self, traj: Samples<'_>, s: usize, e: usize, p: Profile) -> usize {
        let (dof, dt) = (self.dof, self.dt);
        let added = ((p.k * p.area()) / dt).round() as usize;
        let count = e - s + 1 + added;
        for v in [&mut self.cq, &mut self.cdq, &mut self.cddq] {
            v.clear();
            v.resize(count * dof, 0.0);
        }
        self.cm.clear();
        self.cm.resize(count, f64::INFINITY);
        let mut u = p.us;
        for i in 0..count {
            let row = i * dof..(i + 1) * dof;
            if i == 0 || i + 1 == count {
                // The kept edge samples, bit for bit.
                let k = if i == 0 { s } else { e };
                let src = k * dof..(k + 1) * dof;
                self.cq[row.clone()].copy_from_slice(&traj.q[src.clone()]);
                self.cdq[row.clone()].copy_from_slice(&traj.dq[src.clone()]);
                self.cddq[row].copy_from_slice(&traj.ddq[src]);
                continue;
            }
            let tau = i as f64 * dt;
            u = p.invert(tau, u + dt);
            let (w, dw, _) = p.weight(u);
            let g = 1.0 + p.k * w;
            let dg = p.k * dw;
            let x = u / dt;
            let k = (x.floor() as usize).clamp(s, e - 1);
            let frac = (x - k as f64).clamp(0.0, 1.0);
            for j in 0..dof {
                let at = |i: usize| {
                    (
                        traj.q[i * dof + j],
                        traj.dq[i * dof + j],
                        traj.ddq[i * dof + j],
                    )
                };
                let (qp, v, a) = hermite5(at(k), at(k + 1), dt, frac);
                self.cq[i * dof + j] = qp;
                self.cdq[i * dof + j] = v / g;
                self.cddq[i * dof + j] = a / (g * g) - v * dg / (g * g * g);
            }
        }
        count
    }

    /// True when the `count` candidate samples replacing `s..=e` are inside every limit and
    /// safe by `safety`; their margins go to the candidate buffer.
    #[allow(clippy::too_many_arguments)]
    fn check(
        &mut self,
        predictor: &mut Predictor,
        gsfs: &Gsfs,
        traj: Samples<'_>,
        s: usize,
        e: usize,
        count: usize,
        safety: f64,
    ) -> bool {
        let (dof, dt) = (self.dof, self.dt);
        // Limits, jerk by central differences with the kept neighbours outside.
        let l = &self.limits;
        let n = traj.margins.len();
        let ddq_at = |i: isize, j: usize| -> f64 {
            if i < 0 {
                traj.ddq[s.saturating_sub(1) * dof + j]
            } else if i as usize >= count {
                traj.ddq[(e + 1).min(n - 1) * dof + j]
            } else {
                self.cddq[i as usize * dof + j]
            }
        };
        let mut jerk = [0.0; 16];
        for i in 0..count {
            let row = i * dof..(i + 1) * dof;
            if l.check_position(&self.cq[row.clone()]).is_some()
                || l.check_velocity(&self.cdq[row.clone()]).is_some()
                || l.check_acceleration(&self.cddq[row]).is_some()
            {
                return false;
            }
            for (j, jk) in jerk.iter_mut().enumerate().take(dof) {
                *jk = (ddq_at(i as isize + 1, j) - ddq_at(i as isize - 1, j)) / (2.0 * dt);
            }
            if l.check_jerk(&jerk[..dof.min(16)]).is_some() {
                return false;
            }
        }
        for i in 0..count {
            let row = i * dof..(i + 1) * dof;
            let m = match predictor.predict(
                &self.cq[row.clone()],
                &self.cdq[row.clone()],
                &self.cddq[row],
            ) {
                Ok(pr) => gsfs.margin(&pr.wrench),
                Err(_) => return false,
            };
            self.cm[i] = m;
            if m.is_nan() || m > -safety {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests;
