//! [`VirtualRig`]: one sample of the chain in the crate docs per step.

use ehvs_core::actuator::Dac16;
use ehvs_core::inverse::InversePiParams;

use crate::flow_path::FlowPath;
use crate::hysteresis::ValveModel;
use crate::mismatch::FlowModulation;
use crate::noise::{
    GaussianStream, STREAM_INPUT_DISTURBANCE, STREAM_OUTPUT_NOISE, STREAM_SENSOR_NOISE,
    STREAM_SENSOR_WALK,
};
use crate::spool::Spool;
use crate::{
    RigConfig, RigError, actuator::AnalogOutput, disturbance::Disturbance, sensor::FlowSensor,
};

/// Flags of one rig sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RigStatus {
    /// The command of the interval was outside the analog output range
    /// (or NaN) and was clamped.
    pub dac_clamped: bool,
    /// The transmitter voltage was outside the ADC range: the reading is
    /// clipped at full scale.
    pub adc_clipped: bool,
    /// The true flow was below the meter's minimum flow and read as 0.
    pub below_min_flow: bool,
}

impl RigStatus {
    /// The flags as bits: bit 0 `dac_clamped`, bit 1 `adc_clipped`,
    /// bit 2 `below_min_flow` (a status register's layout).
    #[must_use]
    pub fn bits(&self) -> u16 {
        u16::from(self.dac_clamped)
            | (u16::from(self.adc_clipped) << 1)
            | (u16::from(self.below_min_flow) << 2)
    }
}

/// One rig sample: the measurement at t_k and what happened over the
/// interval [t_{k−1}, t_k) that led to it (zeros at k = 0, which is
/// `Default`; the rig then fills in its first reading).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RigSample {
    /// Sample index k.
    pub k: u64,
    /// t_k = k·T, s.
    pub t_s: f64,
    /// The measured flow a controller reads, L/min.
    pub y_meas_lpm: f64,
    /// The true flow y(t_k), L/min (the output of G(s), after any
    /// transport delay and before any sensor lag).
    pub y_true_lpm: f64,
    /// The ADC counts of the reading (signed 16-bit over the sensor range,
    /// ±`sensor.lpm_per_v · sensor.adc_full_scale_v` L/min).
    pub y_counts: i16,
    /// The output noise n(t_k) added to this reading, L/min.
    pub n_lpm: f64,
    /// The analog output voltage held over the interval, V.
    pub v_applied_v: f64,
    /// Its DAC counts.
    pub v_counts: i16,
    /// The input disturbance d over the interval, V.
    pub d_v: f64,
    /// What the valve saw over the interval, V: the held command plus d,
    /// or with a spool ([`crate::mismatch`]) its mean position.
    pub valve_input_v: f64,
    /// The valve's steady-state flow over the interval, L/min (times the
    /// gain drift and supply ripple factors when those are on; before the
    /// transport delay).
    pub valve_flow_lpm: f64,
    /// What was clamped or clipped in this sample.
    pub status: RigStatus,
}

/// The virtual rig: see the [module docs](self).
///
/// ```
/// use ehvs_rig::{RigConfig, VirtualRig};
/// let mut rig = VirtualRig::new(&RigConfig::default(), 7)?;
/// assert_eq!(rig.output().k, 0);
/// let s = rig.step(5.0); // hold 5 V for 0.1 s
/// assert_eq!(s.k, 1);
/// assert!((s.t_s - 0.1).abs() < 1e-15);
/// # Ok::<(), ehvs_rig::RigError>(())
/// ```
#[derive(Debug, Clone)]
pub struct VirtualRig {
    config: RigConfig,
    seed: u64,
    output: AnalogOutput,
    spool: Option<Spool>,
    valve: ValveModel,
    modulation: Option<FlowModulation>,
    path: FlowPath,
    sensor: FlowSensor,
    input_disturbance: Disturbance,
    output_noise: Disturbance,
    last: RigSample,
}

impl VirtualRig {
    /// The rig of `config` with random seed `seed`, at rest at k = 0 (its
    /// first measurement already taken, see [`output`](Self::output)).
    ///
    /// # Errors
    /// [`RigError::Invalid`] naming the first bad field of `config`.
    pub fn new(config: &RigConfig, seed: u64) -> Result<Self, RigError> {
        config.validate()?;
        let ts = config.ts_s;
        let output = AnalogOutput::new(config.actuator).map_err(|e| e.within("actuator"))?;
        let valve = ValveModel::new(config.valve).map_err(crate::config::valve_error)?;
        let spool = config
            .mismatch
            .spool
            .map(|c| Spool::new(c, ts))
            .transpose()
            .map_err(|e| e.within("mismatch.spool"))?;
        let modulation = Some(FlowModulation::new(&config.mismatch, ts)).filter(|m| !m.is_off());
        let path = FlowPath::new(&config.dynamics, &config.mismatch, ts)?;
        let sensor = FlowSensor::new(
            config.sensor,
            ts,
            GaussianStream::new(seed, STREAM_SENSOR_NOISE),
            GaussianStream::new(seed, STREAM_SENSOR_WALK),
        )
        .map_err(|e| e.within("sensor"))?;
        let input_disturbance = Disturbance::new(
            config.input_disturbance,
            ts,
            GaussianStream::new(seed, STREAM_INPUT_DISTURBANCE),
        )
        .map_err(|e| e.within("input_disturbance"))?;
        let output_noise = Disturbance::new(
            config.output_noise,
            ts,
            GaussianStream::new(seed, STREAM_OUTPUT_NOISE),
        )
        .map_err(|e| e.within("output_noise"))?;
        let mut rig = Self {
            config: config.clone(),
            seed,
            output,
            spool,
            valve,
            modulation,
            path,
            sensor,
            input_disturbance,
            output_noise,
            last: RigSample::default(),
        };
        rig.take_first_reading();
        Ok(rig)
    }

