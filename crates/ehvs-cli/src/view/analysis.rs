//! A PID design on a plant, as `ehvs design pid` and `ehvs analyze` show
//! it: the gains, both H∞ constraints with their peaks, the closed-loop
//! poles and the margins, as aligned text or as JSON.
//!
//! The JSON object opens with `{"kp","ki","kd","ws_s_hinf","wt_t_hinf",
//! "max_pole_re","feasible","seed"}` in that order ([`Head`], written with
//! [`crate::output::Out::json_headed`]); the rest of the fields follow,
//! sorted. Numbers that are infinite (a peak at ω → ∞, an infinite margin)
//! are `null`.

use ehvs::core::pid::PidGains;
use ehvs::design::analysis::LoopAnalysis;
use ehvs::design::check::NormAt;
use ehvs::design::robust::{ACTIVE_BAND, RobustCertificate};
use ehvs::design::sampled::SampledCheck;
use ehvs::design::weights::{WeightBounds, Weights};
use ehvs::lti::Tf;
use serde::Serialize;

use crate::format::{PoleJson, TfJson, im_sign, opt_num, sig};
use crate::output::{Out, outln};

/// The fields the JSON object opens with.
#[derive(Debug, Serialize)]
pub struct Head {
    kp: f64,
    ki: f64,
    kd: f64,
    ws_s_hinf: Option<f64>,
    wt_t_hinf: Option<f64>,
    max_pole_re: f64,
    feasible: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    seed: Option<u64>,
}

impl Head {
    /// The same head with another verdict (a robust or sampled design is
    /// feasible only if every constrained loop is).
    #[must_use]
    pub fn with_feasible(mut self, feasible: bool) -> Self {
        self.feasible = feasible;
        self
    }

    /// The head of `an` for `gains` (`seed`: the tuning's, if any).
    pub fn new(an: &LoopAnalysis, gains: &PidGains, seed: Option<u64>) -> Self {
        let c = &an.check;
        Self {
            kp: gains.kp,
            ki: gains.ki,
            kd: gains.kd,
            ws_s_hinf: c.ws_s.map(|n| n.value),
            wt_t_hinf: c.wt_t.map(|n| n.value),
            max_pole_re: c.max_pole_re,
            feasible: c.feasible,
            seed,
        }
    }
}

/// The rest of the analysis.
#[derive(Debug, Serialize)]
pub struct AnalysisJson {
    stable: bool,
    limit: f64,
    ws_s_upper_bound: Option<f64>,
    wt_t_upper_bound: Option<f64>,
    ws_s_peak_rad_s: Option<f64>,
    wt_t_peak_rad_s: Option<f64>,
    poles: Vec<PoleJson>,
    s_hinf: Option<f64>,
    t_hinf: Option<f64>,
    gain_margin_db: Option<f64>,
    phase_margin_deg: Option<f64>,
    w_gc_rad_s: Option<f64>,
    w_pc_rad_s: Option<f64>,
}

impl From<&LoopAnalysis> for AnalysisJson {
    fn from(an: &LoopAnalysis) -> Self {
        let c = &an.check;
        let value = |n: Option<NormAt>| n.map(|n| n.value);
        let m = an.margins;
        Self {
            stable: c.stable,
            limit: c.limit,
            ws_s_upper_bound: c.ws_s.map(|n| n.upper_bound),
            wt_t_upper_bound: c.wt_t.map(|n| n.upper_bound),
            ws_s_peak_rad_s: c.ws_s.map(|n| n.peak_rad_s),
            wt_t_peak_rad_s: c.wt_t.map(|n| n.peak_rad_s),
            poles: c.poles.iter().map(PoleJson::from).collect(),
            s_hinf: value(an.s_peak),
            t_hinf: value(an.t_peak),
            gain_margin_db: m.and_then(|m| m.gain_margin).map(|g| 20.0 * g.log10()),
            phase_margin_deg: m.and_then(|m| m.phase_margin_deg),
            w_gc_rad_s: m.and_then(|m| m.w_gc_rad_s),
            w_pc_rad_s: m.and_then(|m| m.w_pc_rad_s),
        }
    }
}

