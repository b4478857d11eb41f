//! The runtime GPC controller: ring buffers of the past and one gain product per step.

use super::design::GpcGains;
use super::export::GainExport;
use super::settings::WarmUp;
use crate::error::ControlError;
use faer::Mat;

/// Checks a signal's length and finiteness without allocating.
pub(crate) fn check_signal(
    signal: &'static str,
    x: &[f64],
    expected: usize,
) -> Result<(), ControlError> {
    if x.len() != expected {
        return Err(ControlError::DimensionMismatch {
            signal,
            expected,
            found: x.len(),
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ControlError::NonFinite {
            signal,
            index,
            value,
        });
    }
    Ok(())
}

/// Past samples kept oldest first in one contiguous regressor
/// `z = [y_p; u_p; d_p; d_f]`, so that the command is one dense product `u(t) = W z`.
#[derive(Debug, Clone)]
pub(crate) struct History {
    pub p: usize,
    pub m: usize,
    pub rc: usize,
    pub rd: usize,
    pub hd: usize,
    pub z: Vec<f64>,
    pub seen: usize,
}

impl History {
    pub fn new(p: usize, m: usize, rc: usize, rd: usize, hd: usize) -> Self {
        Self {
            p,
            m,
            rc,
            rd,
            hd,
            z: vec![0.0; p * (m + rc + rd) + hd * rd],
            seen: 0,
        }
    }

    pub fn y_p(&self) -> &[f64] {
        &self.z[..self.p * self.m]
    }

    pub fn u_p(&self) -> &[f64] {
        let s = self.p * self.m;
        &self.z[s..s + self.p * self.rc]
    }

    fn shift_in(seg: &mut [f64], width: usize, new: &[f64]) {
        if width == 0 {
            return;
        }
        seg.copy_within(width.., 0);
        let n = seg.len();
        seg[n - width..].copy_from_slice(new);
    }

    /// Shifts in `y(t−1)`, `u(t−1)`, `d(t−1)` and writes the preview `d(t … t+h_d−1)`.
    pub fn push(&mut self, y: &[f64], u: &[f64], d: &[f64], preview: &[f64]) {
        let (p, m, rc, rd) = (self.p, self.m, self.rc, self.rd);
        let (ys, rest) = self.z.split_at_mut(p * m);
        let (us, rest) = rest.split_at_mut(p * rc);
        let (ds, df) = rest.split_at_mut(p * rd);
        Self::shift_in(ys, m, y);
        Self::shift_in(us, rc, u);
        Self::shift_in(ds, rd, d);
        df.copy_from_slice(preview);
        self.seen = self.seen.saturating_add(1);
    }

    pub fn reset(&mut self) {
        self.z.iter_mut().for_each(|v| *v = 0.0);
        self.seen = 0;
    }
}

/// What a controller step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepStatus {
    /// The control law produced the command.
    Active,
    /// Warm-up: fewer than `p` samples of history, zero command.
    WarmUp,
}

/// A GPC controller running the receding-horizon law of [`GpcGains`].
///
/// Timing (`docs/design.md` §3.1): at step `t` it takes `y(t−1)`, `d(t−1)` and, for preview,
/// `d(t … t+h_d−1)`, and returns `u(t)` to be held over `[t, t+1)`. `u(t−1)` is its own
/// previous command unless [`GpcController::set_applied`] says what was really applied
/// (after actuator saturation, say). `step` allocates nothing and never panics.
///
/// ```
/// use faer::mat;
/// use gpc_core::{ArxCoefficients, ArxModel};
/// use gpc_core::control::{GpcController, GpcGains, GpcSettings, Variant, WarmUp, Weight};
/// let model = ArxModel::from_coefficients(ArxCoefficients {
///     alpha: vec![mat![[1.5]], mat![[-0.7]]],
///     beta: vec![mat![[0.5]], mat![[1.0]], mat![[0.25]]],
///     gamma: vec![], eta: vec![], coupling: vec![], offset: vec![0.0],
/// })?;
/// let s = GpcSettings::default().variant(Variant::Implicit).horizons(3, 3, 0)
///     .q1(Weight::Scalar(1.0)).r1_scalar(0.1).warm_up(WarmUp::ZeroHistory);
/// let mut c = GpcController::new(GpcGains::new(&model, &s)?);
/// c.step(&[0.2], &[], &[])?;            // y(t−2) = 0.2, u(t−2) = 0 (command 0 is overridden:)
/// c.set_applied(&[1.0])?;               // u(t−1) = 1
/// let u = c.step(&[1.0], &[], &[])?[0]; // y(t−1) = 1
/// assert!((u + 2.287401).abs() < 1e-6); // docs/design.md §15.2
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct GpcController {
    export: GainExport,
    warm_up: WarmUp,
    /// `[α_c β_c γ_c δ_c]` row-major, `r_c × len(z)`.
    w: Vec<f64>,
    hist: History,
    u_last: Vec<f64>,
    u: Vec<f64>,
    status: StepStatus,
}

