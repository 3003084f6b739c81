//! Every figure of the report, built from a [`DemoRun`] as data (no
//! drawing here: [`ehvs_report::render_svg`] draws them).
//!
//! Ids follow the paper's figure numbers (`fig03` … `fig17b`); `figS15`
//! is a supplement to Figures 15–16 (both structures with the rig's
//! built-in inverse model), and `figC1`–`figC3` are the optimisers'
//! convergence histories, which the paper does not show.

use super::DemoRun;
use super::section4::paper_plant;
use ehvs::sim::Run;
use ehvs_report::{Figure, Panel, Series, color};

/// Every figure id, in report order.
pub const IDS: [&str; 17] = [
    "fig03", "fig05", "fig06", "fig07", "fig08", "fig09", "fig10", "fig12", "fig13", "fig15",
    "fig16", "figS15", "fig17a", "fig17b", "figC1", "figC2", "figC3",
];

/// Every figure, in [`IDS`] order.
#[must_use]
pub fn all(run: &DemoRun) -> Vec<Figure> {
    vec![
        fig03(run),
        fig05(run),
        fig06(run),
        fig07(run),
        fig08(run),
        fig09(run),
        fig10(run),
        fig12(run),
        fig13(run),
        fig15(run),
        fig16(run),
        fig_s15(run),
        fig17a(run),
        fig17b(run),
        fig_c1(run),
        fig_c2(run),
        fig_c3(run),
    ]
}

const TIME: &str = "Time t (s)";

/// The swarm size of a run, read off its history: iteration 0 evaluates
/// the initial swarm once.
fn particles(history: &[ehvs::optim::Progress]) -> u64 {
    history.first().map_or(0, |p| p.evaluations)
}

fn fig03(run: &DemoRun) -> Figure {
    let s = &run.section2;
    Figure::new("fig03", "Figure 3. Input–output relationship of the valve")
        .caption(format!(
            "Valve voltage v(k), a 0.01 Hz triangle 0–7.5 V over 100 s at T = 0.1 s, against the measured flow y_hyste(k) of the virtual rig ({} samples, rig seed {}): asymmetric hysteresis with a dead zone and flow saturation.",
            s.v_v.len(),
            s.rig_seed
        ))
        .x_label("Valve voltage v (V)")
        .panel(Panel::new("Measured flow y_hyste (L/min)").series(Series::points("measured y_hyste(k)", s.v_v.clone(), s.y_lpm.clone())))
}

fn fig05(run: &DemoRun) -> Figure {
    let s = &run.section2;
    let c = &s.paper_preset;
    Figure::new("fig05", "Figure 5. Identified inverse model against the measured nonlinearity")
        .caption(format!(
            "Measured (y_hyste, v) and the identified inverse loop Φ̂⁻¹[y_hyste](k) from the eq. (6) fit (mean |v − Φ̂⁻¹[y]| = {:.3} V). Dashed: the paper's printed parameters (7)–(10) on the same input; they reach +10 V at y = {:.2} L/min and leave the atanh domain at {:.2} L/min, so they sit at a clamp for {} of these {} samples.",
            s.fit.mean_abs_err_v,
            c.range_exit_rising_lpm.unwrap_or(f64::NAN),
            c.domain_exit_rising_lpm.unwrap_or(f64::NAN),
            s.paper_model_stats.saturated,
            s.paper_model_stats.samples
        ))
        .x_label("Flow y_hyste (L/min)")
        .panel(
            Panel::new("Valve voltage (V)")
                .series(Series::points("measured v(k)", s.y_lpm.clone(), s.v_v.clone()).color(color::GREY))
                .series(Series::line("identified Φ̂⁻¹[y_hyste](k)", s.y_lpm.clone(), s.fit.model_v.clone()).width(1))
                .series(
                    Series::line("paper's (7)–(10)", s.y_lpm.clone(), s.paper_model_v.clone())
                        .color(color::RED)
                        .dashed()
                        .width(1),
                ),
        )
}