/// The plant and the weights of a design.
#[derive(Debug, Serialize)]
pub struct SetupJson<'a> {
    plant: TfJson<'a>,
    weights: WeightsJson<'a>,
}

/// The weights: cutoff, bounds and both transfer functions.
#[derive(Debug, Serialize)]
struct WeightsJson<'a> {
    cutoff_hz: f64,
    cutoff_rad_s: f64,
    #[serde(flatten)]
    bounds: WeightBounds,
    ws: TfJson<'a>,
    wt: TfJson<'a>,
}

impl<'a> SetupJson<'a> {
    /// The plant `plant` and the weights `w`.
    pub fn new(plant: &'a Tf, w: &'a Weights) -> Self {
        Self {
            plant: plant.into(),
            weights: WeightsJson {
                cutoff_hz: w.cutoff_hz(),
                cutoff_rad_s: w.cutoff_rad_s(),
                bounds: w.bounds(),
                ws: w.ws().into(),
                wt: w.wt().into(),
            },
        }
    }
}

/// The figures of a design as aligned text.
pub fn print_analysis(out: &mut Out, an: &LoopAnalysis, gains: &PidGains) {
    let c = &an.check;
    outln!(out, "  {:<6} {:>22}", "gain", "value");
    outln!(out, "  {:<6} {:>22}", "kp", sig(gains.kp, 12));
    outln!(out, "  {:<6} {:>22}", "ki", sig(gains.ki, 12));
    outln!(out, "  {:<6} {:>22}", "kd", sig(gains.kd, 12));
    outln!(out);
    let lim = c.limit;
    let row = |out: &mut Out, name: &str, n: Option<NormAt>| match n {
        Some(n) => {
            let ok = if n.upper_bound <= lim {
                "ok"
            } else {
                "VIOLATED"
            };
            let at = if n.peak_rad_s.is_finite() {
                format!("{:.6}", n.peak_rad_s)
            } else {
                "inf".to_owned()
            };
            outln!(
                out,
                "  {name:<14} {:>18.15} {:>14} {:>12}  {ok}",
                n.value,
                at,
                format!("<= {lim}")
            );
        }
        None => outln!(
            out,
            "  {name:<14} {:>18} {:>14} {:>12}  VIOLATED (unstable loop)",
            "inf",
            "-",
            format!("<= {lim}")
        ),
    };
    outln!(
        out,
        "  {:<14} {:>18} {:>14} {:>12}",
        "constraint",
        "H-inf norm",
        "peak (rad/s)",
        "limit"
    );
    row(out, "||W_S S||inf", c.ws_s);
    row(out, "||W_T T||inf", c.wt_t);
    outln!(out);
    outln!(
        out,
        "  objective (23): max Re(pole) = {:.12} rad/s",
        c.max_pole_re
    );
    outln!(out, "  closed-loop poles (rad/s):");
    for p in &c.poles {
        if p.im == 0.0 {
            outln!(out, "    {:>20.12}", p.re);
        } else {
            outln!(
                out,
                "    {:>20.12} {} {:.12}j",
                p.re,
                im_sign(p.im),
                p.im.abs()
            );
        }
    }
    outln!(out);
    if let Some(m) = an.margins {
        let gm = m
            .gain_margin
            .map_or("inf (no phase crossover)".to_owned(), |g| {
                format!(
                    "{:.3} dB at {} rad/s",
                    20.0 * g.log10(),
                    opt_num(m.w_pc_rad_s.map(|w| (w * 1e4).round() / 1e4))
                )
            });
        let pm = m
            .phase_margin_deg
            .map_or("inf (no gain crossover)".to_owned(), |p| {
                format!(
                    "{p:.3} deg at {} rad/s",
                    opt_num(m.w_gc_rad_s.map(|w| (w * 1e4).round() / 1e4))
                )
            });
        outln!(out, "  margins of L = P K: gain {gm}, phase {pm}");
    }
    if let (Some(s), Some(t)) = (an.s_peak, an.t_peak) {
        outln!(
            out,
            "  ||S||inf = {:.6} ({:.3} dB), ||T||inf = {:.6} ({:.3} dB)",
            s.value,
            20.0 * s.value.log10(),
            t.value,
            20.0 * t.value.log10()
        );
    }
}

