//! The report document of a demo run: sections mirroring the paper, the
//! "paper vs this run" table first, plain statements where the paper does
//! not reproduce and why.

use super::comparison::{Row, RunValue, Verdict};
use super::files;
use super::{DemoRun, Stage};
use ehvs::design::check::NormAt;
use ehvs::ident::validate::MAX_LAG;
use ehvs_report::{Block, Cell, NoteKind, Report, Section, Status, Table, format_sig};

fn status(v: Verdict) -> Status {
    match v {
        Verdict::Reproduces => Status::Reproduces,
        Verdict::Differs => Status::Differs,
        Verdict::PaperMisprint => Status::PaperMisprint,
        Verdict::NotComparable => Status::NotComparable,
    }
}

fn run_cell(v: &RunValue) -> Cell {
    match v {
        RunValue::Number { value, sig } => Cell::num(*value, *sig),
        RunValue::Text(t) => Cell::text(t.clone()),
    }
}

/// The comparison table.
#[must_use]
pub fn comparison_table(rows: &[Row]) -> Table {
    let mut t = Table::new(["§", "Quantity", "Paper", "This run", "Verdict", "Why"])
        .caption("Paper vs this run");
    for r in rows {
        t = t.row(vec![
            Cell::text(r.section),
            Cell::text(r.quantity.clone()),
            Cell::text(r.paper.clone()),
            run_cell(&r.run),
            Cell::status(status(r.verdict)),
            Cell::text(r.note.clone()),
        ]);
    }
    t
}

fn norm_ub(n: Option<NormAt>) -> f64 {
    n.map_or(f64::INFINITY, |n| n.upper_bound)
}

fn norm_peak(n: Option<NormAt>) -> f64 {
    n.map_or(f64::NAN, |n| n.peak_rad_s)
}

/// The whole document.
#[must_use]
pub fn build(run: &DemoRun, rows: &[Row]) -> Report {
    let mut report = Report::new("ehvs demo: feedforward plus feedback control of an electro-hydraulic valve, end to end")
        .intro(format!(
            "This report was written by ehvs demo with master seed {} ({} run). It follows the procedure of Kim et al., \"Feedforward plus feedback control of an electro-hydraulic valve system using a proportional control valve\", in order, on ehvs's built-in virtual rig instead of the paper's test bench: triangle experiment and direct fit of the inverse generalized Prandtl–Ishlinskii model (Section 2), PRBS identification of the compensated dynamics (Section 3), cutoff from the compensation-error spectrum and H∞-constrained PID tuning (Section 4), cascade against parallel structure and the robustness tests (Section 5). Every figure is drawn from this run's own data; every number the paper prints is set beside the number computed here.",
            run.options.seed,
            if run.options.quick { "--quick" } else { "full" }
        ))
        .intro(format!(
            "The virtual rig (rig.toml): ±{} V 16-bit analog output, the forward valve model of ehvs::hysteresis (asymmetric hysteresis, dead zone, flow saturation), flow dynamics G(s) = {} / {} (highest power first), a flow meter with Gaussian noise σ = {} L/min on a 16-bit ADC, sample time {} s. Its valve is not the paper's: numbers that describe the paper's physical valve (X_hyste, X_nomi) are shown but not judged.",
            run.rig.actuator.full_scale_v,
            fmt_coeffs(&run.rig.dynamics.num),
            fmt_coeffs(&run.rig.dynamics.den),
            run.rig.sensor.noise_std_lpm,
            run.rig.ts_s
        ));
    if let Some(h) = run.budget.hysteresis {
        report.intro.push(Block::Note {
            kind: NoteKind::Warning,
            text: format!(
                "--quick: {} PRBS repetitions instead of the paper's 10, and a smaller inverse-model fit ({} swarm runs of {} particles, at most {} iterations each, {} Nelder–Mead run of at most {} iterations). Every figure is produced, but the inverse model is less converged than in a full run; the dynamics fits and the PID tuning use their full budgets.",
                run.budget.prbs_repetitions, h.runs, h.swarm, h.max_iterations, h.polish_restarts, h.polish_max_iter
            ),
        });
    }
    report.intro.push(Block::Code(format!(
        "ehvs demo --seed {}{}   # reproduces this report (results.json identical)",
        run.options.seed,
        if run.options.quick { " --quick" } else { "" }
    )));
    report
        .section(summary_section(run, rows))
        .section(own_valve_section(run))
        .section(section2(run))
        .section(section3(run))
        .section(section4(run))
        .section(section5(run))
        .section(super::mismatch::section(
            &run.mismatch,
            &run.section5.parallel.metrics,
        ))
        .section(convergence_section(run))
        .section(files_section(run))
        .section(run_section(run))
}

fn fmt_coeffs(c: &[f64]) -> String {
    let parts: Vec<String> = c.iter().map(|v| format_sig(*v, 8)).collect();
    format!("[{}]", parts.join(", "))
}

