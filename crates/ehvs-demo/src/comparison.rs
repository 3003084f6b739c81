//! The "paper vs this run" table as data: every number the paper prints
//! (or claims) beside what this run computed, with a verdict and why.
//!
//! Verdicts:
//! - **reproduces**: the run gives the printed number to its printed
//!   precision ([`Printed::agrees`]), or the paper's qualitative claim
//!   holds by the stated criterion;
//! - **differs**: it does not, and the note says why;
//! - **not comparable**: the number depends on the paper's physical rig
//!   (the virtual rig is a different valve), or the paper prints none.
//!
//! Criteria for the Section 5 claims (the paper prints no numbers there):
//! chatter: cascade has at least [`CHATTER_RATIO`] times the envelope
//! switches of parallel, and at least [`CHATTER_POWER_RATIO`] times its
//! valve-command power above 1 Hz; tracking: parallel's RMS error is at
//! most cascade's; step disturbance: the true flow returns within 2 % of
//! the 9.6 L/min span and stays there (measured on the step's own effect,
//! the true flow minus that of the undisturbed run with the same noise);
//! noise rejection: of the injected noise's RMS above the design cutoff,
//! at most [`NOISE_TRANSMISSION_LIMIT`] reaches the true flow.

use ehvs_report::format_sig;
use serde::Serialize;

use super::DemoRun;
use super::paper::{self, Printed};

/// Least cascade/parallel ratio of switches and total variation for
/// "chatter eliminated".
pub const CHATTER_RATIO: f64 = 20.0;
/// Least cascade/parallel ratio of the command power above 1 Hz for
/// "chatter eliminated": an order of magnitude.
pub const CHATTER_POWER_RATIO: f64 = 10.0;
/// Largest share of the measurement noise's RMS above the cutoff allowed
/// in the true flow.
pub const NOISE_TRANSMISSION_LIMIT: f64 = 0.5;

/// The verdict of a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The run's value agrees with the paper's within the row's tolerance.
    Reproduces,
    /// The run's value is outside the row's tolerance: this run differs.
    Differs,
    /// The paper's printed value contradicts its own equations (a
    /// misprint); the run follows the equations.
    PaperMisprint,
    /// The paper gives no number this run can be held against.
    NotComparable,
}

/// What this run found for a row.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RunValue {
    /// A number, shown with `sig` significant digits.
    Number {
        /// The run's number, in the row's unit.
        value: f64,
        /// Significant digits shown.
        #[serde(skip)]
        sig: u8,
    },
    /// Text (several numbers, a yes/no).
    Text(String),
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Paper section.
    pub section: &'static str,
    /// What is compared, with its unit and source equation.
    pub quantity: String,
    /// The paper's number as printed, or its claim.
    pub paper: String,
    /// This run's value.
    pub run: RunValue,
    /// Whether the run reproduces the paper's number.
    pub verdict: Verdict,
    /// Why (empty if obvious).
    pub note: String,
}

fn num(value: f64, sig: u8) -> RunValue {
    RunValue::Number { value, sig }
}

fn row(
    section: &'static str,
    quantity: impl Into<String>,
    paper: impl Into<String>,
    run: RunValue,
    verdict: Verdict,
    note: impl Into<String>,
) -> Row {
    Row {
        section,
        quantity: quantity.into(),
        paper: paper.into(),
        run,
        verdict,
        note: note.into(),
    }
}

/// A row comparing a printed number with `x`, shown with as many
/// significant digits as printed (at least 4).
fn printed(
    section: &'static str,
    quantity: impl Into<String>,
    p: Printed,
    x: f64,
    differs_note: impl Into<String>,
) -> Row {
    let mantissa = p.text.split(['e', 'E']).next().unwrap_or(p.text);
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    // Two digits more than printed (at least 6), so a difference shows.
    let sig = (digits.trim_start_matches('0').len() + 2).max(6) as u8;
    let ok = p.agrees(x);
    row(
        section,
        quantity,
        p.text.replace("e4", "×10⁴").replace("e5", "×10⁵"),
        num(x, sig.min(12)),
        if ok {
            Verdict::Reproduces
        } else {
            Verdict::Differs
        },
        if ok {
            String::new()
        } else {
            differs_note.into()
        },
    )
}