fn fig06(run: &DemoRun) -> Figure {
    let r = &run.compensation.run;
    let m = &r.metrics;
    let lo = 0.0;
    let hi = r.run.y_d_lpm.iter().copied().fold(0.0, f64::max);
    Figure::new("fig06", "Figure 6. Feedforward compensation Φ*∘Φ̂⁻¹")
        .caption(format!(
            "The 0.01 Hz, 0–9.6 L/min triangle r(k) through the identified Φ̂⁻¹ into the rig, feedforward only: measured output against r. RMS |r − y| = {:.3} L/min, largest {:.3} L/min (dynamics lag and sensor noise included).",
            m.tracking_rms_lpm, m.tracking_max_lpm
        ))
        .x_label("Reference r (L/min)")
        .panel(
            Panel::new("Output Φ*∘Φ̂⁻¹[r] (L/min)")
                .series(Series::points("measured y(k)", r.run.y_d_lpm.clone(), r.run.y_lpm.clone()))
                .series(Series::line("ideal y = r", vec![lo, hi], vec![lo, hi]).color(color::BLACK).dashed().width(1)),
        )
}

fn fig07(run: &DemoRun) -> Figure {
    let s = &run.section3;
    let i = s.ident.nominal_index();
    Figure::new("fig07", "Figure 7. PRBS excitation of the compensated valve")
        .caption(format!(
            "PRBS r(t) ({}-bit register, {} ± {} L/min, one bit per sample) into Φ* ∘ Φ̂⁻¹ and the measured output y_dyna(t): repetition {} of {} (the nominal model's record, rig seed {}).",
            s.prbs_register_bits,
            s.prbs_offset_lpm,
            s.prbs_amplitude_lpm,
            i + 1,
            s.y_lpm.len(),
            s.rig_seeds[i]
        ))
        .x_label(TIME)
        .panel(
            Panel::new("Flow (L/min)")
                .series(Series::step("r(t)", s.t_s.clone(), s.r_lpm.clone()).color(color::GREY).width(1))
                .series(Series::line("y_dyna(t)", s.t_s.clone(), s.y_lpm[i].clone()).width(1)),
        )
}

fn fig08(run: &DemoRun) -> Figure {
    let id = &run.section3.ident;
    let n = id.candidates.len();
    let k = id.nominal_index();
    let mut mag = Panel::new("Magnitude (dB)").title("(a) magnitude");
    let mut phase = Panel::new("Phase (°)").title("(b) phase");
    let label = format!("identified models ({n})");
    let grey = |x: &[f64], y: Vec<f64>| {
        Series::line(label.clone(), x.to_vec(), y)
            .color(color::GREY)
            .width(1)
    };
    for (i, b) in id.bode.iter().enumerate() {
        if i == k {
            continue;
        }
        mag = mag.series(grey(&b.w_rad_s, b.mag_db.clone()));
        phase = phase.series(grey(&b.w_rad_s, b.phase_deg.clone()));
    }
    let nb = &id.bode[k];
    let pn = &run.section3.paper_bode;
    // The paper's P_n (dashed) and this run's nominal (red) on a panel.
    let references = |panel: Panel, paper: &[f64], nominal: &[f64]| {
        panel
            .series(paper_series(&pn.w_rad_s, paper.to_vec()))
            .series(
                Series::line(
                    "nominal P_n (this run)",
                    nb.w_rad_s.clone(),
                    nominal.to_vec(),
                )
                .color(color::RED),
            )
    };
    mag = references(mag, &pn.mag_db, &nb.mag_db);
    phase = references(phase, &pn.phase_deg, &nb.phase_deg);
    let nominal = &id.candidates[k].plant;
    let rel = |p: &ehvs::lti::Tf| -> Vec<f64> {
        nb.w_rad_s
            .iter()
            .map(|&w| {
                let n = nominal.freq_response(w);
                100.0 * (p.freq_response(w) - n).norm() / n.norm()
            })
            .collect()
    };
    let mut dev = Panel::new("|P − P_n|/|P_n| (%)")
        .title("(c) distance from the nominal")
        .y_log();
    for (i, c) in id.candidates.iter().enumerate() {
        if i != k {
            dev = dev.series(grey(&nb.w_rad_s, rel(&c.plant)));
        }
    }
    dev = dev.series(paper_series(&nb.w_rad_s, rel(&paper_plant())));
    Figure::new("fig08", "Figure 8. Bode diagrams of the identified models")
        .caption(format!(
            "The {n} models of eq. (11) fitted by eq. (12), one per PRBS repetition (grey), and the nominal one (red, repetition {}): the smallest worst-case relative distance to the others over {:.3}–{:.1} rad/s ({:.2} %). The repetitions differ only in their sensor noise, so (a) and (b) overlay; (c) shows their spread. Dashed: the paper's P_n.",
            k + 1,
            id.selection.band_rad_s.0,
            id.selection.band_rad_s.1,
            100.0 * id.selection.worst_distance[k]
        ))
        .x_label("Frequency ω (rad/s)")
        .x_log()
        .panel(mag)
        .panel(phase)
        .panel(dev)
}