fn summary_section(run: &DemoRun, rows: &[Row]) -> Section {
    let count = |v| rows.iter().filter(|r| r.verdict == v).count();
    let mut s = Section::new("Paper vs this run")
        .paragraph(format!(
            "{} rows: {} reproduce, {} differ in this run, {} are misprints of the paper (its printed value contradicts its own equations, which this run follows), {} are not comparable (they describe the paper's physical valve, or the paper prints no number). \"Reproduces\" means equal to the printed precision (half a unit in the last printed digit), or, for the claims of Section 5, the criterion stated in the row.",
            rows.len(),
            count(Verdict::Reproduces),
            count(Verdict::Differs),
            count(Verdict::PaperMisprint),
            count(Verdict::NotComparable)
        ))
        .table(comparison_table(rows));
    let c = &run.section2.paper_preset;
    s = s.warning(format!(
        "The paper's inverse model (7)–(10) does not cover the range it is used on. Evaluated exactly as eqs. (1)–(5) with c_v = c_y = 10, its left envelope's atanh argument reaches 1 at y = {:.4} L/min (rising), and the command already passes +10 V at {:.4} L/min; falling, it is back inside its domain only below {:.4} L/min. The paper tracks 0–9.6 L/min (Figures 5, 6, 15, 16): on that triangle the printed model sits at a clamp for {} of {} samples. The printed values cannot be the ones behind its figures; this run identifies its own inverse model.",
        c.domain_exit_rising_lpm.unwrap_or(f64::NAN),
        c.range_exit_rising_lpm.unwrap_or(f64::NAN),
        c.domain_reentry_falling_lpm.unwrap_or(f64::NAN),
        c.triangle_saturated_samples,
        c.triangle_samples
    ));
    let pg = &run.paper_case.paper_gains;
    s = s.warning(format!(
        "The paper's PID gains X_PID = (0.01153700, 3.67703857, 0.00000918) do not give the norms printed beside them. On the paper's own P_n (13) with W_S, W_T of (19)–(20) at 1 Hz, certified H∞ computations give ‖W_S S‖∞ = {} (printed 0.99999999) at ω = {} rad/s and ‖W_T T‖∞ = {} (printed 0.99983193) at ω = {} rad/s: both constraints (24)–(25) are violated. Solving (23)–(25) on the same data gives the feasible gains in the table, max Re λ = {} rad/s.",
        format_sig(pg.ws_s.map_or(f64::NAN, |n| n.value), 10),
        format_sig(norm_peak(pg.ws_s), 4),
        format_sig(pg.wt_t.map_or(f64::NAN, |n| n.value), 10),
        format_sig(norm_peak(pg.wt_t), 4),
        format_sig(run.paper_case.tuning.check.max_pole_re, 9)
    ));
    s = s.warning(
        "Eq. (22) does not follow from eq. (20) with the paper's bounds: (20) gives the numerator M₂/N₂²·(s² + 2ωc s + ωc²) = 5000 s² + 62831.85 s + 197392.1, the paper prints 5002 s² + 6.285×10⁴ s + 1.974×10⁵. Its constant term and denominator agree. This tool uses (19)–(20) as written.",
    );
    let ch = &run.section5.summary.chatter;
    let bi = &run.section5.summary.builtin_chatter;
    if ch.hf_power_ratio < super::comparison::CHATTER_POWER_RATIO {
        let p = &run.section2.fit.params;
        s = s.warning(format!(
            "The cascade's chatter reproduces in kind but not in size. Measurement noise flips the envelope branch of Φ̂⁻¹ {} times in 100 s in cascade (once in parallel), exactly the paper's mechanism; but each flip moves the valve command by only {:.3} V on average, so the command's power above 1 Hz is just {:.1}× the parallel structure's. The reason is the inverse model, not the structure: fitted on noisy data, it keeps most of its loop width in its play operators (thresholds up to q_N = {:.2} L/min), which do not move at a one-sample reversal, and little in the difference of its two envelopes. With the rig's built-in inverse, fitted on noise-free data with thresholds near zero like the paper's own (b_q = 0.000403, i.e. q_N = 0.04 L/min), each flip jumps {:.3} V and the cascade has {:.0}× the parallel's command power above 1 Hz (Figure S15). On this run's noisy record that model fits eq. (6) {:.1}× worse (L = {:.3} against {:.3}): near-zero thresholds are the \"collapsed plays\" local minimum of the fit. The paper's printed b_q puts its model in that same family, which is consistent with the strong chatter of its Figure 15a. The parallel structure is free of the effect with either model.",
            run.section5.cascade.metrics.envelope_switches,
            ch.cascade_jump_v,
            ch.hf_power_ratio,
            p.b_q * p.n as f64 * p.c_y,
            bi.cascade_jump_v,
            bi.hf_power_ratio,
            run.section2.builtin_objective / run.section2.fit.objective,
            run.section2.builtin_objective,
            run.section2.fit.objective
        ));
    }
    let d = &run.design;
    let c = &run.spectrum.cutoff;
    if let Some(first) = d.attempts.first().filter(|a| !a.feasible) {
        s = s.warning(format!(
            "The cutoff rule does not give the paper's 1 Hz on this rig, and its own choice is not usable. The compensation error's fundamental ({} Hz, amplitude {:.3} L/min) holds {:.1} % of the harmonic power, and the linear part alone (the lag of the flow dynamics and the half-sample delay of the sample-and-hold) would leave {:.3} L/min there: it is the compensated valve's dynamic response, not a residual of the inverse model. So the rule keeps one harmonic and picks f_c = {} Hz. With ωc = 2π·{} rad/s the tuning finds no gains that meet (24)–(25) on this plant (searching a box that contains every feasible gain): its least violation is {:.3} (‖W_S S‖∞ ≤ {}, ‖W_T T‖∞ ≤ {}). The demo therefore moves the cutoff to the next gap between harmonics that keeps every dominant harmonic below it, and uses the first feasible one: {} Hz{}.",
            c.fundamental_hz,
            c.harmonics.first().map_or(0.0, |h| h.amplitude),
            100.0 * c.harmonics.first().map_or(0.0, |h| h.cumulative_share),
            run.spectrum.linear_fundamental_lpm,
            c.cutoff_hz,
            c.cutoff_hz,
            first.violation,
            format_sig(first.ws_s_upper, 6),
            format_sig(first.wt_t_upper, 6),
            d.cutoff_hz(),
            if super::paper::CUTOFF_HZ.agrees(d.cutoff_hz()) && (d.cutoff_hz() - 1.0).abs() < 1e-9 { ", the paper's value" } else { "" }
        ));
    }
    if !d.tuning.feasible {
        s = s.warning(format!(
            "The tuning finds no gains that meet (24)–(25) on this run's nominal model at any cutoff tried; Section 5 uses the least-violating gains found (violation {:.3}).",
            d.tuning.check.violation()
        ));
    }
    s
}

