//! Adaptive Dormand–Prince 5(4) Runge–Kutta integrator with dense output and event location.
//!
//! # Method
//!
//! Butcher tableau (J. R. Dormand and P. J. Prince, "A family of embedded Runge–Kutta
//! formulae", *J. Comput. Appl. Math.* 6(1), 19–26, 1980; as tabulated in Hairer, Nørsett &
//! Wanner, *Solving ODEs I*, 2nd ed. 1993, §II.5):
//!
//! ```text
//!   0   |
//!  1/5  | 1/5
//!  3/10 | 3/40        9/40
//!  4/5  | 44/45      -56/15       32/9
//!  8/9  | 19372/6561 -25360/2187  64448/6561  -212/729
//!   1   | 9017/3168  -355/33      46732/5247   49/176   -5103/18656
//!   1   | 35/384      0           500/1113     125/192  -2187/6784    11/84
//! ------+-----------------------------------------------------------------------------
//!  b    | 35/384      0           500/1113     125/192  -2187/6784    11/84      0
//!  b*   | 5179/57600  0           7571/16695   393/640  -92097/339200 187/2100   1/40
//! ```
//!
//! The fifth-order solution `b` is propagated (local extrapolation); `b − b*` gives the error
//! estimate `e`. The last row equals `b`, so stage 7 is `f(t + h, x_{n+1})`, the first stage of
//! the next step (FSAL): six evaluations per step.
//!
//! # Step-size control (HNW I §II.4)
//!
//! `err = sqrt( (1/n) Σ (e_i / sc_i)² )`, `sc_i = atol_i + rtol · max(|x_n,i|, |x_{n+1},i|)`.
//! The step is accepted when `err ≤ 1`. New step (the stabilised "PI" control of Hairer's
//! `DOPRI5` code; K. Gustafsson, *ACM TOMS* 17(4), 533–554, 1991): `h_new = h · clamp(safety ·
//! err^{-(1/5 − 0.75 β)} · err_old^{β}, fac_min, fac_max)` with `err_old` the error of the last
//! accepted step (β = 0 gives the classical I controller `h · safety · err^{-1/5}` of HNW I
//! §II.4); after a rejection `h_new = h · max(fac_min, safety · err^{-(1/5 −
//! 0.75 β)})` and the next accepted step may not grow. A non-finite stage value or error is a
//! rejection with `h ← fac_min · h`; if this drives `h` to underflow the status is
//! [`Status::NonFinite`].
//!
//! Starting step (HNW I §II.4, "Starting step size", with RMS norms): `d0 = ‖x0‖`, `d1 = ‖f0‖`,
//! `h0 = 0.01 d0/d1` (1e-6 if either is below 1e-5), one explicit Euler step,
//! `d2 = ‖f(t0 + h0, x0 + h0 f0) − f0‖ / h0`, `h1 = (0.01 / max(d1, d2))^{1/5}`,
//! `h = min(100 h0, h1, h_max)`.
//!
//! # Dense output (HNW I §II.6, Shampine's continuous extension of order 4)
//!
//! With `θ = (t − t_n)/h`: `x(t) ≈ r1 + θ (r2 + (1−θ) (r3 + θ (r4 + (1−θ) r5)))`,
//! `r1 = x_n`, `r2 = x_{n+1} − x_n`, `r3 = h k1 − r2`, `r4 = r2 − h k7 − r3`,
//! `r5 = h Σ d_i k_i` with `d1 = −12715105075/11282082432`, `d3 = 87487479700/32700410799`,
//! `d4 = −10690763975/1880347072`, `d5 = 701980252875/199316789632`,
//! `d6 = −1453857185/822651844`, `d7 = 69997945/29380423` (L. F. Shampine, "Some practical
//! Runge–Kutta formulas", *Math. Comp.* 46, 135–150, 1986, as used in Hairer's `DOPRI5` code).
//! The interpolant matches `x_n`, `x_{n+1}` and their derivatives `k1`, `k7`.

use serde::{Deserialize, Serialize};