/// Relative difference in %, for notes.
fn rel_pct(x: f64, p: Printed) -> f64 {
    100.0 * (x / p.value() - 1.0)
}

/// Every row, in the order of the paper.
#[must_use]
pub fn rows(run: &DemoRun) -> Vec<Row> {
    let mut rows = Vec::new();
    section2_rows(run, &mut rows);
    section3_rows(run, &mut rows);
    section4_rows(run, &mut rows);
    section5_rows(run, &mut rows);
    rows
}

fn section2_rows(run: &DemoRun, rows: &mut Vec<Row>) {
    const S: &str = "§2";
    let c = &run.section2.paper_preset;
    let exit = c.domain_exit_rising_lpm.unwrap_or(f64::INFINITY);
    rows.push(row(
        S,
        "Flow up to which the printed Φ̂⁻¹ (7)–(10) stays inside the atanh domain, rising (L/min)",
        "0–9.6 tracked (Figs. 5, 6, 15, 16)",
        num(exit, 4),
        if exit >= c.tracked_max_lpm { Verdict::Reproduces } else { Verdict::Differs },
        format!(
            "γ_l⁻¹'s argument reaches 1 at {:.4} L/min ({:.0} % of 9.6); the command reaches +10 V at {:.4} L/min; falling, the model is back in its domain only below {:.4} L/min; on the Section 5.1 triangle {} of {} samples ({:.0} %) sit at a clamp",
            exit,
            100.0 * exit / c.tracked_max_lpm,
            c.range_exit_rising_lpm.unwrap_or(f64::NAN),
            c.domain_reentry_falling_lpm.unwrap_or(f64::NAN),
            c.triangle_saturated_samples,
            c.triangle_samples,
            100.0 * c.triangle_saturated_samples as f64 / c.triangle_samples as f64,
        ),
    ));
    let fit = &run.section2.fit;
    rows.push(row(
        S,
        "Eq. (6) fit on this rig: mean |v − Φ̂⁻¹[y]| (V)",
        "not printed",
        num(fit.mean_abs_err_v, 3),
        Verdict::NotComparable,
        format!(
            "objective L = {:.4}; the virtual valve is not the paper's",
            fit.objective
        ),
    ));
    let m = &run.compensation.run.metrics;
    rows.push(row(
        S,
        "Compensation Φ*∘Φ̂⁻¹ on the 0–9.6 L/min triangle: RMS |r − y| (L/min)",
        "Figure 6 (no number)",
        num(m.tracking_rms_lpm, 3),
        Verdict::NotComparable,
        format!(
            "largest {:.3} L/min, {} clamped samples",
            m.tracking_max_lpm, m.saturated_samples
        ),
    ));
}

fn section3_rows(run: &DemoRun, rows: &mut Vec<Row>) {
    const S: &str = "§3";
    let x = run.section3.ident.nominal().x_model();
    let names = ["α₁ (1/s)", "α₂ (1/s²)", "β₁ (1/s)", "β₂ (1/s²)"];
    for (i, (p, v)) in paper::X_NOMI.iter().zip(x).enumerate() {
        rows.push(row(
            S,
            format!("X_nomi {} of P_n, eq. (13)", names[i]),
            p.text,
            num(v, 6),
            Verdict::NotComparable,
            format!(
                "{:+.1} %{}",
                rel_pct(v, *p),
                match i {
                    0 => "; the rig's flow dynamics are P_n(s)/P_n(0) by construction, so the fast pole (α₁) comes close",
                    1 => "; the slow pole nearly cancels the zero (−β₂/β₁), so a 25 s PRBS pins the pair loosely",
                    3 => "; the static gain β₂/α₂ is the compensated valve's, about 1 here (P_n(0) = 1.0546)",
                    _ => "",
                }
            ),
        ));
    }
    let v = &run.validation;
    rows.push(row(
        S,
        "Validation 4.8 + 4 sin(0.4πt − π/2): fit of y_nomi to y (%)",
        "Figure 10 (no number)",
        num(v.metrics.fit_percent, 3),
        Verdict::NotComparable,
        format!("mean |y − y_nomi| = {:.3} L/min", v.mean_abs_err_lpm),
    ));
}