fn section2(run: &DemoRun) -> Section {
    let s = &run.section2;
    let f = &s.fit;
    let p = &f.params;
    let paper = ehvs::core::inverse::InversePiParams::paper();
    let mut t = Table::new(["Parameter", "Paper (7)–(10)", "This run"])
        .caption("Inverse model X_hyste (N = 10, c_v = c_y = 10)");
    let names_l = ["a_ℓ1", "a_ℓ2", "a_ℓ3", "a_ℓ4"];
    let names_r = ["a_r1", "a_r2", "a_r3", "a_r4"];
    for (name, (a, b)) in names_l.iter().zip(paper.a_l.iter().zip(&p.a_l)) {
        t = t.row(vec![Cell::text(*name), Cell::num(*a, 6), Cell::num(*b, 6)]);
    }
    for (name, (a, b)) in names_r.iter().zip(paper.a_r.iter().zip(&p.a_r)) {
        t = t.row(vec![Cell::text(*name), Cell::num(*a, 6), Cell::num(*b, 6)]);
    }
    for (i, name) in ["c_g0", "c_g1", "c_g2"].iter().enumerate() {
        t = t.row(vec![
            Cell::text(*name),
            Cell::num(paper.c_g[i], 6),
            Cell::num(p.c_g[i], 6),
        ]);
    }
    t = t.row(vec![
        Cell::text("b_q"),
        Cell::num(paper.b_q, 3),
        Cell::num(p.b_q, 6),
    ]);
    let m = &run.compensation.run.metrics;
    Section::new("Paper §2: feedforward control for nonlinearity compensation")
        .paragraph("The valve is driven open loop with the paper's triangle, 0.01 Hz from 0 to 7.5 V over 100 s at T_s = 0.1 s (Figure 3). The inverse model Φ̂⁻¹ of eqs. (1)–(5) is fitted directly to the record by minimising eq. (6), Σ|v/c_v − Φ⁻¹[y/c_y]|, with CNT-PSO and a Nelder–Mead polish (Figure 5).")
        .figure("fig03")
        .figure("fig05")
        .paragraph(format!(
            "Fit: objective L = {:.4}, mean voltage error {:.4} V, {} evaluations; the envelopes' atanh arguments stay within ±{:.5} over the data (never clamped). The 12 parameters have a scale redundancy (a₂ multiplies every g_j); the fit fixes g₀ + Σg_j = 1, so its c_g and a₂ are not on the paper's scale even for the same map.",
            f.objective,
            f.mean_abs_err_v,
            f.evaluations,
            f.max_abs_arg
        ))
        .table(t)
        .paragraph(format!(
            "Compensation check (Figure 6): the Section 5.1 triangle, 0–9.6 L/min at 0.01 Hz, through Φ̂⁻¹ into the rig. RMS |r − y| = {:.4} L/min ({:.2} % of the span), largest {:.3} L/min, {} samples at a clamp.",
            m.tracking_rms_lpm,
            100.0 * m.tracking_rms_lpm / 9.6,
            m.tracking_max_lpm,
            m.saturated_samples
        ))
        .figure("fig06")
}