/// The paper's P_n in Figure 8: thin, black, dashed.
fn paper_series(w_rad_s: &[f64], y: Vec<f64>) -> Series {
    Series::line("P_n of eq. (13)", w_rad_s.to_vec(), y)
        .color(color::BLACK)
        .dashed()
        .width(1)
}

fn fig09(run: &DemoRun) -> Figure {
    let s = &run.section3;
    let nom = s.ident.nominal();
    let i = s.ident.nominal_index();
    Figure::new("fig09", "Figure 9. Nominal model against its record")
        .caption(format!(
            "Measured y_dyna(t) and the output y_nomi(t) of the nominal model driven by the same PRBS (ZOH simulation, {} initial state): mean |y − y_nomi| = {:.4} L/min.",
            nom.initial_state.name(),
            nom.mean_abs_err_lpm
        ))
        .x_label(TIME)
        .panel(
            Panel::new("Flow (L/min)")
                .series(Series::line("y_dyna(t)", s.t_s.clone(), s.y_lpm[i].clone()).width(1))
                .series(Series::line("y_nomi(t)", s.t_s.clone(), nom.model_y.clone()).color(color::RED).dashed()),
        )
}

fn fig10(run: &DemoRun) -> Figure {
    let v = &run.validation;
    Figure::new("fig10", "Figure 10. Validation of the nominal model")
        .caption(format!(
            "r(t) = 4.8 + 4 sin(0.4πt − π/2) L/min into Φ* ∘ Φ̂⁻¹ for 40 s, measured y_dyna(t) against the nominal model's y_nomi(t): fit {:.1} %, RMS error {:.3} L/min, largest {:.3} L/min.",
            v.metrics.fit_percent, v.rms_err_lpm, v.metrics.max_abs_err
        ))
        .x_label(TIME)
        .panel(
            Panel::new("Flow (L/min)")
                .series(Series::line("r(t)", v.t_s.clone(), v.r_lpm.clone()).color(color::GREY).width(1))
                .series(Series::line("y_dyna(t)", v.t_s.clone(), v.y_lpm.clone()).width(1))
                .series(Series::line("y_nomi(t)", v.t_s.clone(), v.y_model_lpm.clone()).color(color::RED).dashed()),
        )
}