/// Constraints (24)-(25) certified on the sampled loop, in JSON (the
/// `"sampled"` block of `analyze`, `design pid` and each model's).
#[derive(Debug, Serialize)]
pub struct SampledCertJson {
    ts_s: f64,
    delay_samples: u32,
    tau_f_s: f64,
    integrator: &'static str,
    loop_gain: f64,
    nyquist_rad_s: f64,
    ws_s_hinf: Option<f64>,
    ws_s_upper_bound: Option<f64>,
    ws_s_peak_rad_s: Option<f64>,
    wt_t_hinf: Option<f64>,
    wt_t_upper_bound: Option<f64>,
    wt_t_peak_rad_s: Option<f64>,
    limit: f64,
    feasible: bool,
    stable: bool,
    max_pole_abs: f64,
    max_pole_ln_over_ts: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    continuous_ws_s_peak_rad_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    continuous_wt_t_peak_rad_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    continuous_peak_above_nyquist: Option<bool>,
}

impl From<&SampledCheck> for SampledCertJson {
    fn from(c: &SampledCheck) -> Self {
        let cp = c.continuous;
        Self {
            ts_s: c.spec.ts_s,
            delay_samples: c.spec.delay_samples,
            tau_f_s: c.tau_f_s,
            integrator: c.spec.integrator.name(),
            loop_gain: c.spec.loop_gain,
            nyquist_rad_s: c.nyquist_rad_s,
            ws_s_hinf: c.ws_s.map(|n| n.value),
            ws_s_upper_bound: c.ws_s.map(|n| n.upper_bound),
            ws_s_peak_rad_s: c.ws_s_peak_rad_s(),
            wt_t_hinf: c.wt_t.map(|n| n.value),
            wt_t_upper_bound: c.wt_t.map(|n| n.upper_bound),
            wt_t_peak_rad_s: c.wt_t_peak_rad_s(),
            limit: c.limit,
            feasible: c.feasible,
            stable: c.stability.is_stable(),
            max_pole_abs: c.stability.max_pole_abs,
            max_pole_ln_over_ts: c.stability.max_pole_ln_over_ts,
            continuous_ws_s_peak_rad_s: cp.map(|p| p.ws_s_peak_rad_s),
            continuous_wt_t_peak_rad_s: cp.map(|p| p.wt_t_peak_rad_s),
            continuous_peak_above_nyquist: cp.map(|p| p.ws_s_above_nyquist || p.wt_t_above_nyquist),
        }
    }
}

/// The warning lines of a sampled check: a violated constraint, an
/// unstable loop, a continuous peak above the Nyquist frequency.
pub fn sampled_warnings(c: &SampledCheck) -> Vec<String> {
    let mut w = Vec::new();
    if !c.stability.is_stable() {
        w.push(format!(
            "the sampled loop is not certified stable (|z|max = {:.9}): constraints (24)-(25) do not hold on the loop that runs",
            c.stability.max_pole_abs
        ));
    }
    for (name, eq, n) in [
        ("||W_S S_d||", "(24)", c.ws_s),
        ("||W_T T_d||", "(25)", c.wt_t),
    ] {
        if let Some(n) = n
            && n.upper_bound > c.limit
        {
            w.push(format!(
                "the sampled loop violates {eq}: {name} = {:.9} > {} at {:.4} rad/s (by {:.2} %)",
                n.value,
                c.limit,
                n.peak_rad_s,
                100.0 * (n.value / c.limit - 1.0)
            ));
        }
    }
    if let Some(p) = c.continuous {
        for (name, above, at) in [
            ("W_S S", p.ws_s_above_nyquist, p.ws_s_peak_rad_s),
            ("W_T T", p.wt_t_above_nyquist, p.wt_t_peak_rad_s),
        ] {
            if above {
                w.push(format!(
                    "the continuous {name} peak ({}) lies above the Nyquist frequency pi/T = {:.4} rad/s: the sampled loop cannot show it as designed",
                    if at.is_finite() {
                        format!("{at:.4} rad/s")
                    } else {
                        "at w -> inf".to_owned()
                    },
                    c.nyquist_rad_s
                ));
            }
        }
    }
    w
}