use super::events::{Event, EventRecord, EventTracker};
use super::Trajectory;
use super::{all_finite, check_initial, IntegratorError, OdeSystem, Result, Stats, Status};

// Nodes.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
// Coupling coefficients.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// Fifth-order weights (= row 7; b2 = b7 = 0).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights e = b − b*.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense-output coefficients.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Order used in the step-size exponents (the lower order of the pair plus one).
const EXPONENT_ORDER: f64 = 5.0;

/// Absolute tolerance: one value for all components or one per component.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Tolerance {
    /// The same absolute tolerance for every component.
    Scalar(f64),
    /// One absolute tolerance per state component (length = system dimension).
    PerComponent(Vec<f64>),
}

impl Tolerance {
    fn get(&self, i: usize) -> f64 {
        match self {
            Tolerance::Scalar(a) => *a,
            Tolerance::PerComponent(v) => v[i],
        }
    }
}

/// Settings of [`Dopri45`]. Times and step sizes are in the unit of `t` of the system.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dopri45Settings {
    /// Relative tolerance (≥ 0). Default 1e-9.
    pub rtol: f64,
    /// Absolute tolerance (> 0), scalar or per component. Default 1e-9.
    pub atol: Tolerance,
    /// Initial step size (> 0); `None` (default): Hairer's automatic starting step.
    pub h_initial: Option<f64>,
    /// Largest step size (> 0); `None` (default): the length of the interval.
    pub h_max: Option<f64>,
    /// Smallest step size (≥ 0) below which the integration stops with
    /// [`Status::StepSizeUnderflow`]. Default 0 (only the resolution of `t` limits).
    pub h_min: f64,
    /// Maximum number of attempted (accepted + rejected) steps (> 0). Default 100 000.
    pub max_steps: usize,
    /// Safety factor of the step controller, in (0, 1). Default 0.9.
    pub safety: f64,
    /// Smallest step-size ratio `h_new/h`, in (0, 1). Default 0.2.
    pub fac_min: f64,
    /// Largest step-size ratio `h_new/h`, > 1. Default 10.
    pub fac_max: f64,
    /// PI-controller exponent β in [0, 0.2]; 0 gives the I controller. Default 0.04 (HNW).
    pub beta: f64,
    /// Record the dense output so [`Solution::eval`] works anywhere. Default true. Event
    /// location uses the dense output of the current step either way.
    pub dense_output: bool,
    /// Absolute time tolerance of event location (> 0). Default 1e-10.
    pub event_time_tol: f64,
}

impl Default for Dopri45Settings {
    fn default() -> Self {
        Self {
            rtol: 1e-9,
            atol: Tolerance::Scalar(1e-9),
            h_initial: None,
            h_max: None,
            h_min: 0.0,
            max_steps: 100_000,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 10.0,
            beta: 0.04,
            dense_output: true,
            event_time_tol: 1e-10,
        }
    }
}

impl Dopri45Settings {
    /// Settings with the given tolerances and defaults otherwise.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol: Tolerance::Scalar(atol),
            ..Self::default()
        }
    }

    /// Checks every setting; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value, reason| {
            Err(IntegratorError::InvalidSetting {
                name,
                value,
                reason,
            })
        };
        if !(self.rtol.is_finite() && self.rtol >= 0.0) {
            return bad("rtol", self.rtol, "expected a finite value >= 0");
        }
        match &self.atol {
            Tolerance::Scalar(a) => {
                if !(a.is_finite() && *a > 0.0) {
                    return bad("atol", *a, "expected a finite value > 0");
                }
            }
            Tolerance::PerComponent(v) => {
                if let Some(a) = v.iter().find(|a| !(a.is_finite() && **a > 0.0)) {
                    return bad("atol", *a, "expected finite values > 0");
                }
            }
        }
        if let Some(h) = self.h_initial {
            if !(h.is_finite() && h > 0.0) {
                return bad("h_initial", h, "expected a finite value > 0");
            }
        }
        if let Some(h) = self.h_max {
            if h.is_nan() || h <= 0.0 {
                return bad("h_max", h, "expected a value > 0");
            }
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0) {
            return bad("h_min", self.h_min, "expected a finite value >= 0");
        }
        if let Some(h) = self.h_max {
            if h < self.h_min {
                return bad("h_max", h, "expected h_max >= h_min");
            }
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "expected at least 1");
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return bad("safety", self.safety, "expected a value in (0, 1)");
        }
        if !(self.fac_min > 0.0 && self.fac_min < 1.0) {
            return bad("fac_min", self.fac_min, "expected a value in (0, 1)");
        }
        if !(self.fac_max > 1.0 && self.fac_max.is_finite()) {
            return bad("fac_max", self.fac_max, "expected a finite value > 1");
        }
        if !(0.0..=0.2).contains(&self.beta) {
            return bad("beta", self.beta, "expected a value in [0, 0.2]");
        }
        if !(self.event_time_tol.is_finite() && self.event_time_tol > 0.0) {
            return bad(
                "event_time_tol",
                self.event_time_tol,
                "expected a finite value > 0",
            );
        }
        Ok(())
    }
}