fn section4_rows(run: &DemoRun, rows: &mut Vec<Row>) {
    const S: &str = "§4";
    let cut = &run.spectrum.cutoff;
    let dominant: Vec<String> = cut.harmonics[..cut.dominant]
        .iter()
        .map(|h| format!("{:.1} Hz", h.freq_hz))
        .collect();
    let d = &run.design;
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    let rule_ok = same(cut.cutoff_hz, paper::CUTOFF_HZ.value());
    rows.push(row(
        S,
        "Cutoff f_c picked by the rule from the error spectrum, Figure 12 (Hz)",
        paper::CUTOFF_HZ.text,
        num(cut.cutoff_hz, 3),
        if rule_ok {
            Verdict::Reproduces
        } else {
            Verdict::Differs
        },
        format!(
            "dominant harmonics: {} ({:.1} % of the harmonic power; the rule keeps {:.0} %){}",
            dominant.join(", "),
            100.0 * cut.dominant_share,
            100.0 * cut.power_share,
            if rule_ok {
                String::new()
            } else {
                format!(
                    ", so the rule picks the simplest number between {} and {} Hz",
                    cut.interval_hz.0, cut.interval_hz.1
                )
            }
        ),
    ));
    let used = d.cutoff_hz();
    let at_one_hz = same(used, paper::CUTOFF_HZ.value());
    let tried: Vec<String> = d
        .attempts
        .iter()
        .map(|a| {
            if a.feasible {
                format!("{} Hz feasible", a.cutoff_hz)
            } else {
                format!(
                    "{} Hz infeasible (least violation {:.3})",
                    a.cutoff_hz, a.violation
                )
            }
        })
        .collect();
    rows.push(row(
        S,
        "Cutoff used for the weights and the PID of §5 (Hz)",
        paper::CUTOFF_HZ.text,
        num(used, 3),
        if at_one_hz {
            Verdict::Reproduces
        } else {
            Verdict::Differs
        },
        format!("tried: {}", tried.join("; ")),
    ));
    let w = &run.design.weights;
    let note_for = |p: &Printed, x: f64| -> String {
        if !at_one_hz {
            format!("the cutoff used is {used} Hz, not 1 Hz")
        } else if p.text == "5002" {
            format!("eq. (20) gives M₂/N₂² = 0.5/0.01² = {x}: misprint in (22)")
        } else if p.text == "6.285e4" {
            format!("eq. (20) gives 2ωc·M₂/N₂² = {x:.2}: misprint in (22)")
        } else {
            String::new()
        }
    };
    let mut coeff = |label: &str, p: Printed, x: f64| {
        let mut r = printed(S, label, p, x, note_for(&p, x));
        if at_one_hz && r.verdict == Verdict::Differs && matches!(p.text, "5002" | "6.285e4") {
            r.verdict = Verdict::PaperMisprint;
        }
        if !at_one_hz {
            r.verdict = Verdict::NotComparable;
        }
        rows.push(r);
    };
    let ws_n = w.ws().num().coeffs();
    let ws_d = w.ws().den().coeffs();
    let wt_n = w.wt().num().coeffs();
    let wt_d = w.wt().den().coeffs();
    coeff("W_S numerator s¹, eq. (21)", paper::WS_NUM[0], ws_n[0]);
    coeff("W_S numerator s⁰, eq. (21)", paper::WS_NUM[1], ws_n[1]);
    coeff("W_S denominator s⁰, eq. (21)", paper::WS_DEN[1], ws_d[1]);
    coeff("W_T numerator s², eq. (22)", paper::WT_NUM[0], wt_n[0]);
    coeff("W_T numerator s¹, eq. (22)", paper::WT_NUM[1], wt_n[1]);
    coeff("W_T numerator s⁰, eq. (22)", paper::WT_NUM[2], wt_n[2]);
    coeff("W_T denominator s¹, eq. (22)", paper::WT_DEN[1], wt_d[1]);
    coeff("W_T denominator s⁰, eq. (22)", paper::WT_DEN[2], wt_d[2]);

    let pc = &run.paper_case;
    let pg = &pc.paper_gains;
    let ws = pg.ws_s.map_or(f64::INFINITY, |n| n.value);
    let wt = pg.wt_t.map_or(f64::INFINITY, |n| n.value);
    rows.push(printed(
        S,
        "‖W_S S‖∞ of the printed X_PID on P_n (24)",
        paper::WS_S_NORM,
        ws,
        if ws >= 1.0 {
            "the printed gains violate (24)"
        } else {
            ""
        },
    ));
    rows.push(printed(
        S,
        "‖W_T T‖∞ of the printed X_PID on P_n (25)",
        paper::WT_T_NORM,
        wt,
        if wt >= 1.0 {
            "the printed gains violate (25)"
        } else {
            ""
        },
    ));
    let t = &pc.tuning;
    let g = [t.gains.kp, t.gains.ki, t.gains.kd];
    let gain_names = ["k_p", "k_i (1/s)", "k_d (s)"];
    for (i, (p, v)) in paper::X_PID.iter().zip(g).enumerate() {
        let note = if i == 0 {
            format!(
                "{:+.3} %: the optimum of (23)–(25) lies on the constraint boundary; the printed gains are within 1 % of it but just outside the feasible set",
                rel_pct(v, *p)
            )
        } else {
            format!("{:+.3} %", rel_pct(v, *p))
        };
        rows.push(printed(
            S,
            format!("X_PID {} tuned on P_n (23)–(25)", gain_names[i]),
            *p,
            v,
            note,
        ));
    }
    rows.push(row(
        S,
        "Largest closed-loop pole Re λ (23) on P_n (rad/s)",
        format!("not printed; X_PID gives {:.6}", pg.max_pole_re),
        num(t.check.max_pole_re, 9),
        Verdict::NotComparable,
        "the tuned optimum, feasible; the printed gains reach further left only by violating (24)–(25)",
    ));
    for (label, n) in [("‖W_S S‖∞", t.check.ws_s), ("‖W_T T‖∞", t.check.wt_t)] {
        let ub = n.map_or(f64::INFINITY, |n| n.upper_bound);
        rows.push(row(
            S,
            format!("{label} of the tuned gains on P_n, certified upper bound"),
            "< 1 (24)–(25)",
            num(ub, 12),
            if t.feasible {
                Verdict::Reproduces
            } else {
                Verdict::Differs
            },
            if t.feasible {
                "certified ≤ 1 − 10⁻⁹"
            } else {
                "not feasible"
            },
        ));
    }
    let d = &run.design.tuning;
    let (ws, wt) = (
        d.check.ws_s.map_or(f64::INFINITY, |n| n.upper_bound),
        d.check.wt_t.map_or(f64::INFINITY, |n| n.upper_bound),
    );
    rows.push(row(
        S,
        "PID tuned on this run's nominal model (used in §5): certified ‖W_S S‖∞, ‖W_T T‖∞",
        "< 1 (24)–(25)",
        RunValue::Text(format!("{ws:.10}, {wt:.10}")),
        if d.feasible {
            Verdict::Reproduces
        } else {
            Verdict::Differs
        },
        format!(
            "k_p = {:.6}, k_i = {:.6} 1/s, k_d = {} s, max Re λ = {:.6} rad/s",
            d.gains.kp,
            d.gains.ki,
            format_sig(d.gains.kd, 4),
            d.check.max_pole_re
        ),
    ));
    sampled_rows(run, rows);
}