fn section3(run: &DemoRun) -> Section {
    let s = &run.section3;
    let id = &s.ident;
    let k = id.nominal_index();
    let mut t = Table::new([
        "Repetition",
        "α₁",
        "α₂",
        "β₁",
        "β₂",
        "Poles (rad/s)",
        "L (12)",
        "Worst rel. distance",
    ])
    .caption("Identified models P(s) = (β₁s + β₂)/(s² + α₁s + α₂), one per PRBS repetition");
    for (i, c) in id.candidates.iter().enumerate() {
        let x = c.x_model();
        let poles = c
            .plant
            .poles()
            .map(|p| {
                let v: Vec<String> = p.iter().map(|z| format_sig(z.re, 4)).collect();
                v.join(", ")
            })
            .unwrap_or_default();
        t = t.row(vec![
            Cell::text(if i == k {
                format!("{} (nominal)", i + 1)
            } else {
                (i + 1).to_string()
            }),
            Cell::num(x[0], 6),
            Cell::num(x[1], 6),
            Cell::num(x[2], 6),
            Cell::num(x[3], 6),
            Cell::text(poles),
            Cell::num(c.objective, 4),
            Cell::num(id.selection.worst_distance[i], 3),
        ]);
    }
    let v = &run.validation;
    Section::new("Paper §3: identification of the linear dynamics")
        .paragraph(format!(
            "{} PRBS experiments on the compensated rig Φ* ∘ Φ̂⁻¹ (25 s at 0.1 s, the same sequence each time, a different noise seed each time), one eq. (12) fit of P(s) (eq. 11) per record with CNT-PSO (β profiled out by least absolute deviations) and a polish. The nominal model is the candidate whose worst-case relative distance |P_j − P_i|/|P_i| to all others over {:.3}–{:.1} rad/s is smallest: the smallest multiplicative uncertainty radius covering them all.",
            s.y_lpm.len(),
            id.selection.band_rad_s.0,
            id.selection.band_rad_s.1
        ))
        .figure("fig07")
        .figure("fig08")
        .table(t)
        .figure("fig09")
        .paragraph(format!(
            "Validation with the paper's sine 4.8 + 4 sin(0.4πt − π/2) L/min over 40 s (Figure 10), computed by `ehvs validate dynamics`'s code: fit {:.1} %, mean |y − y_nomi| = {:.4} L/min, RMS {:.4}, largest {:.4} L/min; residual autocorrelation outside the 99 % band at {} of lags 1–{MAX_LAG}, input–residual correlation at {} of lags 0–{MAX_LAG}.",
            v.metrics.fit_percent,
            v.mean_abs_err_lpm,
            v.rms_err_lpm,
            v.metrics.max_abs_err,
            v.metrics.residual_autocorr_outside,
            v.metrics.cross_corr_outside
        ))
        .figure("fig10")
}

fn section4(run: &DemoRun) -> Section {
    let sp = &run.spectrum;
    let c = &sp.cutoff;
    let mut h = Table::new([
        "Harmonic",
        "f (Hz)",
        "Amplitude (L/min)",
        "Power share",
        "Cumulative",
    ])
    .caption("Harmonics of the compensation error (window ±w bins)");
    let total: f64 = c.harmonics.iter().map(|h| h.power).sum();
    for x in c.harmonics.iter().take(8) {
        h = h.row(vec![
            Cell::text(if x.order <= c.dominant {
                format!("{} (dominant)", x.order)
            } else {
                x.order.to_string()
            }),
            Cell::num(x.freq_hz, 3),
            Cell::num(x.amplitude, 3),
            Cell::num(x.power / total, 3),
            Cell::num(x.cumulative_share, 4),
        ]);
    }
    let d = &run.design;
    let pc = &run.paper_case;
    let mut g = Table::new([
        "Design",
        "k_p",
        "k_i (1/s)",
        "k_d (s)",
        "max Re λ (rad/s)",
        "‖W_S S‖∞ ≤",
        "‖W_T T‖∞ ≤",
        "OK",
    ])
    .caption("PID gains of eq. (14) and their certified figures of merit (23)–(25); OK: both norms certified ≤ 1 − 10⁻⁹");
    let mut add = |name: &str, chk: &ehvs::design::check::DesignCheck| {
        g = g.clone().row(vec![
            Cell::text(name),
            Cell::num(chk.gains.kp, 8),
            Cell::num(chk.gains.ki, 9),
            Cell::num(chk.gains.kd, 4),
            Cell::num(chk.max_pole_re, 9),
            Cell::num(norm_ub(chk.ws_s), 10),
            Cell::num(norm_ub(chk.wt_t), 10),
            Cell::text(if chk.feasible { "yes" } else { "no" }),
        ]);
    };
    add("paper's, on P_n", &pc.paper_gains);
    add("tuned, P_n, 1 Hz", &pc.tuning.check);
    add(
        &format!("tuned, nominal, {} Hz (§5)", d.cutoff_hz()),
        &d.tuning.check,
    );
    let ws = d.weights.ws();
    let wt = d.weights.wt();
    let poles: Vec<String> = d
        .tuning
        .check
        .poles
        .iter()
        .map(|p| {
            if p.im.abs() > 0.0 {
                format!("{} ± {}j", format_sig(p.re, 6), format_sig(p.im.abs(), 6))
            } else {
                format_sig(p.re, 6)
            }
        })
        .collect();
    let mut poles_dedup = poles.clone();
    poles_dedup.dedup();
    Section::new("Paper §4: feedback controller")
        .paragraph(format!(
            "The sine 4.8 + 4.8 sin(0.8πt − π/2) L/min for 30 s through Φ̂⁻¹ into the rig; the amplitude spectrum of the compensation error r − y (Figure 12). Rule for the cutoff (ehvs::design::cutoff): take the harmonics of the {} Hz fundamental, keep the first ones that hold {:.0} % of their power, and pick the simplest number between the last kept harmonic and the next: f_c = {} Hz (interval {:.2}–{:.2} Hz).",
            c.fundamental_hz,
            100.0 * c.power_share,
            c.cutoff_hz,
            c.interval_hz.0,
            c.interval_hz.1
        ))
        .figure("fig12")
        .table(h)
        .paragraph(format!(
            "{}Weights (19)–(20) with ωc = 2π·{} rad/s and the paper's bounds M₁ = 0.6, N₁ = 0.01, M₂ = 0.5, N₂ = 0.01: W_S(s) = ({}) / ({}), W_T(s) = ({}) / ({}), coefficients highest power first.",
            cutoff_story(d),
            d.cutoff_hz(),
            fmt_coeffs(ws.num().coeffs()),
            fmt_coeffs(ws.den().coeffs()),
            fmt_coeffs(wt.num().coeffs()),
            fmt_coeffs(wt.den().coeffs())
        ))
        .paragraph(format!(
            "PID tuning: minimise max Re λ of the closed loop (23) subject to (24)–(25), by CNT-PSO (Deb's feasibility rules) and a boundary refinement, then certify both norms with a certified H∞ computation at 1 − 10⁻⁹. On this run's nominal model: {} evaluations, swarm stopped by {:?}; closed-loop poles {}.",
            d.tuning.evaluations,
            d.tuning.swarm.stop_reason,
            poles_dedup.join(", ")
        ))
        .table(g)
        .figure("fig13")
        .paragraph(model_set_story(run))
        .table(model_set_table(run))
}