/// Piecewise continuous extension of the accepted steps.
#[derive(Debug, Clone, PartialEq)]
struct DenseOutput {
    dim: usize,
    /// Start time of each step.
    t_start: Vec<f64>,
    /// Signed length of each step.
    h: Vec<f64>,
    /// `r1..r5` of each step, `5 * dim` values per step.
    coef: Vec<f64>,
}

/// Evaluates the continuous extension with coefficients `r` (5 blocks of `out.len()`) at
/// `theta`.
fn eval_segment(r: &[f64], theta: f64, out: &mut [f64]) {
    let n = out.len();
    let th1 = 1.0 - theta;
    for (i, o) in out.iter_mut().enumerate() {
        let (r1, r2, r3, r4, r5) = (r[i], r[n + i], r[2 * n + i], r[3 * n + i], r[4 * n + i]);
        *o = r1 + theta * (r2 + th1 * (r3 + theta * (r4 + th1 * r5)));
    }
}

/// Result of an adaptive integration.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The initial point and the state after every accepted step; after a terminal event the
    /// last point is the event.
    pub trajectory: Trajectory,
    /// Events that occurred, in time order (the last one is the terminal event, if any).
    pub events: Vec<EventRecord>,
    /// How the integration ended.
    pub status: Status,
    /// Step and evaluation counters.
    pub stats: Stats,
    dense: Option<DenseOutput>,
}

impl Solution {
    /// Initial time.
    pub fn t_start(&self) -> f64 {
        self.trajectory.time(0)
    }

    /// Final time reached (`t1`, the terminal event, or where the integration stopped).
    pub fn t_final(&self) -> f64 {
        self.trajectory.time(self.trajectory.len() - 1)
    }

    /// Final state reached.
    pub fn x_final(&self) -> &[f64] {
        self.trajectory.state(self.trajectory.len() - 1)
    }

    /// Whether the dense output was recorded.
    pub fn has_dense_output(&self) -> bool {
        self.dense.is_some()
    }

    /// The state at `t` (between [`Solution::t_start`] and [`Solution::t_final`]) from the
    /// dense output.
    pub fn eval(&self, t: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.trajectory.dim()];
        self.eval_into(t, &mut out)?;
        Ok(out)
    }

    /// Writes the state at `t` into `out` (length = system dimension).
    ///
    /// # Panics
    /// If `out` has the wrong length (a programmer error).
    #[track_caller]
    pub fn eval_into(&self, t: f64, out: &mut [f64]) -> Result<()> {
        assert_eq!(out.len(), self.trajectory.dim(), "Solution::eval_into");
        let dense = self.dense.as_ref().ok_or(IntegratorError::NoDenseOutput)?;
        let (t0, tf) = (self.t_start(), self.t_final());
        let (lo, hi) = if tf >= t0 { (t0, tf) } else { (tf, t0) };
        if !(t >= lo && t <= hi) {
            return Err(IntegratorError::OutOfRange {
                t,
                t_start: t0,
                t_end: tf,
            });
        }
        if dense.t_start.is_empty() {
            out.copy_from_slice(self.trajectory.state(0));
            return Ok(());
        }
        let dir = if tf >= t0 { 1.0 } else { -1.0 };
        let k = dense
            .t_start
            .partition_point(|&ts| (ts - t) * dir <= 0.0)
            .saturating_sub(1);
        let theta = (t - dense.t_start[k]) / dense.h[k];
        let n = dense.dim;
        eval_segment(&dense.coef[5 * n * k..5 * n * (k + 1)], theta, out);
        Ok(())
    }

    /// The dense output sampled at `times` (each within the integrated interval).
    pub fn sample(&self, times: &[f64]) -> Result<Trajectory> {
        let n = self.trajectory.dim();
        let mut tr = Trajectory::with_capacity(n, times.len());
        let mut buf = vec![0.0; n];
        for &t in times {
            self.eval_into(t, &mut buf)?;
            tr.push(t, &buf);
        }
        Ok(tr)
    }
}