fn fig12(run: &DemoRun) -> Figure {
    let s = &run.spectrum;
    let c = &s.cutoff;
    let f: Vec<f64> = s.spectrum.freq_hz[1..].to_vec();
    let a: Vec<f64> = s.spectrum.amplitude[1..].to_vec();
    let peak = a.iter().copied().fold(0.0, f64::max).max(1e-12);
    let (lo, hi) = (peak * 1e-4, peak * 2.0);
    let dom = &c.harmonics[..c.dominant];
    let used = run.design.cutoff_hz();
    let mut panel = Panel::new("Amplitude |E(f)| (L/min)")
        .y_log()
        .y_range(lo, hi)
        .series(Series::stem("|E(f)|", f, a))
        .series(
            Series::points(
                "dominant harmonics",
                dom.iter().map(|h| h.freq_hz).collect(),
                dom.iter().map(|h| h.amplitude).collect(),
            )
            .color(color::ORANGE)
            .width(3),
        )
        .series(
            Series::line(
                format!("rule's f_c = {} Hz", c.cutoff_hz),
                vec![c.cutoff_hz; 2],
                vec![lo, hi],
            )
            .color(color::RED)
            .dashed()
            .width(1),
        );
    if (used - c.cutoff_hz).abs() > 1e-12 {
        panel = panel.series(
            Series::line(format!("f_c used = {used} Hz"), vec![used; 2], vec![lo, hi])
                .color(color::BLACK)
                .dashed()
                .width(1),
        );
    }
    Figure::new("fig12", "Figure 12. Amplitude spectrum of the compensation error")
        .caption(format!(
            "Single-sided FFT amplitude of r(t) − y(t) for r(t) = 4.8 + 4.8 sin(0.8πt − π/2) L/min, 30 s at 0.1 s (DC bin not drawn). The rule keeps the first harmonics of {} Hz that hold {:.0} % of the harmonic power (here {}, circled, {:.1} %) and puts the cutoff at the simplest number between the last of them and the next harmonic: f_c = {} Hz.{}",
            c.fundamental_hz,
            100.0 * c.power_share,
            c.dominant,
            100.0 * c.dominant_share,
            c.cutoff_hz,
            if (used - c.cutoff_hz).abs() > 1e-12 {
                format!(" The tuning finds no gains that meet (24)–(25) with that cutoff on this plant; the design uses the next gap between harmonics, {used} Hz (see Section 4).")
            } else {
                String::new()
            }
        ))
        .x_label("Frequency f (Hz)")
        .x_log()
        .panel(panel)
}

fn fig13(run: &DemoRun) -> Figure {
    let d = &run.design;
    let sh = &d.shapes;
    let ck = &d.tuning.check;
    let wc = d.weights.cutoff_rad_s();
    let (lo, hi) = (1e-5, 1e2);
    let norm = |n: Option<ehvs::design::check::NormAt>| n.map_or(f64::INFINITY, |n| n.upper_bound);
    Figure::new("fig13", "Figure 13. Sensitivity and complementary sensitivity")
        .caption(format!(
            "|S(jω)| and |T(jω)| of the tuned PID (k_p = {:.6}, k_i = {:.5} 1/s, k_d = {:.3e} s) on this run's nominal model, against the bounds 1/|W_S| and 1/|W_T| (dashed) of eqs. (19)–(20) with ωc = 2π·{} rad/s (thin grey dashed vertical line). Certified ‖W_S S‖∞ ≤ {:.10}, ‖W_T T‖∞ ≤ {:.10}.",
            d.tuning.gains.kp,
            d.tuning.gains.ki,
            d.tuning.gains.kd,
            d.weights.cutoff_hz(),
            norm(ck.ws_s),
            norm(ck.wt_t)
        ))
        .x_label("Frequency ω (rad/s)")
        .x_log()
        .panel(
            Panel::new("Magnitude (absolute)")
                .y_log()
                .y_range(lo, hi)
                .series(Series::line("|S|", sh.w_rad_s.clone(), sh.s_abs.clone()))
                .series(Series::line("|T|", sh.w_rad_s.clone(), sh.t_abs.clone()).color(color::GREEN))
                .series(Series::line("1/|W_S|", sh.w_rad_s.clone(), sh.inv_ws_abs.clone()).dashed())
                .series(Series::line("1/|W_T|", sh.w_rad_s.clone(), sh.inv_wt_abs.clone()).color(color::GREEN).dashed())
                .series(Series::line("ωc", vec![wc, wc], vec![lo, hi]).color(color::GREY).dashed().width(1)),
        )
}