/// The §5 controller on every identified model, continuous and sampled.
fn model_set_table(run: &DemoRun) -> Table {
    let m = &run.model_set;
    let mut t = Table::new([
        "Model",
        "‖W_S S‖∞ ≤",
        "‖W_T T‖∞ ≤",
        "‖W_S S_d‖ ≤",
        "‖W_T T_d‖ ≤",
        "max Re λ (rad/s)",
        "|z|max",
        "OK",
    ])
    .caption(format!(
        "The §5 PID on every identified model: continuous (24)–(25), and sampled at T = {} s (the discrete PID on the zero-order-hold plant, 0 < ω < π/T); certified upper bounds; OK: all four ≤ 1 − 10⁻⁹",
        m.ts_s
    ));
    let sup = |b: Option<ehvs::lti::sampled::SupBound>| b.map_or(f64::INFINITY, |b| b.upper_bound);
    for x in &m.certificate.models {
        let c = &x.continuous;
        let (sws, swt, z) = x
            .sampled
            .as_ref()
            .map_or((f64::INFINITY, f64::INFINITY, f64::INFINITY), |s| {
                (sup(s.ws_s), sup(s.wt_t), s.stability.max_pole_abs)
            });
        let ok = x.ws_upper_bound <= m.certificate.limit && x.wt_upper_bound <= m.certificate.limit;
        t = t.row(vec![
            Cell::text(if x.index == 0 {
                "nominal".to_owned()
            } else {
                format!("repetition {}", x.index)
            }),
            Cell::num(norm_ub(c.ws_s), 6),
            Cell::num(norm_ub(c.wt_t), 6),
            Cell::num(sws, 6),
            Cell::num(swt, 6),
            Cell::num(c.max_pole_re, 6),
            Cell::num(z, 6),
            Cell::text(if ok { "yes" } else { "no" }),
        ]);
    }
    t
}

/// What the model-set table says, and the ways out when it fails.
fn model_set_story(run: &DemoRun) -> String {
    let m = &run.model_set;
    let c = &m.certificate;
    let head = format!(
        "The PID of §5 was tuned on the nominal model in continuous time, as the paper does. On the loop that runs (sampled at T = {} s) and on every model identified in §3 its worst certified norms are ‖W_S S‖ ≤ {} and ‖W_T T‖ ≤ {}",
        m.ts_s,
        format_sig(c.worst_ws_upper_bound, 6),
        format_sig(c.worst_wt_upper_bound, 6)
    );
    let Some(d) = &m.diagnosis else {
        return format!("{head}: certified on all of them.");
    };
    let mut ways = Vec::new();
    if let Some(t) = d.sample_time.as_ref().and_then(|t| t.ts_s) {
        ways.push(format!(
            "a sample time of {t} s (ehvs design pid --robust --ts {t})"
        ));
    }
    if let Some(w) = &d.ws_scale {
        ways.push(format!(
            "W_S scaled by {} (M₁ = {} instead of 0.6)",
            format_sig(w.factor, 4),
            format_sig(w.m1, 4)
        ));
    }
    format!(
        "{head}: the spec is not met there. No PID meets it on the whole set at this sample time: the smallest achievable worst norm is γ* ≤ {} (min-max gains, certified). It becomes feasible with {}.",
        format_sig(d.min_max.certificate.gamma_upper_bound, 6),
        if ways.is_empty() {
            "none of the remedies tried".to_owned()
        } else {
            ways.join(", or ")
        }
    )
}

/// How the cutoff used was reached, for Section 4.
fn cutoff_story(d: &super::section4::Design) -> String {
    if d.attempts.len() <= 1 {
        return String::new();
    }
    let tried: Vec<String> = d
        .attempts
        .iter()
        .map(|a| {
            if a.feasible {
                format!("{} Hz: feasible", a.cutoff_hz)
            } else {
                format!(
                    "{} Hz: infeasible, best ‖W_S S‖∞ ≤ {}, ‖W_T T‖∞ ≤ {}",
                    a.cutoff_hz,
                    format_sig(a.ws_s_upper, 6),
                    format_sig(a.wt_t_upper, 6)
                )
            }
        })
        .collect();
    format!(
        "Cutoffs tried for the design (the rule's own first, then the next gaps between harmonics): {}. ",
        tried.join("; ")
    )
}