/// Constraints (24)-(25) on the sampled loop as text.
pub fn print_sampled_check(out: &mut Out, c: &SampledCheck) {
    outln!(
        out,
        "Constraints (24)-(25) on the sampled loop at T = {} s ({} samples of delay, tau_f = {} s, {} integral, g_v = {}), 0 < w < pi/T = {:.6} rad/s",
        sig(c.spec.ts_s, 6),
        c.spec.delay_samples,
        sig(c.tau_f_s, 6),
        c.spec.integrator.name(),
        sig(c.spec.loop_gain, 6),
        c.nyquist_rad_s
    );
    outln!(
        out,
        "  certified by interval branch and bound over the Nyquist band (bounds below); stability by interval Schur-Cohn"
    );
    let lim = c.limit;
    for (name, n) in [("||W_S S_d||", c.ws_s), ("||W_T T_d||", c.wt_t)] {
        match n {
            Some(n) => outln!(
                out,
                "  {name:<12} in [{:.12}, {:.12}] at {:>10.4} rad/s  {}",
                n.value,
                n.upper_bound,
                n.peak_rad_s,
                if n.upper_bound <= lim {
                    "ok"
                } else {
                    "VIOLATED"
                }
            ),
            None => outln!(
                out,
                "  {name:<12} inf (loop not certified stable)  VIOLATED"
            ),
        }
    }
    outln!(
        out,
        "  |z|max = {:.12} (ln|z|/T = {:.9} 1/s), stable: {}",
        c.stability.max_pole_abs,
        c.stability.max_pole_ln_over_ts,
        if c.stability.is_stable() { "yes" } else { "NO" }
    );
    outln!(
        out,
        "  feasible on the sampled loop (both upper bounds <= {lim}): {}",
        if c.feasible { "yes" } else { "NO" }
    );
    for w in sampled_warnings(c) {
        outln!(out, "  WARNING: {w}");
    }
}

/// One model of a robust check in JSON.
#[derive(Debug, Serialize)]
pub struct ModelJson {
    index: usize,
    /// The sampled loop's total delay in samples (the model's own plus
    /// `--delay-samples`), with a sampled loop.
    #[serde(skip_serializing_if = "Option::is_none")]
    delay_samples: Option<u32>,
    ws_s_hinf: Option<f64>,
    wt_t_hinf: Option<f64>,
    ws_s_upper_bound: Option<f64>,
    wt_t_upper_bound: Option<f64>,
    max_pole_re: f64,
    feasible: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    sampled: Option<SampledCertJson>,
}

/// The `"models"` array of a robust certificate.
pub fn models_json(c: &RobustCertificate) -> Vec<ModelJson> {
    c.models
        .iter()
        .map(|m| ModelJson {
            index: m.index,
            delay_samples: m.sampled.as_ref().map(|s| s.spec.delay_samples),
            ws_s_hinf: m.continuous.ws_s.map(|n| n.value),
            wt_t_hinf: m.continuous.wt_t.map(|n| n.value),
            ws_s_upper_bound: m.continuous.ws_s.map(|n| n.upper_bound),
            wt_t_upper_bound: m.continuous.wt_t.map(|n| n.upper_bound),
            max_pole_re: m.continuous.max_pole_re,
            feasible: m.continuous.feasible && m.sampled.as_ref().is_none_or(|s| s.feasible),
            sampled: m.sampled.as_ref().map(SampledCertJson::from),
        })
        .collect()
}