/// The y range of the valve-command panels of Figures 15 and 16, shared so
/// that their chatter compares at a glance.
fn command_range(run: &DemoRun) -> (f64, f64) {
    let s = &run.section5;
    let (lo, hi) = s
        .cascade
        .run
        .v_v
        .iter()
        .chain(&s.parallel.run.v_v)
        .chain(&s.builtin_cascade.run.v_v)
        .chain(&s.builtin_parallel.run.v_v)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let pad = 0.05 * (hi - lo).max(0.1);
    ((lo - pad).floor(), (hi + pad).ceil())
}

/// The flow range of every Section 5 tracking panel, L/min.
const FLOW_RANGE: (f64, f64) = (-1.0, 11.0);

fn tracking_panel(title: &str, r: &Run) -> Panel {
    Panel::new("Flow (L/min)")
        .title(title)
        .y_range(FLOW_RANGE.0, FLOW_RANGE.1)
        .series(Series::line("y(t) measured", r.t_s.clone(), r.y_lpm.clone()).width(1))
        .series(
            Series::line("y_d(t)", r.t_s.clone(), r.y_d_lpm.clone())
                .color(color::RED)
                .dashed(),
        )
}

/// The range of the tracking-error panels of Figures 15 and 16.
fn error_range(run: &DemoRun) -> (f64, f64) {
    let s = &run.section5;
    let m = [&s.cascade.run, &s.parallel.run]
        .iter()
        .flat_map(|r| r.y_d_lpm.iter().zip(&r.y_lpm).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max);
    let m = (m * 1.1).max(0.05);
    (-m, m)
}

fn error_panel(title: &str, r: &Run, range: (f64, f64)) -> Panel {
    let e = |y: &[f64]| -> Vec<f64> { r.y_d_lpm.iter().zip(y).map(|(a, b)| a - b).collect() };
    Panel::new("Error (L/min)")
        .title(title)
        .y_range(range.0, range.1)
        .series(
            Series::line("y_d − y measured", r.t_s.clone(), e(&r.y_lpm))
                .color(color::GREY)
                .width(1),
        )
        .series(Series::line("y_d − y true", r.t_s.clone(), e(&r.y_true_lpm)).width(1))
}

fn fig15(run: &DemoRun) -> Figure {
    let s = &run.section5.cascade;
    let m = &s.metrics;
    let (lo, hi) = command_range(run);
    Figure::new("fig15", "Figure 15. Cascade structure (Figure 14a)")
        .caption(format!(
            "v = Φ̂⁻¹[u], u = K e, on the 0.01 Hz, 0–9.6 L/min triangle with sensor noise σ = {} L/min: (a) the inverse model's output, which is the valve command; (b) desired and measured flow; (c) tracking error against the measured and the true flow. {} envelope switches ({:.2} per s), command total variation {:.2} V/s, tracking RMS {:.3} L/min.",
            run.rig.sensor.noise_std_lpm, m.envelope_switches, m.switches_per_s, m.control_tv_v_per_s, m.tracking_rms_lpm
        ))
        .x_label(TIME)
        .panel(
            Panel::new("Valve command v (V)")
                .title("(a) Φ̂⁻¹[u](t)")
                .y_range(lo, hi)
                .series(Series::line("v(t) = Φ̂⁻¹[u](t)", s.run.t_s.clone(), s.run.v_v.clone()).width(1)),
        )
        .panel(tracking_panel("(b) tracking", &s.run))
        .panel(error_panel("(c) tracking error", &s.run, error_range(run)))
}

