//! First guesses: per phase a duration and samples of state and control on the normalised
//! phase time τ ∈ [0, 1], linearly interpolated onto the collocation points.

/// Guess for one phase.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseGuess {
    /// Duration (physical).
    pub duration: f64,
    /// Sample times τ ∈ [0, 1], non-decreasing.
    pub tau: Vec<f64>,
    /// States at the samples.
    pub states: Vec<Vec<f64>>,
    /// Controls at the samples.
    pub controls: Vec<Vec<f64>>,
}

impl PhaseGuess {
    /// A straight line from (x0, u0) to (x1, u1).
    pub fn linear(duration: f64, x0: &[f64], x1: &[f64], u0: &[f64], u1: &[f64]) -> Self {
        Self {
            duration,
            tau: vec![0.0, 1.0],
            states: vec![x0.to_vec(), x1.to_vec()],
            controls: vec![u0.to_vec(), u1.to_vec()],
        }
    }

    /// Checks dimensions and finiteness.
    pub fn validate(&self, nx: usize, nu: usize) -> Result<(), String> {
        if self.tau.is_empty()
            || self.tau.len() != self.states.len()
            || self.tau.len() != self.controls.len()
        {
            return Err("tau, states and controls must be non-empty and of equal length".into());
        }
        if !self.duration.is_finite() {
            return Err("duration is not finite".into());
        }
        if self.tau.windows(2).any(|w| w[1] < w[0]) || self.tau.iter().any(|t| !t.is_finite()) {
            return Err("tau must be finite and non-decreasing".into());
        }
        for (x, u) in self.states.iter().zip(&self.controls) {
            if x.len() != nx || u.len() != nu {
                return Err(format!(
                    "sample sizes ({}, {}) instead of ({nx}, {nu})",
                    x.len(),
                    u.len()
                ));
            }
            if x.iter().chain(u).any(|v| !v.is_finite()) {
                return Err("non-finite sample".into());
            }
        }
        Ok(())
    }

    /// State and control at τ (linear interpolation, constant outside the samples).
    pub fn interpolate(&self, tau: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.tau.len();
        if n == 1 || tau <= self.tau[0] {
            return (self.states[0].clone(), self.controls[0].clone());
        }
        if tau >= self.tau[n - 1] {
            return (self.states[n - 1].clone(), self.controls[n - 1].clone());
        }
        let k = self.tau.partition_point(|&t| t <= tau).clamp(1, n - 1) - 1;
        let w = if self.tau[k + 1] > self.tau[k] {
            (tau - self.tau[k]) / (self.tau[k + 1] - self.tau[k])
        } else {
            0.0
        };
        let lerp = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(p, q)| p + w * (q - p))
                .collect::<Vec<f64>>()
        };
        (
            lerp(&self.states[k], &self.states[k + 1]),
            lerp(&self.controls[k], &self.controls[k + 1]),
        )
    }
}

/// Guess for a whole problem.
#[derive(Debug, Clone, PartialEq)]
pub struct OcpGuess {
    /// One guess per phase.
    pub phases: Vec<PhaseGuess>,
    /// Static parameter values.
    pub parameters: Vec<f64>,
    /// The NLP multipliers of the solution this guess comes from, for a primal-dual warm
    /// start of a problem with the same transcription layout (used by the interior-point
    /// method with [`crate::nlp::SqpSettings::warm_start`], ignored when the layout differs).
    pub multipliers: Option<crate::nlp::WarmMultipliers>,
}
