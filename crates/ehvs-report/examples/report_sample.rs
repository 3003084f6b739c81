//! Renders a sample report with one figure of each kind into a folder, to
//! check the look of the report layer by eye and with
//! `scripts/check-report.sh`:
//!
//! ```text
//! cargo run --release -p ehvs --example report_sample -- target/report-sample
//! scripts/check-report.sh target/report-sample
//! ```
//!
//! The data are synthetic stand-ins for the paper's figures (a hysteresis
//! loop, PRBS and sine records, Bode diagrams, an error spectrum), made with
//! a fixed seed.

use std::path::PathBuf;

use ehvs::data::csv::encode_csv;
use ehvs_report::{
    Cell, Figure, Panel, Report, Section, Series, Status, Table, color, write_report_dir,
};
use num_complex::Complex64;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

const SEED: u64 = 8;

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
        .collect()
}

fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    linspace(a, b, n)
        .into_iter()
        .map(|e| 10f64.powf(e))
        .collect()
}

/// Frequency response of (b1 s + b2) / (s² + a1 s + a2) at w (rad/s).
fn plant(w: f64, (a1, a2, b1, b2): (f64, f64, f64, f64)) -> Complex64 {
    let s = Complex64::new(0.0, w);
    (s * b1 + b2) / (s * s + s * a1 + a2)
}