impl GpcController {
    /// A controller at rest with empty history.
    #[must_use]
    pub fn new(gains: GpcGains) -> Self {
        let export = GainExport::new(&gains);
        let mats = [
            &gains.alpha_c,
            &gains.beta_c,
            &gains.gamma_c,
            &gains.delta_c,
        ];
        Self::from_parts(&export, mats)
    }

    /// Rebuilds a controller from exported gains: it gives the same commands, bit for bit.
    ///
    /// # Errors
    /// A malformed export ([`ControlError::InvalidExport`]).
    pub fn from_export(export: &GainExport) -> Result<Self, ControlError> {
        let [a, b, g, d] = export.matrices()?;
        Ok(Self::from_parts(export, [&a, &b, &g, &d]))
    }

    fn from_parts(e: &GainExport, mats: [&Mat<f64>; 4]) -> Self {
        let (p, m, rc, rd, hd) = (
            e.order,
            e.n_outputs,
            e.n_controls,
            e.n_disturbances,
            e.preview,
        );
        let hist = History::new(p, m, rc, rd, hd);
        let len = hist.z.len();
        let mut w = vec![0.0; rc * len];
        for i in 0..rc {
            let row = &mut w[i * len..(i + 1) * len];
            let mut at = 0;
            for g in mats {
                for j in 0..g.ncols() {
                    row[at + j] = g[(i, j)];
                }
                at += g.ncols();
            }
        }
        Self {
            w,
            hist,
            u_last: vec![0.0; rc],
            u: vec![0.0; rc],
            status: StepStatus::WarmUp,
            warm_up: e.warm_up(),
            export: e.clone(),
        }
    }

    /// The same controller running new gains (of the same dimensions): the measured
    /// history and the last command are kept, so the next command is what the new law asks
    /// for on the same past (a bumpless switch, as an adaptive controller needs).
    ///
    /// # Errors
    /// Gains of other dimensions (order, channels or preview) than the running ones.
    pub fn with_gains(&self, gains: GpcGains) -> Result<Self, ControlError> {
        let mut next = Self::new(gains);
        let (a, b) = (&self.hist, &next.hist);
        if (a.p, a.m, a.rc, a.rd, a.hd) != (b.p, b.m, b.rc, b.rd, b.hd) {
            return Err(ControlError::DimensionMismatch {
                signal: "replacement gains (history length)",
                expected: a.z.len(),
                found: b.z.len(),
            });
        }
        next.hist = self.hist.clone();
        next.u_last.copy_from_slice(&self.u_last);
        next.status = self.status;
        Ok(next)
    }

    /// The exported form of the law this controller runs.
    #[must_use]
    pub fn export(&self) -> &GainExport {
        &self.export
    }

    /// Entries `step` expects in `d_preview` (`h_d · r_d`; 0 unless preview).
    #[must_use]
    pub fn preview_len(&self) -> usize {
        self.hist.hd * self.hist.rd
    }

    /// One control step: returns `u(t)`.
    ///
    /// # Errors
    /// A signal of the wrong length ([`ControlError::DimensionMismatch`]) or holding NaN/inf
    /// ([`ControlError::NonFinite`]); the controller state is left unchanged then.
    pub fn step(
        &mut self,
        y_prev: &[f64],
        d_prev: &[f64],
        d_preview: &[f64],
    ) -> Result<&[f64], ControlError> {
        let h = &self.hist;
        check_signal("y_prev", y_prev, h.m)?;
        check_signal("d_prev", d_prev, h.rd)?;
        check_signal("d_preview", d_preview, h.hd * h.rd)?;
        self.hist.push(y_prev, &self.u_last, d_prev, d_preview);
        let active = self.hist.seen >= self.hist.p || self.warm_up == WarmUp::ZeroHistory;
        let len = self.hist.z.len();
        for (i, u) in self.u.iter_mut().enumerate() {
            *u = if active {
                self.w[i * len..(i + 1) * len]
                    .iter()
                    .zip(&self.hist.z)
                    .map(|(a, b)| a * b)
                    .sum()
            } else {
                0.0
            };
        }
        self.status = if active {
            StepStatus::Active
        } else {
            StepStatus::WarmUp
        };
        self.u_last.copy_from_slice(&self.u);
        Ok(&self.u)
    }

    /// Status of the last step.
    #[must_use]
    pub fn status(&self) -> StepStatus {
        self.status
    }

    /// Records the command actually applied over the last period (it becomes `u(t−1)` of
    /// the next step).
    ///
    /// # Errors
    /// Wrong length or a non-finite entry.
    pub fn set_applied(&mut self, u: &[f64]) -> Result<(), ControlError> {
        check_signal("applied command", u, self.u_last.len())?;
        self.u_last.copy_from_slice(u);
        Ok(())
    }

    /// Forgets all history: the next step starts the warm-up again.
    pub fn reset(&mut self) {
        self.hist.reset();
        self.u_last.iter_mut().for_each(|v| *v = 0.0);
        self.u.iter_mut().for_each(|v| *v = 0.0);
        self.status = StepStatus::WarmUp;
    }
}
