//! What a law did: per step (the MCAP log's QP record) and over a run.

/// What a constrained law did in one step, for the MCAP log.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct QpStep {
    /// `warm-up`, `unconstrained` (no solver call), `solved` (Clarabel), `active-set`
    /// (solved by the dual active-set method), `clipped` or `fallback`
    /// (the QP failed; the clipped unconstrained move was applied).
    pub status: &'static str,
    /// Interior-point iterations (0 unless solved).
    pub iterations: u32,
    /// Largest output-bound slack, in the bounded output's unit (m for travels).
    pub slack: f64,
}

impl QpStep {
    pub(crate) fn of(g: &gpc_core::control::ConstrainedGpc) -> Self {
        use gpc_core::control::ConstrainedStatus as S;
        let (status, iterations) = match g.status() {
            S::WarmUp => ("warm-up", 0),
            S::Unconstrained => ("unconstrained", 0),
            S::Solved { iterations } => ("solved", iterations),
            S::Clipped => ("clipped", 0),
            S::ActiveSet { .. } => ("active-set", 0),
            S::Fallback { .. } => ("fallback", 0),
        };
        Self {
            status,
            iterations,
            slack: g.output_slack().iter().fold(0.0f64, |a, &b| a.max(b)),
        }
    }
}

/// What a constrained law did over a run: how often it needed the QP, how often the QP
/// failed (the clipped unconstrained move was applied instead), and the output-bound slack.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LawStats {
    /// Steps the constrained law ran (after warm-up).
    pub steps: usize,
    /// Steps that needed the QP (the unconstrained move broke a bound).
    pub qp_solves: usize,
    /// Of those, steps solved by the dual active-set method (the others by Clarabel).
    #[serde(default)]
    pub active_set_solves: usize,
    /// Steps whose QP failed: the clipped unconstrained move was applied.
    pub qp_fallbacks: usize,
    /// Steps whose solution used output-bound slack (> 1e-9 in the output's unit).
    pub slack_steps: usize,
    /// Largest slack used, in the bounded output's unit (m for travels).
    pub max_slack: f64,
    /// bGPC (current form): steps whose Gauss–Newton converged within its iteration cap.
    #[serde(default)]
    pub gn_converged: usize,
    /// bGPC (current form): steps that fell back to the linear law (no convergence within
    /// the cap).
    #[serde(default)]
    pub gn_fell_back: usize,
}

impl LawStats {
    /// Counts a bGPC step (warm-up steps are not counted).
    pub(crate) fn record_bilinear(&mut self, s: gpc_core::control::BilinearStatus) {
        use gpc_core::control::BilinearStatus as B;
        match s {
            B::WarmUp => return,
            B::Converged { .. } => self.gn_converged += 1,
            B::FellBack => self.gn_fell_back += 1,
            B::Frozen => {}
        }
        self.steps += 1;
    }

    /// Counts a coefficient-form bGPC step: its QP is solved every step (a failure applies
    /// the clipped unconstrained coefficients).
    pub(crate) fn record_coefficient(&mut self, s: gpc_core::control::CoefficientStatus) {
        use gpc_core::control::CoefficientStatus as C;
        match s {
            C::WarmUp => return,
            C::Solved { .. } => self.active_set_solves += 1,
            C::Clipped => self.qp_fallbacks += 1,
        }
        self.qp_solves += 1;
        self.steps += 1;
    }

    pub(crate) fn record(&mut self, g: &gpc_core::control::ConstrainedGpc) {
        use gpc_core::control::ConstrainedStatus as S;
        match g.status() {
            S::WarmUp => return,
            S::Solved { .. } => self.qp_solves += 1,
            S::ActiveSet { .. } => {
                self.qp_solves += 1;
                self.active_set_solves += 1;
            }
            S::Fallback { .. } => {
                self.qp_solves += 1;
                self.qp_fallbacks += 1;
            }
            S::Unconstrained | S::Clipped => {}
        }
        self.steps += 1;
        let slack = g.output_slack().iter().fold(0.0f64, |a, &b| a.max(b));
        if slack > 1e-9 {
            self.slack_steps += 1;
        }
        self.max_slack = self.max_slack.max(slack);
    }
}