fn triangle(t: f64, period: f64, amp: f64) -> f64 {
    let p = (t / period).rem_euclid(1.0);
    amp * if p < 0.25 {
        4.0 * p
    } else if p < 0.75 {
        2.0 - 4.0 * p
    } else {
        4.0 * p - 4.0
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/report-sample".to_owned()),
    );
    let mut rng = rand::rngs::StdRng::seed_from_u64(SEED);
    let noise = Normal::new(0.0, 0.08)?;

    // Figure 3 stand-in: asymmetric loop with dead zone and saturation.
    let t = linspace(0.0, 100.0, 1001);
    let v: Vec<f64> = t.iter().map(|&t| triangle(t, 100.0, 7.5)).collect();
    let mut y = Vec::with_capacity(v.len());
    for k in 0..v.len() {
        let rising = k == 0 || v[k] >= v[k - 1];
        let shift = if rising { 0.6 } else { -0.9 };
        let u = v[k] - shift;
        let flow = if u.abs() < 1.2 {
            0.0
        } else {
            (9.6 * ((u.abs() - 1.2) / 4.0).tanh()).copysign(u)
        };
        y.push(flow + noise.sample(&mut rng) * 0.5);
    }
    let fig03 = Figure::new("fig03", "Input–output relationship of the valve")
        .caption("Valve voltage v(k) against measured flow y(k): asymmetric hysteresis with dead zone and saturation (synthetic, 1001 samples).")
        .x_label("Valve voltage v (V)")
        .panel(
            Panel::new("Flow y (L/min)")
                .series(Series::points("measured y(k)", v.clone(), y.clone()))
                .series(
                    Series::line("model loop", v.clone(), y.iter().map(|y| y * 0.98).collect())
                        .color(color::RED)
                        .width(1),
                ),
        );

    // Figure 7 stand-in: PRBS r(t) and response y(t).
    let ts = 0.1;
    let t25 = linspace(0.0, 25.0, 251);
    let mut state: u16 = 0x2f;
    let r: Vec<f64> = t25
        .iter()
        .map(|_| {
            let bit = ((state >> 6) ^ (state >> 5)) & 1;
            state = ((state << 1) | bit) & 0x7f;
            if state & 1 == 1 { 8.0 } else { 2.0 }
        })
        .collect();
    let mut yd = vec![0.0; r.len()];
    let mut x = 2.0;
    for k in 0..r.len() {
        x += ts * 2.2 * (r[k] - x);
        yd[k] = x + noise.sample(&mut rng);
    }
    let fig07 = Figure::new("fig07", "PRBS excitation and response")
        .caption(
            "PRBS reference r(t) (staircase) and measured output y(t) of the compensated valve.",
        )
        .x_label("Time t (s)")
        .panel(
            Panel::new("Flow (L/min)")
                .series(Series::step("r(t)", t25.clone(), r.clone()).color(color::GREY))
                .series(Series::line("y(t)", t25.clone(), yd.clone())),
        );

    // Figure 8 stand-in: Bode of ten models, nominal in red.
    let w = logspace(-2.0, 3.0, 400);
    let nominal = (22.163734, 13.738445, 21.620760, 14.488049);
    let mut mag = Panel::new("Magnitude (dB)").title("(a) magnitude");
    let mut phase = Panel::new("Phase (°)").title("(b) phase");
    for i in 0..10 {
        let f = 1.0 + 0.08 * (i as f64 - 4.5);
        let p = (nominal.0 * f, nominal.1 / f, nominal.2 * f, nominal.3);
        let h: Vec<Complex64> = w.iter().map(|&w| plant(w, p)).collect();
        mag = mag.series(
            Series::line(
                "identified models",
                w.clone(),
                h.iter().map(|h| 20.0 * h.norm().log10()).collect(),
            )
            .color(color::GREY)
            .width(1),
        );
        phase = phase.series(
            Series::line(
                "identified models",
                w.clone(),
                h.iter().map(|h| h.arg().to_degrees()).collect(),
            )
            .color(color::GREY)
            .width(1),
        );
    }
    let h: Vec<Complex64> = w.iter().map(|&w| plant(w, nominal)).collect();
    mag = mag.series(
        Series::line(
            "nominal P_n(s)",
            w.clone(),
            h.iter().map(|h| 20.0 * h.norm().log10()).collect(),
        )
        .color(color::RED),
    );
    phase = phase.series(
        Series::line(
            "nominal P_n(s)",
            w.clone(),
            h.iter().map(|h| h.arg().to_degrees()).collect(),
        )
        .color(color::RED),
    );
    let fig08 = Figure::new("fig08", "Bode diagrams of the identified models")
        .caption(
            "Ten identified models (grey) and the nominal model P_n(s) (red), 10⁻² to 10³ rad/s.",
        )
        .x_label("Frequency ω (rad/s)")
        .x_log()
        .panel(mag)
        .panel(phase);

    // Figure 12 stand-in: amplitude spectrum with a cutoff marker.
    let f_hz: Vec<f64> = (1..=150).map(|k| k as f64 / 30.0).collect();
    let amp: Vec<f64> = f_hz
        .iter()
        .map(|&f| {
            let harmonic = (f / 0.4).round();
            let near = (f - harmonic * 0.4).abs() < 1e-9 && harmonic >= 1.0;
            if near {
                0.9 / harmonic.powf(1.3)
            } else {
                0.004 + 0.002 * (f * 7.0).sin().abs()
            }
        })
        .collect();
    let fig12 = Figure::new("fig12", "Amplitude spectrum of the compensation error")
        .caption("FFT amplitude of r(t) − y(t); harmonics of the 0.4 Hz reference dominate below the 1 Hz cutoff (dashed).")
        .x_label("Frequency f (Hz)")
        .x_log()
        .panel(
            Panel::new("Amplitude |E(f)| (L/min)")
                .series(Series::stem("|E(f)|", f_hz.clone(), amp.clone()))
                .series(Series::line("cutoff 1 Hz", vec![1.0, 1.0], vec![0.0, 0.9]).color(color::RED).dashed().width(1)),
        );

    // Figure 13 stand-in: |S|, |T| against 1/|W_S|, 1/|W_T| on log-log axes.
    let w13 = logspace(-2.0, 4.0, 500);
    let ws = |w: f64| {
        (Complex64::new(0.6, 0.0) * Complex64::new(0.0, w) + 3.77)
            / (Complex64::new(0.0, w) + 0.06283)
    };
    let s_mag: Vec<f64> = w13.iter().map(|&w| (w / (w + 3.0)).max(1e-4)).collect();
    let t_mag: Vec<f64> = w13.iter().map(|&w| 3.0 / (w + 3.0)).collect();
    let fig13 = Figure::new("fig13", "Sensitivity and complementary sensitivity")
        .caption("|S(jω)| and |T(jω)| stay below the inverse weights 1/|W_S| and 1/|W_T| (dashed): ‖W_S S‖∞ < 1, ‖W_T T‖∞ < 1.")
        .x_label("Frequency ω (rad/s)")
        .x_log()
        .panel(
            Panel::new("Magnitude (abs)")
                .y_log()
                .series(Series::line("|S|", w13.clone(), s_mag))
                .series(Series::line("|T|", w13.clone(), t_mag).color(color::GREEN))
                .series(Series::line("1/|W_S|", w13.clone(), w13.iter().map(|&w| 1.0 / ws(w).norm()).collect()).color(color::BLUE).dashed())
                .series(Series::line("1/|W_T|", w13.clone(), w13.iter().map(|&w| 2.0 * (1.0 + (w / 600.0).powi(2))).collect()).color(color::GREEN).dashed()),
        );

    // Figure 15 stand-in: stacked Φ̂⁻¹ signal over the tracking result, 10 000 samples.
    let t15 = linspace(0.0, 100.0, 10_001);
    let yd15: Vec<f64> = t15
        .iter()
        .map(|&t| 9.6 * triangle(t, 100.0, 1.0).abs())
        .collect();
    let y15: Vec<f64> = yd15
        .iter()
        .map(|y| y + noise.sample(&mut rng) * 2.0)
        .collect();
    let u15: Vec<f64> = yd15
        .iter()
        .map(|y| {
            1.6 + 0.55 * y
                + if noise.sample(&mut rng) > 0.0 {
                    0.7
                } else {
                    -0.7
                }
        })
        .collect();
    let fig15 = Figure::new("fig15", "Cascade structure: chatter")
        .caption("(a) Inverse-model output Φ̂⁻¹[u](t) switching between envelopes; (b) desired y_d(t) and measured y(t). 10 001 samples each, decimated for drawing.")
        .x_label("Time t (s)")
        .panel(
            Panel::new("Voltage (V)")
                .title("(a) Φ̂⁻¹[u](t)")
                .series(Series::line("Φ̂⁻¹[u](t)", t15.clone(), u15).width(1)),
        )
        .panel(
            Panel::new("Flow (L/min)")
                .title("(b) tracking")
                .series(Series::line("y(t)", t15.clone(), y15).width(1))
                .series(Series::line("y_d(t)", t15.clone(), yd15.clone()).color(color::RED).dashed()),
        );

    let table = Table::new(["Quantity", "Paper", "This run", "Verdict"])
        .caption("Paper vs this run (sample values)")
        .row(vec![
            Cell::text("‖W_S S‖∞ for the paper's gains"),
            Cell::num(0.99999999, 8),
            Cell::num(1.0421, 5),
            Cell::status_note(Status::Differs, "the printed gains violate (24)"),
        ])
        .row(vec![
            Cell::text("X_nomi α₁"),
            Cell::num(22.163734, 8),
            Cell::num(22.1637, 6),
            Cell::status(Status::Reproduces),
        ])
        .row(vec![
            Cell::text("k_d (V·s·min/L)"),
            Cell::num(0.00000918, 3),
            Cell::num(f64::NAN, 3),
            Cell::status(Status::NotComparable),
        ]);

    let report = Report::new("ehvs report sample: every figure kind")
        .intro("A synthetic report to check the look: x–y points, time series with a step signal, stacked Bode diagrams on a log axis, a stem spectrum, log–log magnitudes, and a 10 001-sample stacked record. Escaping: a < b & c, 5 µs, ±1 %, \"quoted\".")
        .section(
            Section::new("Feedforward compensation")
                .paragraph("The triangle experiment: 0.01 Hz, 7.5 V amplitude, 100 s at Ts = 0.1 s.")
                .figure("fig03"),
        )
        .section(
            Section::new("Linear dynamics")
                .figure("fig07")
                .figure("fig08")
                .note("The nominal model is the one closest to all others in the worst case over 0.01–1000 rad/s."),
        )
        .section(
            Section::new("Feedback design")
                .figure("fig12")
                .figure("fig13")
                .table(table)
                .warning("The paper does not reproduce here: its printed PID gains give ‖W_S S‖∞ = 1.04 > 1, not the 0.99999999 printed beside them."),
        )
        .section(
            Section::new("Cascade vs parallel")
                .figure("fig15")
                .list(["results.json: every number in this report", "data/prbs01.csv: the PRBS record"])
                .code("ehvs identify dynamics --data data/prbs01.csv --out plant.toml"),
        );

    let csv = encode_csv(&[("t", &t25), ("r", &r), ("y", &yd)])?;
    let results = format!("{{\"seed\": {SEED}}}\n").into_bytes();
    let written = write_report_dir(
        &report,
        &[fig03, fig07, fig08, fig12, fig13, fig15],
        &[
            ("results.json".to_owned(), results),
            ("data/prbs01.csv".to_owned(), csv),
        ],
        &out,
    )?;
    let sizes: Vec<String> = written
        .files
        .iter()
        .map(|f| {
            let len = std::fs::metadata(written.dir.join(f))
                .map(|m| m.len())
                .unwrap_or(0);
            format!("{} ({} kB)", f.display(), len.div_ceil(1024))
        })
        .collect();
    println!(
        "wrote {} ({} kB): {}",
        written.dir.display(),
        written.bytes.div_ceil(1024),
        sizes.join(", ")
    );
    Ok(())
}
