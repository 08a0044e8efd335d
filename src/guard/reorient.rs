//! Reorientation at a slip sample (paper eq. 10): Levenberg–Marquardt over a rotation vector
//! that turns the object about its centre of mass so that the grasp can resist the required
//! wrench. The wrench is rotated, not the polytope: turning the object by `Q` (in `B`) with
//! the world-frame load unchanged makes the required wrench `w' = [Qᵀ n; Qᵀ f]`.

use nalgebra::{Rotation3, Vector3};

use crate::grasp::Gsfs;
use crate::spatial::{Force, rotation_log};

/// Settings, with the defaults of [`ReorientOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReorientOptions {
    /// Weight `k1` of the rotation angle (per rad, default 0.1).
    pub k1: f64,
    /// Required margin inside the GSFS: success means `margin ≤ −safety` (default 0.01; the
    /// GSFS's margin units: N, or dimensionless for a cone).
    pub safety: f64,
    /// Smoothing `τ` of the max over facets (default 0.002).
    pub tau: f64,
    /// Hinge gain `K` (default 200).
    pub hinge: f64,
    /// Largest reorientation from the previous sample (rad, default π/2).
    pub max_angle: f64,
    /// LM iterations per start (default 60).
    pub max_iterations: usize,
    /// LM starts tried at most (1 ..= 13, default 13): no rotation first, then ±0.3 and
    /// ±1 rad about each axis. With `max_iterations`, the work budget of one reorientation
    /// (at most `starts × max_iterations` LM iterations).
    pub starts: usize,
}

/// The LM starts there are: no rotation, then ±0.3 and ±1 rad about each axis.
pub const START_COUNT: usize = 13;

impl Default for ReorientOptions {
    fn default() -> Self {
        Self {
            k1: 0.1,
            safety: 0.01,
            tau: 0.002,
            hinge: 200.0,
            max_angle: std::f64::consts::FRAC_PI_2,
            max_iterations: 60,
            starts: START_COUNT,
        }
    }
}

/// The result of one reorientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reorientation {
    /// `Q`: the rotation applied to the object in `B` (new orientation `W_R_B · Q`).
    pub rotation: Rotation3<f64>,
    /// Angle from the previous sample's orientation to the new one (rad).
    pub angle: f64,
    /// Margin of the wrench before.
    pub margin_before: f64,
    /// Margin of the rotated wrench.
    pub margin_after: f64,
    /// LM iterations used (all starts).
    pub iterations: usize,
    /// `margin_after ≤ −safety` and `angle ≤ max_angle`.
    pub success: bool,
}

/// The wrench `[Qᵀ n; Qᵀ f]` of the same world load on the object turned by `Q`.
#[inline]
pub fn rotate_wrench(q: &Rotation3<f64>, w: &Force) -> Force {
    Force::new(
        q.inverse_transform_vector(&w.angular),
        q.inverse_transform_vector(&w.linear),
    )
}

fn softplus(x: f64, s: f64) -> f64 {
    if x / s > 30.0 {
        x
    } else {
        s * (x / s).exp().ln_1p()
    }
}

/// Width of the softplus that smooths the cost's two hinges (N of scaled wrench for the
/// margin, rad for the angle): the smooth hinge is within `width·ln 2 ≈ 0.0035` of the
/// sharp one, small against the default safety margin, and wide enough that a finite
/// difference of [`FD_STEP`] sees its slope.
const HINGE_WIDTH: f64 = 0.005;
/// Added to `angle²` under the square root of the angle term (rad²), so that the cost is
/// differentiable at zero rotation; `√(a² + 1e-8)` is within 1e-4 rad of `|a|`.
const ANGLE_SMOOTHING: f64 = 1e-8;
/// Step of the forward-difference gradient (rad of rotation vector): well above rounding
/// (the cost is O(1), so its error is ~1e-16/1e-7 ≈ 1e-9) and far below the steps taken.
const FD_STEP: f64 = 1e-7;
/// First Levenberg–Marquardt damping λ; divided by 3 after an accepted step, multiplied by
/// 4 after a rejected one (Nielsen's schedule, coarsened), kept above [`LAMBDA_MIN`].
const LAMBDA_START: f64 = 1e-3;
/// Smallest damping: the step is then the Gauss–Newton step up to rounding.
const LAMBDA_MIN: f64 = 1e-12;
/// Longest step (rad of rotation vector, ≈ 29°): beyond it the rotation's linearisation in
/// the gradient no longer predicts the cost, and a step could jump past the feasible cap
/// the angle limit allows.
const MAX_STEP: f64 = 0.5;
/// Trials per iteration, each with 4× the damping, before the iteration gives up.
const DAMPING_TRIALS: usize = 20;
/// A gradient smaller than this (per rad) is flat: the search stops.
const FLAT_GRADIENT: f64 = 1e-12;
/// An accepted step shorter than this (rad) ends the search: it has converged.
const CONVERGED_STEP: f64 = 1e-10;