/// Stage vectors and buffers of one integration (allocated once, so a step allocates nothing
/// apart from the growth of the stored solution).
struct Work {
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    y: Vec<f64>,
    y_new: Vec<f64>,
    r: Vec<f64>,
}

impl Work {
    fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            y: vec![0.0; n],
            y_new: vec![0.0; n],
            r: vec![0.0; 5 * n],
        }
    }

    /// Stages 2..7 of a step of signed size `hs` from `(t, y)` with `k[0] = f(t, y)`; writes
    /// the fifth-order solution into `y_new` and `f(t + hs, y_new)` into `k[6]`.
    fn stages<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, hs: f64) {
        let n = self.y.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let (y, tmp) = (&self.y, &mut self.tmp);
        for i in 0..n {
            tmp[i] = y[i] + hs * A21 * k1[i];
        }
        sys.rhs(t + C2 * hs, tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + hs * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * hs, tmp, k3);
        for i in 0..n {
            tmp[i] = y[i] + hs * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * hs, tmp, k4);
        for i in 0..n {
            tmp[i] = y[i] + hs * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * hs, tmp, k5);
        for i in 0..n {
            tmp[i] =
                y[i] + hs * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + hs, tmp, k6);
        for i in 0..n {
            self.y_new[i] =
                y[i] + hs * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
        }
        sys.rhs(t + hs, &self.y_new, k7);
    }

    /// Scaled RMS norm of the error estimate of the last step (NaN if anything is non-finite).
    fn error_norm(&self, hs: f64, rtol: f64, atol: &Tolerance) -> f64 {
        let n = self.y.len();
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        let mut sum = 0.0;
        for i in 0..n {
            let e =
                hs * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = atol.get(i) + rtol * self.y[i].abs().max(self.y_new[i].abs());
            sum += (e / sc) * (e / sc);
        }
        let err = (sum / n.max(1) as f64).sqrt();
        if err.is_finite() && all_finite(&self.y_new) && all_finite(k7) {
            err
        } else {
            f64::NAN
        }
    }

    /// Dense-output coefficients of the last step into `r`.
    fn dense_coefficients(&mut self, hs: f64) {
        let n = self.y.len();
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        for i in 0..n {
            let r2 = self.y_new[i] - self.y[i];
            let r3 = hs * k1[i] - r2;
            let r4 = r2 - hs * k7[i] - r3;
            let r5 =
                hs * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
            self.r[i] = self.y[i];
            self.r[n + i] = r2;
            self.r[2 * n + i] = r3;
            self.r[3 * n + i] = r4;
            self.r[4 * n + i] = r5;
        }
    }
}

/// Scaled RMS norm `sqrt((1/n) Σ (v_i / sc_i)²)`.
fn rms(v: impl Iterator<Item = f64>, sc: &[f64]) -> f64 {
    let n = sc.len().max(1) as f64;
    (v.zip(sc).map(|(a, s)| (a / s) * (a / s)).sum::<f64>() / n).sqrt()
}

/// The adaptive Dormand–Prince 4(5) integrator: validated settings, reusable for any number of
/// integrations (each allocates its own workspace and solution).
#[derive(Debug, Clone, PartialEq)]
pub struct Dopri45 {
    settings: Dopri45Settings,
}