/// §4 on the loop that runs: the discrete PID on the ZOH plant at the
/// paper's T = 0.1 s, and the §5 controller on every identified model.
fn sampled_rows(run: &DemoRun, rows: &mut Vec<Row>) {
    const S: &str = "§4";
    let pc = &run.paper_case;
    let ts = pc.paper_gains_sampled.spec.ts_s;
    for (label, c) in [
        ("the printed X_PID on P_n", &pc.paper_gains_sampled),
        ("X_PID tuned on P_n (continuous)", &pc.tuning_sampled),
    ] {
        let (ws, wt) = (c.ws_s_hinf(), c.wt_t_hinf());
        let worst = ws.max(wt);
        rows.push(row(
            S,
            format!("‖W_S S_d‖, ‖W_T T_d‖ of {label} on the sampled loop at T = {ts} s (24)–(25), certified"),
            "< 1 (certified on the continuous loop only)",
            RunValue::Text(format!("{}, {}", format_sig(ws, 10), format_sig(wt, 10))),
            if c.feasible { Verdict::Reproduces } else { Verdict::Differs },
            if c.feasible {
                "the constraints also hold on the loop that runs".to_owned()
            } else if !worst.is_finite() {
                "the sampled loop is not certified stable".to_owned()
            } else {
                format!(
                    "the loop that runs (Tustin integral, τ_f = T/10, zero-order hold) violates {} by {:.1} % at {} rad/s; no PID meets both at this T (ehvs design pid --ts {ts})",
                    if ws >= wt { "(24)" } else { "(25)" },
                    100.0 * (worst - 1.0),
                    format_sig(if ws >= wt { c.ws_s_peak_rad_s() } else { c.wt_t_peak_rad_s() }.unwrap_or(0.0), 4),
                )
            },
        ));
    }
    let m = &run.model_set;
    let cert = &m.certificate;
    let violated: Vec<String> = cert
        .models
        .iter()
        .filter(|x| x.ws_upper_bound > cert.limit || x.wt_upper_bound > cert.limit)
        .map(|x| {
            if x.index == 0 {
                "nominal".to_owned()
            } else {
                format!("repetition {}", x.index)
            }
        })
        .collect();
    let remedy = m.diagnosis.as_ref().map_or_else(String::new, |d| {
        let ts_part = d
            .sample_time
            .as_ref()
            .and_then(|t| t.ts_s)
            .map_or_else(String::new, |t| format!("; feasible at T = {t} s"));
        let ws_part = d.ws_scale.as_ref().map_or_else(String::new, |w| {
            format!(
                "; or with W_S scaled by {} (M₁ = {})",
                format_sig(w.factor, 4),
                format_sig(w.m1, 4)
            )
        });
        format!(
            "; min-max γ* on the set ≤ {}{ts_part}{ws_part}",
            format_sig(d.min_max.certificate.gamma_upper_bound, 6)
        )
    });
    rows.push(row(
        S,
        format!(
            "The §5 PID on all {} identified models, continuous and sampled at T = {} s: worst certified ‖W_S S‖, ‖W_T T‖",
            cert.models.len(),
            m.ts_s
        ),
        "not in the paper (one nominal model, continuous)",
        RunValue::Text(format!(
            "{}, {}",
            format_sig(cert.worst_ws_upper_bound, 6),
            format_sig(cert.worst_wt_upper_bound, 6)
        )),
        if cert.feasible { Verdict::Reproduces } else { Verdict::Differs },
        if cert.feasible {
            "certified on every model and on the sampled loop".to_owned()
        } else {
            format!("violated on {}{remedy}", violated.join(", "))
        },
    ));
}