struct Problem<'a> {
    gsfs: &'a Gsfs,
    w: Force,
    prev_to_cur: Rotation3<f64>,
    o: ReorientOptions,
}

impl Problem<'_> {
    fn angle(&self, q: &Rotation3<f64>) -> f64 {
        rotation_log(&(self.prev_to_cur * q)).norm()
    }

    fn cost(&self, rho: &Vector3<f64>) -> f64 {
        let q = Rotation3::new(*rho);
        let d = self
            .gsfs
            .smooth_margin(&rotate_wrench(&q, &self.w), self.o.tau);
        let a = self.angle(&q);
        let s = HINGE_WIDTH;
        self.o.hinge * (softplus(d + self.o.safety, s) + softplus(a - self.o.max_angle, s))
            + self.o.k1 * (a * a + ANGLE_SMOOTHING).sqrt()
    }

    /// An LM search from `rho`, no iteration run yet.
    fn lm_start(&self, rho: Vector3<f64>) -> Lm {
        Lm {
            rho,
            c: self.cost(&rho),
            lambda: LAMBDA_START,
            it: 0,
            over: false,
        }
    }

    /// Up to `n` more iterations of the LM search `st`; whether it is over (converged,
    /// flat, no improving step, or `max_iterations` run).
    fn lm_iterate(&self, st: &mut Lm, n: usize) -> bool {
        let h = FD_STEP;
        let mut ran = 0;
        while !st.over && ran < n {
            if st.it >= self.o.max_iterations {
                st.over = true;
                break;
            }
            st.it += 1;
            ran += 1;
            let (rho, c) = (st.rho, st.c);
            // Gradient of c by forward differences (three costs; the step's truncation error,
            // ~h, is far below what the damped step needs); J = ∇r = r/2 ∇c.
            let mut g = Vector3::zeros();
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = h;
                g[k] = (self.cost(&(rho + e)) - c) / h;
            }
            if !g.iter().all(|x| x.is_finite()) || g.norm() < FLAT_GRADIENT {
                st.over = true;
                break;
            }
            // Rank-one Gauss–Newton with damping: δ = −J r / (|J|² + λ), in terms of c:
            // J r = r²/2 ∇c, |J|² = r²/4 |∇c|²  ⇒  δ = −2 ∇c / (|∇c|² + 4λ/r²).
            let r2 = c.exp();
            let mut improved = false;
            for _ in 0..DAMPING_TRIALS {
                let step = -g * (2.0 / (g.norm_squared() + 4.0 * st.lambda / r2.max(1e-300)));
                let step = if step.norm() > MAX_STEP {
                    step * (MAX_STEP / step.norm())
                } else {
                    step
                };
                let trial = rho + step;
                let ct = self.cost(&trial);
                if ct < c {
                    let small = step.norm() < CONVERGED_STEP;
                    st.rho = trial;
                    st.c = ct;
                    st.lambda = (st.lambda / 3.0).max(LAMBDA_MIN);
                    improved = !small;
                    break;
                }
                st.lambda *= 4.0;
            }
            if !improved {
                st.over = true;
            }
        }
        st.over || st.it >= self.o.max_iterations
    }
}

/// An LM search in progress: the rotation vector, its cost, the damping, the iterations run.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Lm {
    rho: Vector3<f64>,
    c: f64,
    lambda: f64,
    it: usize,
    over: bool,
}

/// Reorients the object at a sample whose required wrench (in `B`) is `w`; `prev_to_cur` is
/// the previous sample's orientation relative to this one's, `R_prevᵀ R_cur`.
///
/// Cost, minimised over `ρ` with `Q = exp(ρ)`: `exp(D(w') + k1·|α|)` with `α` the angle from
/// the previous sample's orientation to the new one. With the plain distance `D = d` the
/// minimiser sits where the margin's slope equals `k1` — far past the boundary for a small
/// `k1`, or at no rotation for a large one; the paper's "just enough" reorientation (8° for
/// Task 1) comes from stopping once inside. Here `D` is a hinge that makes "inside by the
/// safety margin, with the least rotation" the minimiser itself:
/// `D = K·softplus(d_τ(w') + safety)`, with `d_τ` the log-sum-exp smoothing of the
/// max-over-facets margin ([`Gsfs::smooth_margin`], an upper bound within `τ ln F`, so
/// `d_τ ≤ −safety` guarantees the hard margin is too). The smoothing gives the optimiser a
/// slope where the hard maximum switches facets. A second hinge keeps `|α| ≤ max_angle`.
/// LM runs on the residual `r = exp(cost/2)` (so `r² = exp(cost)`, eq. 10) from no rotation,
/// and, only if that does not reach the target, from ±0.3 and ±1 rad about each axis of `B`,
/// keeping the best.
/// Allocation-free.
pub fn reorient(
    gsfs: &Gsfs,
    w: &Force,
    prev_to_cur: &Rotation3<f64>,
    opts: &ReorientOptions,
) -> Reorientation {
    let mut search = ReorientSearch::new(w, prev_to_cur, opts);
    loop {
        if let Some(r) = search.run_start(gsfs) {
            return r;
        }
    }
}