fn fig16(run: &DemoRun) -> Figure {
    let s = &run.section5.parallel;
    let m = &s.metrics;
    let (lo, hi) = command_range(run);
    Figure::new("fig16", "Figure 16. Parallel structure (Figure 14b)")
        .caption(format!(
            "v = Φ̂⁻¹[y_d] + k_v·K e (k_v = {:.4} V per L/min, the inverse model's mean slope) on the same triangle and sensor noise: (a) the inverse model's output Φ̂⁻¹[y_d] (dashed) and the valve command v; (b) desired and measured flow; (c) tracking error. Envelope switches: {} (the reversals of y_d), command total variation {:.3} V/s, tracking RMS {:.3} L/min. Same axes as Figure 15.",
            s.kv_v_per_lpm.unwrap_or(f64::NAN), m.envelope_switches, m.control_tv_v_per_s, m.tracking_rms_lpm
        ))
        .x_label(TIME)
        .panel(
            Panel::new("Valve command v (V)")
                .title("(a) Φ̂⁻¹[y_d](t) and v(t)")
                .y_range(lo, hi)
                .series(Series::line("v(t)", s.run.t_s.clone(), s.run.v_v.clone()).width(1))
                .series(Series::line("Φ̂⁻¹[y_d](t)", s.run.t_s.clone(), s.run.u_ff_v.clone()).color(color::ORANGE).dashed()),
        )
        .panel(tracking_panel("(b) tracking", &s.run))
        .panel(error_panel("(c) tracking error", &s.run, error_range(run)))
}

fn fig_s15(run: &DemoRun) -> Figure {
    let s = &run.section5;
    let (c, p) = (&s.builtin_cascade, &s.builtin_parallel);
    let (lo, hi) = command_range(run);
    let b = &s.summary.builtin_chatter;
    Figure::new("figS15", "Supplement to Figures 15–16: the rig's built-in inverse model")
        .caption(format!(
            "Both structures with the same PID and sensor noise, but with the rig's built-in Φ̂⁻¹ (fitted on noise-free data, so its play thresholds are near zero, like the paper's b_q = 0.000403): each envelope switch now moves v by {:.3} V on average (identified model: {:.3} V). Cascade: {} switches, command total variation {:.2} V/s; parallel: {} switch, {:.3} V/s.",
            b.cascade_jump_v,
            s.summary.chatter.cascade_jump_v,
            c.metrics.envelope_switches,
            c.metrics.control_tv_v_per_s,
            p.metrics.envelope_switches,
            p.metrics.control_tv_v_per_s
        ))
        .x_label(TIME)
        .panel(
            Panel::new("Valve command v (V)")
                .title("(a) cascade: v(t) = Φ̂⁻¹[u](t)")
                .y_range(lo, hi)
                .series(Series::line("v(t)", c.run.t_s.clone(), c.run.v_v.clone()).width(1)),
        )
        .panel(
            Panel::new("Valve command v (V)")
                .title("(b) parallel: v(t)")
                .y_range(lo, hi)
                .series(Series::line("v(t)", p.run.t_s.clone(), p.run.v_v.clone()).width(1))
                .series(Series::line("Φ̂⁻¹[y_d](t)", p.run.t_s.clone(), p.run.u_ff_v.clone()).color(color::ORANGE).dashed()),
        )
}

fn robust_flow_panel(r: &Run) -> Panel {
    Panel::new("Flow (L/min)")
        .title("(a) tracking")
        .y_range(FLOW_RANGE.0, FLOW_RANGE.1)
        .series(
            Series::line("y(t) measured", r.t_s.clone(), r.y_lpm.clone())
                .color(color::GREY)
                .width(1),
        )
        .series(Series::line("y(t) true", r.t_s.clone(), r.y_true_lpm.clone()).width(1))
        .series(
            Series::line("y_d(t)", r.t_s.clone(), r.y_d_lpm.clone())
                .color(color::RED)
                .dashed(),
        )
}

/// The tracking error of `r` and the injected signal's own effect on the
/// true flow: `r`'s true flow minus that of the undisturbed run `base`
/// (same seed, so the same sensor noise).
fn robust_error_panel(r: &Run, base: &Run, what: &str) -> Panel {
    let e: Vec<f64> = r
        .y_d_lpm
        .iter()
        .zip(&r.y_true_lpm)
        .map(|(a, b)| a - b)
        .collect();
    let effect: Vec<f64> = r
        .y_true_lpm
        .iter()
        .zip(&base.y_true_lpm)
        .map(|(a, b)| a - b)
        .collect();
    Panel::new("Flow difference (L/min)")
        .title(format!("(b) error and the effect of {what}"))
        .series(
            Series::line("y_d − y true", r.t_s.clone(), e)
                .color(color::GREY)
                .width(1),
        )
        .series(Series::line(format!("effect of {what} on y true"), r.t_s.clone(), effect).width(1))
}