fn section5_rows(run: &DemoRun, rows: &mut Vec<Row>) {
    const S: &str = "§5";
    let s5 = &run.section5;
    let (c, p, sm) = (&s5.cascade.metrics, &s5.parallel.metrics, &s5.summary);
    let ch = &sm.chatter;
    let bi = &sm.builtin_chatter;
    rows.push(row(
        S,
        "Envelope switches of Φ̂⁻¹ in 100 s, cascade / parallel",
        "chatter in cascade, none in parallel (Figs. 15, 16)",
        RunValue::Text(format!("{} / {}", c.envelope_switches, p.envelope_switches)),
        if ch.switch_ratio >= CHATTER_RATIO {
            Verdict::Reproduces
        } else {
            Verdict::Differs
        },
        format!(
            "{:.0}× more in cascade; the parallel structure's switches are the reversals of y_d",
            ch.switch_ratio
        ),
    ));
    let power_ok = ch.hf_power_ratio >= CHATTER_POWER_RATIO;
    rows.push(row(
        S,
        "Valve-command power above 1 Hz, cascade / parallel (V²)",
        "chatter in cascade, none in parallel (Figs. 15a, 16a)",
        RunValue::Text(format!("{} / {}", format_sig(c.control_hf_power_v2, 4), format_sig(p.control_hf_power_v2, 4))),
        if power_ok { Verdict::Reproduces } else { Verdict::Differs },
        format!(
            "{:.1}× in cascade (total variation {:.1}×): an envelope switch moves v by only {:.3} V with this inverse model{}",
            ch.hf_power_ratio,
            ch.tv_ratio,
            ch.cascade_jump_v,
            if power_ok { "" } else { " (see the note below the table)" }
        ),
    ));
    let bc = &s5.builtin_cascade.metrics;
    let bp = &s5.builtin_parallel.metrics;
    rows.push(row(
        S,
        "The same two with the rig's built-in Φ̂⁻¹ (fitted on noise-free data): switches; power above 1 Hz (V²), cascade / parallel",
        "chatter in cascade, none in parallel",
        RunValue::Text(format!(
            "{} / {}; {} / {}",
            bc.envelope_switches,
            bp.envelope_switches,
            format_sig(bc.control_hf_power_v2, 4),
            format_sig(bp.control_hf_power_v2, 4)
        )),
        if bi.switch_ratio >= CHATTER_RATIO && bi.hf_power_ratio >= CHATTER_POWER_RATIO { Verdict::Reproduces } else { Verdict::Differs },
        format!("{:.0}× the switches and {:.0}× the power in cascade; {:.3} V per switch", bi.switch_ratio, bi.hf_power_ratio, bi.cascade_jump_v),
    ));
    rows.push(row(
        S,
        "Tracking RMS of y_d − y (measured), cascade / parallel (L/min)",
        "parallel tracks precisely",
        RunValue::Text(format!(
            "{:.4} / {:.4}",
            c.tracking_rms_lpm, p.tracking_rms_lpm
        )),
        if p.tracking_rms_lpm <= c.tracking_rms_lpm {
            Verdict::Reproduces
        } else {
            Verdict::Differs
        },
        format!(
            "true flow: {:.4} / {:.4} L/min",
            c.true_tracking_rms_lpm.unwrap_or(f64::NAN),
            p.true_tracking_rms_lpm.unwrap_or(f64::NAN)
        ),
    ));
    rows.push(row(
        S,
        "Step d = 1 V at 10 s, parallel: time until its effect on the true flow stays within 2 % of the span (s)",
        "rejected (Fig. 17a)",
        sm.step_recovery_s.map_or_else(|| RunValue::Text("never".to_owned()), |t| num(t, 3)),
        if sm.step_recovery_s.is_some() { Verdict::Reproduces } else { Verdict::Differs },
        format!(
            "peak effect {:.3} L/min; band {:.3} L/min; effect = true flow minus that of the undisturbed run (same noise)",
            sm.step_peak_err_lpm, sm.recovery_band_lpm
        ),
    ));
    rows.push(row(
        S,
        "White noise n(t) from 10 s, parallel: share of its RMS above the cutoff that reaches the true flow",
        "rejected (Fig. 17b)",
        num(sm.noise_share_above_cutoff, 3),
        if sm.noise_share_above_cutoff <= NOISE_TRANSMISSION_LIMIT { Verdict::Reproduces } else { Verdict::Differs },
        format!(
            "RMS of n {:.3} L/min; reaching the flow in all {:.3} L/min ({:.0} %), the low-frequency part that the loop must follow; true-flow RMS error after 10 s {:.4} L/min, {:.4} without n",
            sm.noise_rms_lpm,
            sm.noise_transmitted_rms_lpm,
            100.0 * sm.noise_share,
            sm.noise_true_rms_after_lpm,
            sm.tracking_true_rms_after_lpm
        ),
    ));
}