/// [`reorient`] one LM start at a time, so that a caller with a time budget (the online
/// guard's cycle) can spread the starts over several calls: [`ReorientSearch::run_start`] until
/// it returns the result, which is then [`reorient`]'s, bit for bit. Allocation-free, `Copy`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReorientSearch {
    w: Force,
    prev_to_cur: Rotation3<f64>,
    opts: ReorientOptions,
    /// The next start's index (of `START_COUNT`).
    next: usize,
    best: Option<(Vector3<f64>, f64)>,
    iterations: usize,
    /// The start in progress, if one is.
    current: Option<Lm>,
}

impl ReorientSearch {
    /// A search for the wrench `w` (in `B`) with `prev_to_cur` = `R_prevᵀ R_cur`, as
    /// [`reorient`]'s arguments; no start run yet.
    pub fn new(w: &Force, prev_to_cur: &Rotation3<f64>, opts: &ReorientOptions) -> Self {
        Self {
            w: *w,
            prev_to_cur: *prev_to_cur,
            opts: *opts,
            next: 0,
            best: None,
            iterations: 0,
            current: None,
        }
    }

    /// Runs the next LM start (at most `max_iterations` iterations); the result once the
    /// search is over — a start reached the target, or every one of `opts.starts` was tried —
    /// else `None` (call again). Called after the result, returns it again without a start.
    pub fn run_start(&mut self, gsfs: &Gsfs) -> Option<Reorientation> {
        self.run_iterations(gsfs, usize::MAX)
    }

    /// Runs at most `n` (≥ 1) more LM iterations, of the start in progress or of the next
    /// one; the result once the search is over, else `None`. A start's iterations are the
    /// same however they are split, so the result is [`reorient`]'s bit for bit.
    pub fn run_iterations(&mut self, gsfs: &Gsfs, n: usize) -> Option<Reorientation> {
        let p = Problem {
            gsfs,
            w: self.w,
            prev_to_cur: self.prev_to_cur,
            o: self.opts,
        };
        let count = self.opts.starts.clamp(1, START_COUNT);
        let done = |s: &Self| {
            let q = Rotation3::new(s.best.map_or(Vector3::zeros(), |b| b.0));
            gsfs.margin(&rotate_wrench(&q, &s.w)) <= -s.opts.safety
                && p.angle(&q) <= s.opts.max_angle
        };
        if self.current.is_some() || (self.next < count && !(self.next > 0 && done(self))) {
            let mut st = match self.current {
                Some(st) => st,
                None => {
                    let mut s = Vector3::zeros();
                    if self.next > 0 {
                        let axis = (self.next - 1) % 3;
                        s[axis] = [0.3, -0.3, 1.0, -1.0][((self.next - 1) / 3).min(3)];
                    }
                    p.lm_start(s)
                }
            };
            if !p.lm_iterate(&mut st, n.max(1)) {
                self.current = Some(st);
                return None;
            }
            self.current = None;
            self.iterations += st.it;
            if self.best.is_none_or(|(_, bc)| st.c < bc) {
                self.best = Some((st.rho, st.c));
            }
            self.next += 1;
            // The start at no rotation finds the nearest solution; the others are only needed
            // when it fails (a local minimum, or a symmetric load where the slope vanishes).
            if self.next < count && !done(self) {
                return None;
            }
        }
        let rho = self.best.map_or(Vector3::zeros(), |b| b.0);
        let q = Rotation3::new(rho);
        let margin_after = gsfs.margin(&rotate_wrench(&q, &self.w));
        let angle = p.angle(&q);
        Some(Reorientation {
            rotation: q,
            angle,
            margin_before: gsfs.margin(&self.w),
            margin_after,
            iterations: self.iterations,
            success: margin_after <= -self.opts.safety * (1.0 - 1e-9)
                && angle <= self.opts.max_angle,
        })
    }
}