impl Dopri45 {
    /// An integrator with validated `settings`.
    pub fn new(settings: Dopri45Settings) -> Result<Self> {
        settings.validate()?;
        Ok(Self { settings })
    }

    /// The settings.
    pub fn settings(&self) -> &Dopri45Settings {
        &self.settings
    }

    /// Integrates `sys` from `(t0, x0)` to `t1` (`t1 < t0` integrates backward; `t1 == t0`
    /// returns the initial point).
    pub fn integrate<S: OdeSystem + ?Sized>(
        &self,
        sys: &S,
        t0: f64,
        x0: &[f64],
        t1: f64,
    ) -> Result<Solution> {
        self.integrate_with_events(sys, t0, x0, t1, &[])
    }

    /// Integrates `sys` from `(t0, x0)` to `t1`, locating the zero crossings of `events`
    /// (see [`super::events`]); a terminal event ends the integration there.
    ///
    /// Errors (before any step): `x0` or a per-component `atol` of the wrong dimension,
    /// non-finite `t0`, `t1` or `x0`. Failures during the integration are a [`Status`].
    pub fn integrate_with_events<S: OdeSystem + ?Sized>(
        &self,
        sys: &S,
        t0: f64,
        x0: &[f64],
        t1: f64,
        events: &[&dyn Event],
    ) -> Result<Solution> {
        let set = &self.settings;
        let n = sys.dim();
        self.check_arguments(n, t0, x0, t1)?;

        let mut traj = Trajectory::new(n);
        traj.push(t0, x0);
        let mut dense = set.dense_output.then(|| DenseOutput {
            dim: n,
            t_start: Vec::new(),
            h: Vec::new(),
            coef: Vec::new(),
        });
        let mut stats = Stats::default();
        let mut found_events = Vec::new();
        let finish = |traj, events, status, stats, dense| Solution {
            trajectory: traj,
            events,
            status,
            stats,
            dense,
        };
        if t1 == t0 {
            return Ok(finish(traj, found_events, Status::ReachedEnd, stats, dense));
        }

        let dir = if t1 > t0 { 1.0 } else { -1.0 };
        let span = (t1 - t0).abs();
        let h_max = set.h_max.map_or(span, |h| h.min(span));

        let mut w = Work::new(n);
        w.y.copy_from_slice(x0);
        sys.rhs(t0, &w.y, &mut w.k[0]);
        stats.rhs_evaluations += 1;
        if !all_finite(&w.k[0]) {
            let status = Status::NonFinite { t: t0 };
            return Ok(finish(traj, found_events, status, stats, dense));
        }
        let mut h = match set.h_initial {
            Some(h) => h.min(h_max),
            None => self.initial_step(sys, t0, dir, h_max, &mut w, &mut stats),
        }
        .max(set.h_min);

        let mut tracker = EventTracker::new(events, t0, x0);
        let expo = 1.0 / EXPONENT_ORDER - 0.75 * set.beta;
        let mut err_old = 1e-4_f64;
        let mut rejected_last = false;
        let mut nonfinite_last = false;
        let mut t = t0;
        let mut attempts = 0usize;
        let t_scale = t0.abs().max(t1.abs());

        let status = loop {
            if attempts >= set.max_steps {
                break Status::MaxSteps;
            }
            if h < set.h_min || h <= 10.0 * f64::EPSILON * t.abs().max(t_scale) {
                break if nonfinite_last {
                    Status::NonFinite { t }
                } else {
                    Status::StepSizeUnderflow { t, h }
                };
            }
            // Stretch the last step to t1 when within 1 % of it (avoids a tiny final step).
            let last = (t + 1.01 * dir * h - t1) * dir >= 0.0;
            if last {
                h = (t1 - t).abs();
            }
            let hs = dir * h;
            attempts += 1;
            w.stages(sys, t, hs);
            stats.rhs_evaluations += 6;
            let err = w.error_norm(hs, set.rtol, &set.atol);

            if err.is_nan() {
                stats.rejected_steps += 1;
                nonfinite_last = true;
                rejected_last = true;
                h *= set.fac_min;
                continue;
            }
            nonfinite_last = false;
            let fac11 = err.powf(expo);
            if err > 1.0 {
                stats.rejected_steps += 1;
                rejected_last = true;
                h /= (1.0 / set.fac_min).min(fac11 / set.safety);
                continue;
            }

            // Accepted.
            stats.accepted_steps += 1;
            let fac = (fac11 / err_old.powf(set.beta) / set.safety)
                .clamp(1.0 / set.fac_max, 1.0 / set.fac_min);
            let mut h_new = h / fac;
            err_old = err.max(1e-4);
            let t_new = if last { t1 } else { t + hs };
            w.dense_coefficients(hs);

            let step_events = if events.is_empty() {
                Vec::new()
            } else {
                let r = &w.r;
                let mut interp = |tq: f64, out: &mut [f64]| eval_segment(r, (tq - t) / hs, out);
                tracker.check_step(events, t, t_new, &w.y_new, &mut interp, set.event_time_tol)
            };
            if let Some(d) = dense.as_mut() {
                d.t_start.push(t);
                d.h.push(hs);
                d.coef.extend_from_slice(&w.r);
            }
            let terminal = step_events.last().filter(|e| e.terminal).cloned();
            found_events.extend(step_events);
            if let Some(ev) = terminal {
                traj.push(ev.t, &ev.x);
                break Status::TerminalEvent { index: ev.index };
            }

            std::mem::swap(&mut w.y, &mut w.y_new);
            w.k.swap(0, 6);
            t = t_new;
            traj.push(t, &w.y);
            if last {
                break Status::ReachedEnd;
            }
            h_new = h_new.min(h_max);
            if rejected_last {
                h_new = h_new.min(h);
            }
            rejected_last = false;
            h = h_new;
        };
        Ok(finish(traj, found_events, status, stats, dense))
    }