fn fig17a(run: &DemoRun) -> Figure {
    let s = &run.section5.step;
    let r = &s.run;
    let sm = &run.section5.summary;
    let rec = sm.step_recovery_s.map_or_else(
        || "does not return".to_owned(),
        |t| {
            format!(
                "returns within {:.3} L/min (2 % of span) after {t:.1} s",
                sm.recovery_band_lpm
            )
        },
    );
    Figure::new("fig17a", "Figure 17(a). Disturbance rejection, parallel structure")
        .caption(format!(
            "A step d(t) = 1 V added to the valve command at t = 10 s. Its effect on the true flow (the true flow minus that of the undisturbed run with the same sensor noise, panel b) peaks at {:.3} L/min and {rec}.",
            sm.step_peak_err_lpm
        ))
        .x_label(TIME)
        .panel(robust_flow_panel(r))
        .panel(robust_error_panel(r, &run.section5.parallel.run, "d"))
        .panel(Panel::new("Disturbance d (V)").title("(c) injected d(t)").series(Series::step("d(t)", r.t_s.clone(), r.d_v.clone()).color(color::PURPLE)))
}

fn fig17b(run: &DemoRun) -> Figure {
    let s = &run.section5.noise;
    let r = &s.run;
    let sm = &run.section5.summary;
    Figure::new("fig17b", "Figure 17(b). Noise rejection, parallel structure")
        .caption(format!(
            "Gaussian white noise n(t) (RMS {:.3} L/min) added to the measured flow from t = 10 s. Its effect on the true flow (panel b) has RMS {:.3} L/min, {:.0} % of n's; above the {} Hz cutoff only {:.0} %. The true flow's RMS error after 10 s is {:.4} L/min, against {:.4} L/min without n(t).",
            sm.noise_rms_lpm,
            sm.noise_transmitted_rms_lpm,
            100.0 * sm.noise_share,
            run.section5.cutoff_hz,
            100.0 * sm.noise_share_above_cutoff,
            sm.noise_true_rms_after_lpm,
            sm.tracking_true_rms_after_lpm
        ))
        .x_label(TIME)
        .panel(robust_flow_panel(r))
        .panel(robust_error_panel(r, &run.section5.parallel.run, "n"))
        .panel(Panel::new("Noise n (L/min)").title("(c) injected n(t)").series(Series::line("n(t)", r.t_s.clone(), r.n_lpm.clone()).color(color::PURPLE).width(1)))
}

fn fig_c1(run: &DemoRun) -> Figure {
    let fit = &run.section2.fit;
    let mut panel = Panel::new("Best objective L of eq. (6)").y_log();
    let last = |r: &ehvs::ident::hysteresis::SwarmRun| {
        r.history.last().map_or(0.0, |p| p.iteration as f64)
    };
    let end = fit.runs.iter().map(last).fold(1.0_f64, f64::max);
    // Each run's polish dot a little right of the last iteration, in the
    // run's colour, and the x axis wide enough to show them all.
    let step = 0.03 * end;
    for (i, r) in fit.runs.iter().enumerate() {
        let c = [color::BLUE, color::GREEN, color::PURPLE, color::SKY][i % 4];
        let name = if fit.runs.len() == 1 {
            "CNT-PSO best".to_owned()
        } else {
            format!("CNT-PSO run {}", i + 1)
        };
        panel = panel.series(
            Series::line(
                name.clone(),
                r.history.iter().map(|p| p.iteration as f64).collect(),
                r.history.iter().map(|p| p.best_cost).collect(),
            )
            .color(c),
        );
        panel = panel.series(
            Series::points(
                format!("{name} after Nelder–Mead polish"),
                vec![end + step * (i + 1) as f64],
                vec![r.objective],
            )
            .color(c)
            .width(3),
        );
    }
    let x_hi = end + step * (fit.runs.len() + 2) as f64;
    Figure::new("figC1", "Convergence of the inverse-model fit (6)")
        .caption(format!(
            "Best eq. (6) objective per CNT-PSO iteration ({} particles, ring topology, fit seed {}; {} independent run(s), the best kept), and after each run's Nelder–Mead polish (dots in the run's colour, drawn just right of its last iteration): L = {:.4}, {} evaluations in all.",
            particles(fit.runs.first().map_or(&[][..], |r| &r.history)),
            fit.seed,
            fit.runs.len(),
            fit.objective,
            fit.evaluations
        ))
        .x_label("Iteration")
        .x_range(0.0, x_hi)
        .panel(panel)
}