/// The measured noise share against the linear loop's ‖T_d‖₂.
fn noise_prediction(s: &super::section5::Section5) -> String {
    let measured = s.summary.noise_share;
    match s.predicted_noise_share {
        Some(p) => format!(
            "The linear sampled loop (the discrete PID on the zero-order hold of the design plant, k_v the inverse model's mean slope along the reference) predicts ‖T_d‖₂ = {:.0} %; measured {:.0} %, {:+.0} % off{}.",
            100.0 * p,
            100.0 * measured,
            100.0 * (measured / p - 1.0),
            if (measured / p - 1.0).abs() <= 0.15 {
                ""
            } else {
                ": the valve's local slope along the triangle differs from the inverse model's mean slope k_v, so the loop gain the PID sees varies around the designed one, and the rig's dead zone and sensor are not in the linear model"
            }
        ),
        None => "The linear sampled loop is not stable, so it predicts no noise share.".to_owned(),
    }
}

fn section5(run: &DemoRun) -> Section {
    let s = &run.section5;
    let mut t = Table::new(["Metric", "Cascade (14a)", "Parallel (14b)"])
        .caption("Section 5.1 tracking, 0.01 Hz triangle 0–9.6 L/min, 100 s, same sensor noise");
    let (c, p) = (&s.cascade.metrics, &s.parallel.metrics);
    let rows: [(&str, f64, f64, u8); 8] = [
        (
            "Tracking RMS, measured (L/min)",
            c.tracking_rms_lpm,
            p.tracking_rms_lpm,
            4,
        ),
        (
            "Tracking max, measured (L/min)",
            c.tracking_max_lpm,
            p.tracking_max_lpm,
            4,
        ),
        (
            "Tracking RMS, true flow (L/min)",
            c.true_tracking_rms_lpm.unwrap_or(f64::NAN),
            p.true_tracking_rms_lpm.unwrap_or(f64::NAN),
            4,
        ),
        (
            "Envelope switches",
            c.envelope_switches as f64,
            p.envelope_switches as f64,
            6,
        ),
        (
            "Switches per second (1/s)",
            c.switches_per_s,
            p.switches_per_s,
            4,
        ),
        (
            "Command total variation (V/s)",
            c.control_tv_v_per_s,
            p.control_tv_v_per_s,
            4,
        ),
        (
            "Command power above 1 Hz (V²)",
            c.control_hf_power_v2,
            p.control_hf_power_v2,
            3,
        ),
        (
            "Samples at a limit",
            c.saturated_samples as f64,
            p.saturated_samples as f64,
            6,
        ),
    ];
    for (name, a, b, sig) in rows {
        t = t.row(vec![Cell::text(name), Cell::num(a, sig), Cell::num(b, sig)]);
    }
    let sm = &s.summary;
    Section::new("Paper §5: feedforward plus feedback control")
        .paragraph(format!(
            "The tuned PID (k_p = {:.6}, k_i = {:.6} 1/s, k_d = {:.3e} s, discretised by the core crate: Tustin integral, filtered backward-Euler derivative, anti-windup at the ±10 V limits) with the identified Φ̂⁻¹, in cascade (v = Φ̂⁻¹[K e], Figure 14a) and in parallel (v = Φ̂⁻¹[y_d] + k_v·K e, Figure 14b), on the paper's triangle. In cascade the inverse model's input is the noisy PID output, so its envelope branch flips with the noise and the valve command chatters between the envelopes; in parallel Φ̂⁻¹ sees only y_d.",
            s.gains.kp, s.gains.ki, s.gains.kd
        ))
        .figure("fig15")
        .figure("fig16")
        .table(t)
        .paragraph("How large the cascade's chatter is depends on the inverse model: a switch of the envelope at an unchanged input moves v by the difference of the two envelopes there, while the part of the loop width held by the play operators does not move at a one-sample reversal. Figure S15 repeats both runs with the rig's built-in inverse model, fitted on noise-free data, whose play thresholds are near zero like the paper's.")
        .figure("figS15")
        .paragraph(format!(
            "Cascade/parallel: {:.0}× the envelope switches, {:.1}× the command total variation, {:.1}× the command power above 1 Hz.",
            sm.chatter.switch_ratio, sm.chatter.tv_ratio, sm.chatter.hf_power_ratio
        ))
        .paragraph(format!(
            "How often the cascade switches also depends on how the PID's integral is discretised. The trapezoid used here (Tustin, as NI's LabVIEW PID VIs of the paper's rig) passes the noise to the PID output's increments as b_i(n(k) + n(k−1)), whose sign changes on only about a third of the samples; the parallel command's own variation (the feedforward ramp) is a floor of the total-variation ratio. With a backward-Euler integral, the same runs give {} against {} switches (cascade/parallel): {:.0}× the switches, {:.1}× the total variation, {:.0}× the power above 1 Hz.",
            s.euler_cascade.metrics.envelope_switches,
            s.euler_parallel.metrics.envelope_switches,
            sm.euler_chatter.switch_ratio,
            sm.euler_chatter.tv_ratio,
            sm.euler_chatter.hf_power_ratio
        ))
        .paragraph(format!(
            "Robustness of the parallel structure (Section 5.2): a 1 V step disturbance d(t) at the valve input from t = 10 s (Figure 17a): its effect on the true flow (against the undisturbed run with the same sensor noise) peaks at {:.3} L/min and is {}. Gaussian white noise n(t) on the measured flow from t = 10 s, RMS {:.3} L/min (the paper prints no σ) (Figure 17b): true-flow RMS error after 10 s {:.4} L/min against {:.4} L/min in the noise-free run; of n's RMS, {:.0} % reaches the true flow in all, {:.0} % of its part above the {} Hz cutoff. {}",
            sm.step_peak_err_lpm,
            sm.step_recovery_s.map_or_else(|| "not back within 2 % of the span by the end of the run".to_owned(), |t| format!("within 2 % of the span ({:.3} L/min) for good {t:.1} s after the step", sm.recovery_band_lpm)),
            sm.noise_rms_lpm,
            sm.noise_true_rms_after_lpm,
            sm.tracking_true_rms_after_lpm,
            100.0 * sm.noise_share,
            100.0 * sm.noise_share_above_cutoff,
            s.cutoff_hz,
            noise_prediction(s)
        ))
        .figure("fig17a")
        .figure("fig17b")
}