    /// The argument errors of [`Dopri45::integrate_with_events`] for a system of dimension `n`:
    /// those of [`check_initial`], then a per-component `atol` without `n` components.
    fn check_arguments(&self, n: usize, t0: f64, x0: &[f64], t1: f64) -> Result<()> {
        check_initial(n, t0, x0, t1)?;
        if let Tolerance::PerComponent(v) = &self.settings.atol {
            if v.len() != n {
                return Err(IntegratorError::DimensionMismatch {
                    what: "per-component atol",
                    expected: n,
                    got: v.len(),
                });
            }
        }
        Ok(())
    }

    /// Hairer's starting step size (HNW I §II.4), positive; uses `w.y = x0`, `w.k[0] = f0`.
    fn initial_step<S: OdeSystem + ?Sized>(
        &self,
        sys: &S,
        t0: f64,
        dir: f64,
        h_max: f64,
        w: &mut Work,
        stats: &mut Stats,
    ) -> f64 {
        let set = &self.settings;
        let n = w.y.len();
        let sc: Vec<f64> = (0..n)
            .map(|i| set.atol.get(i) + set.rtol * w.y[i].abs())
            .collect();
        let d0 = rms(w.y.iter().copied(), &sc);
        let d1 = rms(w.k[0].iter().copied(), &sc);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        }
        .min(h_max);
        for i in 0..n {
            w.tmp[i] = w.y[i] + dir * h0 * w.k[0][i];
        }
        let [k1, k2, ..] = &mut w.k;
        sys.rhs(t0 + dir * h0, &w.tmp, k2);
        stats.rhs_evaluations += 1;
        let d2 = rms((0..n).map(|i| k2[i] - k1[i]), &sc) / h0;
        if !d2.is_finite() {
            return h0;
        }
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dm).powf(1.0 / EXPONENT_ORDER)
        };
        (100.0 * h0).min(h1).min(h_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrators::FnSystem;

    const A: [[f64; 6]; 7] = [
        [0.0; 6],
        [A21, 0.0, 0.0, 0.0, 0.0, 0.0],
        [A31, A32, 0.0, 0.0, 0.0, 0.0],
        [A41, A42, A43, 0.0, 0.0, 0.0],
        [A51, A52, A53, A54, 0.0, 0.0],
        [A61, A62, A63, A64, A65, 0.0],
        [B1, 0.0, B3, B4, B5, B6],
    ];
    const C: [f64; 7] = [0.0, C2, C3, C4, C5, 1.0, 1.0];
    const B: [f64; 7] = [B1, 0.0, B3, B4, B5, B6, 0.0];

    /// Row sums equal the nodes; the fifth-order weights satisfy the quadrature conditions
    /// Σ b c^{q-1} = 1/q (q = 1..5) and two tree conditions; the embedded weights b − e
    /// satisfy Σ = 1 and Σ b c^{q−1} = 1/q up to q = 4.
    #[test]
    fn tableau_order_conditions() {
        for i in 0..7 {
            let s: f64 = A[i].iter().sum();
            assert!((s - C[i]).abs() < 1e-14, "row {i}");
        }
        for q in 1..=5 {
            let s: f64 = (0..7).map(|i| B[i] * C[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-14, "b order {q}");
        }
        let e = [E1, 0.0, E3, E4, E5, E6, E7];
        let bs: Vec<f64> = (0..7).map(|i| B[i] - e[i]).collect();
        for q in 1..=4 {
            let s: f64 = (0..7).map(|i| bs[i] * C[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-14, "b* order {q}");
        }
        // Σ_i b_i Σ_j a_ij c_j = 1/6 and Σ_i b_i c_i Σ_j a_ij c_j = 1/8.
        let ac: Vec<f64> = (0..7)
            .map(|i| (0..6).map(|j| A[i][j] * C[j]).sum())
            .collect();
        let s6: f64 = (0..7).map(|i| B[i] * ac[i]).sum();
        let s8: f64 = (0..7).map(|i| B[i] * C[i] * ac[i]).sum();
        assert!((s6 - 1.0 / 6.0).abs() < 1e-14);
        assert!((s8 - 1.0 / 8.0).abs() < 1e-14);
        // Dense output reproduces a constant derivative: Σ d = 0.
        assert!((D1 + D3 + D4 + D5 + D6 + D7).abs() < 1e-12);
    }

    fn decay() -> FnSystem<impl Fn(f64, &[f64], &mut [f64])> {
        FnSystem::new(1, |_t: f64, x: &[f64], d: &mut [f64]| d[0] = -x[0])
    }

    /// Local error of the continuous extension at θ = 1/2 on x' = x cos t (exact
    /// x = exp(sin t)): one step of size h from the exact state; order 4 means an error O(h⁵),
    /// ratio ≈ 32 per halving.
    #[test]
    fn dense_output_local_order() {
        let sys = FnSystem::new(1, |t: f64, x: &[f64], d: &mut [f64]| d[0] = x[0] * t.cos());
        let exact = |t: f64| t.sin().exp();
        let mut errs = Vec::new();
        for k in 0..4 {
            let h = 0.4 / 2f64.powi(k);
            let set = Dopri45Settings {
                rtol: 1.0,
                atol: Tolerance::Scalar(1.0),
                h_initial: Some(h),
                ..Dopri45Settings::default()
            };
            let sol = Dopri45::new(set)
                .unwrap()
                .integrate(&sys, 0.3, &[exact(0.3)], 0.3 + h)
                .unwrap();
            assert_eq!(sol.stats.accepted_steps, 1);
            let tm = 0.3 + 0.5 * h;
            errs.push((sol.eval(tm).unwrap()[0] - exact(tm)).abs());
        }
        for k in 0..3 {
            let ratio = errs[k] / errs[k + 1];
            assert!((24.0..40.0).contains(&ratio), "ratio {ratio} ({errs:?})");
        }
    }

    #[test]
    fn counts_evaluations_and_hits_end_exactly() {
        let sol = Dopri45::new(Dopri45Settings::default())
            .unwrap()
            .integrate(&decay(), 0.0, &[1.0], 3.0)
            .unwrap();
        assert_eq!(sol.status, Status::ReachedEnd);
        assert_eq!(sol.t_final(), 3.0);
        let s = sol.stats;
        // f(t0), the starting-step Euler probe, six per attempted step (FSAL).
        assert_eq!(
            s.rhs_evaluations,
            2 + 6 * (s.accepted_steps + s.rejected_steps)
        );
        assert_eq!(sol.trajectory.len(), s.accepted_steps + 1);
        assert!((sol.x_final()[0] - (-3f64).exp()).abs() < 1e-9);
    }

    #[test]
    fn backward_integration() {
        let sol = Dopri45::new(Dopri45Settings::with_tolerances(1e-11, 1e-12))
            .unwrap()
            .integrate(&decay(), 2.0, &[1.0], -1.0)
            .unwrap();
        assert_eq!(sol.status, Status::ReachedEnd);
        assert_eq!(sol.t_final(), -1.0);
        assert!((sol.x_final()[0] / 3f64.exp() - 1.0).abs() < 1e-9);
        let mid = sol.eval(0.5).unwrap()[0];
        assert!((mid / 1.5f64.exp() - 1.0).abs() < 1e-9, "{mid}");
        assert!(sol.eval(2.5).is_err() && sol.eval(-1.5).is_err());
    }

    #[test]
    fn settings_validation_and_input_errors() {
        let bad = [
            Dopri45Settings {
                rtol: -1.0,
                ..Default::default()
            },
            Dopri45Settings {
                atol: Tolerance::Scalar(0.0),
                ..Default::default()
            },
            Dopri45Settings {
                h_initial: Some(f64::NAN),
                ..Default::default()
            },
            Dopri45Settings {
                max_steps: 0,
                ..Default::default()
            },
            Dopri45Settings {
                beta: 0.5,
                ..Default::default()
            },
        ];
        for s in bad {
            assert!(matches!(
                Dopri45::new(s),
                Err(IntegratorError::InvalidSetting { .. })
            ));
        }
        let set = Dopri45Settings {
            atol: Tolerance::PerComponent(vec![1e-9, 1e-9]),
            ..Default::default()
        };
        let integ = Dopri45::new(set).unwrap();
        assert!(matches!(
            integ.integrate(&decay(), 0.0, &[1.0], 1.0),
            Err(IntegratorError::DimensionMismatch { .. })
        ));
        let integ = Dopri45::new(Dopri45Settings::default()).unwrap();
        assert!(integ.integrate(&decay(), 0.0, &[f64::NAN], 1.0).is_err());
        assert!(integ
            .integrate(&decay(), 0.0, &[1.0], f64::INFINITY)
            .is_err());
        let sol = integ.integrate(&decay(), 1.0, &[2.0], 1.0).unwrap();
        assert_eq!(sol.status, Status::ReachedEnd);
        assert_eq!(sol.eval(1.0).unwrap(), vec![2.0]);
    }

    #[test]
    fn settings_from_toml_with_defaults() {
        let s: Dopri45Settings = toml::from_str("rtol = 1e-10\natol = [1e-3, 1e-6]").unwrap();
        assert_eq!(s.rtol, 1e-10);
        assert_eq!(s.atol, Tolerance::PerComponent(vec![1e-3, 1e-6]));
        assert_eq!(s.max_steps, Dopri45Settings::default().max_steps);
        assert!(toml::from_str::<Dopri45Settings>("rtoll = 1").is_err());
    }

    #[test]
    fn h_min_underflow_status() {
        // x' = 1/(1 - t) blows up at t = 1: the step size collapses before t1 = 2.
        let sys = FnSystem::new(1, |t: f64, _x: &[f64], d: &mut [f64]| {
            d[0] = 1.0 / (1.0 - t)
        });
        let set = Dopri45Settings {
            h_min: 1e-6,
            ..Default::default()
        };
        let sol = Dopri45::new(set)
            .unwrap()
            .integrate(&sys, 0.0, &[0.0], 2.0)
            .unwrap();
        assert!(
            matches!(sol.status, Status::StepSizeUnderflow { t, .. } if t < 1.0 && t > 0.99),
            "{:?}",
            sol.status
        );
    }
}