/// The constraints at their limit, as `[{"model","loop","constraint",…}]`.
#[derive(Debug, Serialize)]
pub struct ActiveJson {
    model: usize,
    #[serde(rename = "loop")]
    loop_kind: &'static str,
    constraint: &'static str,
    value: f64,
    upper_bound: f64,
    peak_rad_s: f64,
}

/// The active constraints of a certificate.
pub fn active_json(c: &RobustCertificate) -> Vec<ActiveJson> {
    c.active
        .iter()
        .map(|a| ActiveJson {
            model: a.model,
            loop_kind: a.loop_kind.label(),
            constraint: a.constraint.label(),
            value: a.value,
            upper_bound: a.upper_bound,
            peak_rad_s: a.peak_rad_s,
        })
        .collect()
}

/// The per-model table of a robust certificate.
pub fn print_models(out: &mut Out, c: &RobustCertificate) {
    let sampled = c.models.iter().any(|m| m.sampled.is_some());
    outln!(
        out,
        "  {:>5}  {:>14} {:>14} {:>13}{}  {}",
        "model",
        "||W_S S||",
        "||W_T T||",
        "max Re (1/s)",
        if sampled {
            format!(
                " {:>14} {:>14} {:>12}",
                "||W_S S_d||", "||W_T T_d||", "|z|max"
            )
        } else {
            String::new()
        },
        "verdict"
    );
    let f = |n: Option<f64>| n.map_or("inf".to_owned(), |v| format!("{v:.9}"));
    for m in &c.models {
        let s = m.sampled.as_ref().map_or(String::new(), |s| {
            format!(
                " {:>14} {:>14} {:>12.9}",
                f(s.ws_s.map(|n| n.value)),
                f(s.wt_t.map(|n| n.value)),
                s.stability.max_pole_abs
            )
        });
        let ok = m.continuous.feasible && m.sampled.as_ref().is_none_or(|s| s.feasible);
        outln!(
            out,
            "  {:>5}  {:>14} {:>14} {:>13.9}{s}  {}",
            m.index,
            f(m.continuous.ws_s.map(|n| n.value)),
            f(m.continuous.wt_t.map(|n| n.value)),
            m.continuous.max_pole_re,
            if ok { "ok" } else { "VIOLATED" }
        );
    }
    outln!(
        out,
        "  (model 0: the nominal plant; model i: [[candidates]] entry i of the plant file, duplicates of an earlier model left out)"
    );
    let delays: Vec<String> = c
        .models
        .iter()
        .filter_map(|m| {
            m.sampled
                .as_ref()
                .map(|s| format!("{}: {}", m.index, s.spec.delay_samples))
        })
        .collect();
    if !delays.is_empty() {
        outln!(
            out,
            "  delay of each sampled loop, samples (model: K = delay_s/T + --delay-samples): {}",
            delays.join(", ")
        );
    }
}

/// The active (binding) constraints as text.
pub fn print_active(out: &mut Out, c: &RobustCertificate) {
    if c.active.is_empty() {
        outln!(
            out,
            "  active constraints: none within {ACTIVE_BAND} of the limit"
        );
        return;
    }
    outln!(
        out,
        "  active constraints (certified upper bound within {ACTIVE_BAND} of the limit, or above):"
    );
    const SHOWN: usize = 6;
    for a in c.active.iter().take(SHOWN) {
        outln!(
            out,
            "    model {:>2} {:<10} {}: {:.12} at {:.4} rad/s{}",
            a.model,
            a.loop_kind.label(),
            a.constraint.label(),
            a.upper_bound,
            a.peak_rad_s,
            if a.upper_bound > c.limit {
                "  VIOLATED"
            } else {
                ""
            }
        );
    }
    if c.active.len() > SHOWN {
        outln!(
            out,
            "    ... and {} more (all in the JSON)",
            c.active.len() - SHOWN
        );
    }
}