fn convergence_section(run: &DemoRun) -> Section {
    Section::new("Optimiser convergence")
        .paragraph(format!(
            "The three CNT-PSO searches of the procedure (the paper shows none of them). Seeds: inverse fit {}, dynamics fits {} + i, PID tuning {} (nominal) and {} (P_n).",
            run.seeds.hysteresis_fit, run.seeds.dynamics_fit, run.seeds.pid_tuning, run.seeds.pid_tuning_paper
        ))
        .figure("figC1")
        .figure("figC2")
        .figure("figC3")
}

/// "To go on with your own valve": the CLI steps of the procedure on this
/// report's files, into a new folder, with this run's seeds; one argument
/// per line so that no line overflows.
fn own_valve_section(run: &DemoRun) -> Section {
    let sd = &run.seeds;
    let prbs: Vec<String> = (0..run.section3.y_lpm.len())
        .map(|i| format!("    data/section3_prbs{:02}.csv \\", i + 1))
        .collect();
    let hyst_budget = run.budget.hysteresis.map_or_else(String::new, |h| {
        format!(
            " \\\n    --runs {} --iterations {} --swarm {}",
            h.runs, h.max_iterations, h.swarm
        )
    });
    let steps = format!(
        "mkdir my_valve\n\
         ehvs identify hysteresis --data data/section2_triangle.csv \\\n    --seed {}{} \\\n    --out my_valve/inverse.toml\n\
         ehvs identify dynamics --data \\\n{}\n    --seed {} --out my_valve/plant.toml\n\
         ehvs design cutoff --data data/section4_sine.csv\n\
         ehvs design pid --plant my_valve/plant.toml --cutoff-hz {} \\\n    --seed {} --out my_valve/pid.toml\n\
         ehvs simulate --structure parallel --rig rig.toml \\\n    --inverse my_valve/inverse.toml --pid my_valve/pid.toml \\\n    --out my_valve/parallel.csv",
        sd.hysteresis_fit,
        hyst_budget,
        prbs.join("\n"),
        sd.dynamics_fit,
        format_sig(run.design.cutoff_hz(), 3),
        sd.pid_tuning,
    );
    let experiments = format!(
        "ehvs signal triangle --out my_valve/tri.csv\n\
         ehvs experiment --signal my_valve/tri.csv --rig rig.toml \\\n    --seed {} --out my_valve/tri_run.csv\n\
         ehvs signal prbs --out my_valve/prbs.csv\n\
         ehvs experiment --signal my_valve/prbs.csv --rig rig.toml \\\n    --inverse inverse.toml --seed {} --out my_valve/prbs01.csv",
        sd.triangle_rig, sd.prbs_rig[0],
    );
    Section::new("To go on with your own valve")
        .paragraph(
            "The procedure of this report as ehvs commands, run inside this folder. They are a template: \
             they read this run's data files and use this run's seeds (inverse fit, dynamics fits, PID tuning), \
             and write into a new folder, my_valve/, so that the report's own inverse.toml, plant.toml and \
             pid.toml stay as they are. They are not guaranteed to reproduce those files exactly (the demo's \
             fits run inside one process with budgets the command line does not all expose); compare them \
             with the report's files. For your own valve, replace the data/ files by your measurements, in \
             the same columns (the Files section lists them).",
        )
        .code(steps)
        .paragraph(
            "The experiments themselves run again with ehvs experiment and this run's rig seeds; \
             the first writes data/section2_triangle.csv again byte for byte, the second the t, r \
             and y of data/section3_prbs01.csv (with the command v beside them):",
        )
        .code(experiments)
        .paragraph(
            "On a real valve, ehvs run drives it over Modbus TCP with my_valve/inverse.toml and \
             my_valve/pid.toml. The device profiles (ehvs native, WAGO 750-352, Advantech ADAM-6024) are in \
             crates/ehvs-runtime/profiles/ of the ehvs sources, the register map in \
             crates/ehvs-runtime/REGISTERS.md.",
        )
}