    fn take_first_reading(&mut self) {
        let (y, y_sensed) = self.path.output();
        let n = self.output_noise.next_value();
        let r = self.sensor.measure(y_sensed, n);
        self.last.y_true_lpm = y;
        self.last.n_lpm = n;
        self.last.y_meas_lpm = r.y_lpm;
        self.last.y_counts = r.counts;
        self.last.status.adc_clipped = r.clipped;
        self.last.status.below_min_flow = r.below_min_flow;
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &RigConfig {
        &self.config
    }

    /// The seed of every random stream.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The sample time T, s.
    #[must_use]
    pub fn ts_s(&self) -> f64 {
        self.config.ts_s
    }

    /// The analog output's count conversion (valve command counts ↔ V).
    #[must_use]
    pub fn dac(&self) -> Dac16 {
        self.output.dac()
    }

    /// The ADC's count conversion (counts ↔ transmitter volts; times
    /// `sensor.lpm_per_v` gives L/min).
    #[must_use]
    pub fn adc(&self) -> Dac16 {
        self.sensor.adc()
    }

    /// The latest sample: the measurement at the current instant.
    #[must_use]
    pub fn output(&self) -> RigSample {
        self.last
    }

    /// Holds `v_cmd_v` (V) on the valve for one sample and returns the
    /// measurement at the next instant. Any input is accepted: the analog
    /// output clamps to its range (NaN gives 0 V) and flags it.
    #[inline]
    pub fn step(&mut self, v_cmd_v: f64) -> RigSample {
        let applied = self.output.apply(v_cmd_v);
        let d = self.input_disturbance.next_value();
        let mut u = applied.v + d;
        if let Some(spool) = &mut self.spool {
            u = spool.advance(u);
        }
        let mut q = self.valve.step(u);
        if let Some(m) = &mut self.modulation {
            q *= m.next_factor();
        }
        let (y, y_sensed) = self.path.advance(q);
        let n = self.output_noise.next_value();
        let r = self.sensor.measure(y_sensed, n);
        let k = self.last.k + 1;
        self.last = RigSample {
            k,
            t_s: k as f64 * self.config.ts_s,
            y_meas_lpm: r.y_lpm,
            y_true_lpm: y,
            y_counts: r.counts,
            n_lpm: n,
            v_applied_v: applied.v,
            v_counts: applied.counts,
            d_v: d,
            valve_input_v: u,
            valve_flow_lpm: q,
            status: RigStatus {
                dac_clamped: applied.clamped,
                adc_clipped: r.clipped,
                below_min_flow: r.below_min_flow,
            },
        };
        self.last
    }

    /// Back to the state [`new`](Self::new) left: at rest at k = 0, every
    /// random stream restarted, so the same commands give the same samples.
    pub fn reset(&mut self) {
        if let Some(s) = &mut self.spool {
            s.reset();
        }
        self.valve.reset();
        if let Some(m) = &mut self.modulation {
            m.reset();
        }
        self.path.reset();
        self.sensor.reset();
        self.input_disturbance.reset();
        self.output_noise.reset();
        self.last = RigSample::default();
        self.take_first_reading();
    }
}

/// An inverse generalized P–I model (eqs. 1–5) that fits the default rig:
/// the built-in feedforward of `ehvs simulate`.
///
/// Identified by eq. (6) on the default rig, not taken from the paper
/// (the paper's (7)–(10) leave the atanh domain at about half the tracked
/// flow; see [`InversePiParams::paper`]). How: see the constants' comment
/// in the source; reproduce with
/// `cargo run --release -p ehvs --example fit_rig_inverse`.
#[must_use]
pub fn default_inverse() -> InversePiParams {
    DEFAULT_INVERSE
}

// `cargo run --release -p ehvs --example fit_rig_inverse 1` (seed 1): the
// eq. (6) fit (ident::HysteresisFit defaults: N = 10, c_v = c_y = 10, three
// CNT-PSO runs with Nelder–Mead polish) on the Section 2.2 triangle 0–7.5 V,
// 0.01 Hz, 100 s, of the default rig with its sensor noise off. Objective
// 4.533491, mean |v error| 0.04529 V, largest envelope argument
// |a₂z − a₃| = 0.904 over the data (never clamped). As feedforward on the
// Section 5.1 triangle (noise-free): tracking RMS 0.0680 L/min, max
// 0.365 L/min, no saturated sample; mean slope over 40–60 % of 0–9.6 L/min
// 0.53181 V per L/min, along the whole triangle (the default k_v of
// `ehvs::sim`) 0.65989 V per L/min. The constants are fixed here; a
// later change to the fit procedure may return a slightly different optimum
// (test `rig_identify::default_inverse_is_the_documented_fit` pins these
// constants by their objective on the data, not the procedure).
const DEFAULT_INVERSE: InversePiParams = InversePiParams {
    n: 10,
    c_v: 10.0,
    c_y: 10.0,
    a_l: [
        0.34131681645655637,
        1.4094751766858922,
        0.5429561367678651,
        -0.28563599930950945,
    ],
    a_r: [
        0.3501832710713851,
        1.2852959332566711,
        0.390560785379872,
        -0.17693278295433087,
    ],
    b_q: 0.0026856288386782456,
    c_g: [2.6981312604866874, -1.2401686904999418, -203.4961415593866],
};