fn fig_c2(run: &DemoRun) -> Figure {
    let id = &run.section3.ident;
    let k = id.nominal_index();
    let mut panel = Panel::new("Best objective L of eq. (12) (L/min)").y_log();
    let curve = |c: &ehvs::ident::DynamicsFitResult| -> (Vec<f64>, Vec<f64>) {
        (
            c.history.iter().map(|p| p.iteration as f64).collect(),
            c.history.iter().map(|p| p.best_cost).collect(),
        )
    };
    for (i, c) in id.candidates.iter().enumerate() {
        if i != k {
            let (x, y) = curve(c);
            panel = panel.series(
                Series::line("other repetitions", x, y)
                    .color(color::GREY)
                    .width(1),
            );
        }
    }
    let (x, y) = curve(&id.candidates[k]);
    panel = panel.series(Series::line("nominal model's fit", x, y).color(color::RED));
    Figure::new("figC2", "Convergence of the dynamics fits (12)")
        .caption(format!(
            "Best eq. (12) objective (β profiled out) per CNT-PSO iteration for each of the {} PRBS repetitions ({} particles; candidate i uses seed {} + i).",
            id.candidates.len(),
            particles(&id.candidates[k].history),
            run.seeds.dynamics_fit
        ))
        .x_label("Iteration")
        .panel(panel)
}

fn fig_c3(run: &DemoRun) -> Figure {
    // Distance of the best feasible max Re λ to the final one, per
    // iteration: the swarm's, then the refinement's after it.
    let curve = |t: &ehvs::design::tuning::TuningResult| -> (Vec<f64>, Vec<f64>) {
        let swarm_end = t.swarm.iterations as f64;
        let last = t.check.max_pole_re;
        t.history
            .iter()
            .filter(|p| p.feasible && p.best_max_pole_re.is_finite())
            .map(|p| {
                let x = match p.stage {
                    ehvs::design::tuning::Stage::Swarm => p.iteration as f64,
                    _ => swarm_end + 1.0 + p.iteration as f64,
                };
                (x, (p.best_max_pole_re - last).abs())
            })
            .unzip()
    };
    let (x1, y1) = curve(&run.design.tuning);
    let (x2, y2) = curve(&run.paper_case.tuning);
    Figure::new("figC3", "Convergence of the robust PID tuning (23)–(25)")
        .caption(format!(
            "Distance of the best feasible max Re λ to the final value, per iteration: CNT-PSO ({} particles), then the boundary refinement (plotted after the swarm's last iteration), on this run's nominal model (final {:.9} rad/s after {} swarm iterations) and on the paper's P_n (final {:.9} rad/s after {}). Iterations before the first feasible point, and the final point (distance 0), are not drawn.",
            ehvs::design::tuning::TuningOptions::default()
                .search
                .solver()
                .swarm_size(),
            run.design.tuning.check.max_pole_re,
            run.design.tuning.swarm.iterations,
            run.paper_case.tuning.check.max_pole_re,
            run.paper_case.tuning.swarm.iterations
        ))
        .x_label("Iteration")
        .panel(
            Panel::new("|max Re λ − final| (rad/s)")
                .y_log()
                .series(Series::line("this run's nominal model", x1, y1))
                .series(Series::line("paper's P_n (13)", x2, y2).color(color::ORANGE).dashed()),
        )
}