fn files_section(run: &DemoRun) -> Section {
    let mut items: Vec<String> = vec![
        "index.html: this report (self-contained, no script, no network access); one SVG per figure beside it".to_owned(),
        "results.json: every number of this report, the master seed and every stage seed".to_owned(),
        "inverse.toml: the identified inverse model (ehvs simulate --inverse, ehvs run)".to_owned(),
        "plant.toml: the nominal model and every candidate with its objective (ehvs design pid --plant)".to_owned(),
        "pid.toml: the tuned PID gains used in Section 5 (ehvs simulate --pid, ehvs run)".to_owned(),
        "rig.toml: the virtual rig used (ehvs simulate --rig, ehvs rig-server)".to_owned(),
    ];
    items.extend(
        files::csv_descriptions(run)
            .into_iter()
            .map(|(name, what)| format!("{name}: {what}")),
    );
    Section::new("Files")
        .list(items)
        .paragraph("The commands that rerun every step on these files, or on your own valve's, are in \"To go on with your own valve\" near the top.")
}

/// A swarm plan in numbers: runs × particles × iteration cap (stall), and
/// its Nelder–Mead polish if it has one.
fn plan_text(p: &ehvs::optim::Plan<ehvs::optim::CntPso>) -> String {
    let stall = p.rules().stall().map_or(0, |(n, _)| n);
    let mut t = format!(
        "{} run{} × {} particles × ≤ {} iterations (stall {})",
        p.runs(),
        if p.runs() == 1 { "" } else { "s" },
        p.solver().swarm_size(),
        p.rules().max_iterations(),
        stall
    );
    if let Some(pol) = p.polish() {
        t.push_str(&format!(
            ", then {} × ≤ {} Nelder–Mead",
            pol.runs(),
            pol.solver().max_iter()
        ));
    }
    t
}

fn run_section(run: &DemoRun) -> Section {
    let b = &run.budget;
    let mut budget = Table::new(["Setting", "Value"]).caption(if run.options.quick {
        "Budget (--quick)"
    } else {
        "Budget (full)"
    });
    let hyst = b.hysteresis.map_or_else(
        || plan_text(&ehvs::ident::HysteresisFit::default_search()),
        |h| {
            format!(
                "{} run × {} particles × ≤ {} iterations (stall {}), then {} × ≤ {} Nelder–Mead",
                h.runs, h.swarm, h.max_iterations, h.stall, h.polish_restarts, h.polish_max_iter
            )
        },
    );
    let tuning = ehvs::design::tuning::TuningOptions::default();
    for (k, v) in [
        ("PRBS repetitions", b.prbs_repetitions.to_string()),
        ("inverse-model fit (6)", hyst),
        (
            "dynamics fits (12)",
            format!(
                "{}, then the fit's own Nelder–Mead polish of the best",
                plan_text(&ehvs::ident::DynamicsFit::default_search())
            ),
        ),
        (
            "PID tuning (23)–(25)",
            format!(
                "{}, then the boundary refinement",
                plan_text(&tuning.search)
            ),
        ),
    ] {
        budget = budget.row(vec![Cell::text(k), Cell::text(v)]);
    }
    let sd = &run.seeds;
    let mut seeds = Table::new(["Stage", "Seed"]).caption(format!(
        "Seeds: seed(master, s) = splitmix64(master XOR splitmix64(s)), master = {}",
        sd.master
    ));
    let prbs: Vec<String> = sd.prbs_rig.iter().map(u64::to_string).collect();
    for (k, v) in [
        (
            "triangle experiment, rig (s = 1)",
            sd.triangle_rig.to_string(),
        ),
        (
            "inverse fit, CNT-PSO (s = 2)",
            sd.hysteresis_fit.to_string(),
        ),
        (
            "compensation check, rig (s = 3)",
            sd.compensation_rig.to_string(),
        ),
        ("PRBS repetition i, rig (s = 100 + i)", prbs.join(", ")),
        (
            "dynamics fits, CNT-PSO (s = 4; + i)",
            sd.dynamics_fit.to_string(),
        ),
        ("validation, rig (s = 5)", sd.validation_rig.to_string()),
        ("sine experiment, rig (s = 6)", sd.sine_rig.to_string()),
        ("PID tuning, nominal (s = 7)", sd.pid_tuning.to_string()),
        ("PID tuning, P_n (s = 8)", sd.pid_tuning_paper.to_string()),
        ("Section 5 runs, rig (s = 9)", sd.section5_rig.to_string()),
    ] {
        seeds = seeds.row(vec![Cell::text(k), Cell::text(v)]);
    }
    let mut times = Table::new(["Stage", "Wall-clock (s)"])
        .caption("Wall-clock times of this run (machine-dependent; stages side by side overlap)");
    for st in Stage::ALL {
        if let Some(t) = run.timings.iter().find(|t| t.stage == st) {
            times = times.row(vec![
                Cell::text(st.label()),
                Cell::num(t.elapsed.as_secs_f64(), 3),
            ]);
        }
    }
    times = times.row(vec![
        Cell::text("total computation"),
        Cell::num(run.total.as_secs_f64(), 3),
    ]);
    Section::new("Run").table(budget).table(seeds).table(times)
}
