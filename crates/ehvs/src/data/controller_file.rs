//! `controller.toml`: everything that defines the controller that runs
//! (issue 14, item 5): the discrete PID, the structure around it, and what
//! the design was certified against.
//!
//! ```toml
//! [pid]
//! kp = 0.0104800016            # dimensionless
//! ki = 3.73114268              # 1/s
//! kd = 9.1077760e-6            # s
//! ts_s = 0.05                  # sample time the gains were certified at
//! tau_f_s = 0.005              # derivative filter; default ts_s/10
//! integrator = "tustin"        # or "backward-euler", "forward-euler"
//! anti_windup = "clamping"     # or "back-calculation" with anti_windup_kb
//! output_min = -50.0           # PID output limits, L/min (both or neither)
//! output_max = 50.0
//!
//! [structure]                  # optional
//! kind = "parallel"            # "ff", "fb", "cascade", "parallel"
//! kv_v_per_lpm = 0.49          # optional
//!
//! [certificate]                # optional: what the design was checked on
//! plant_file = "plant.toml"
//! model_index = 0              # 0: the nominal model
//! models = 10                  # models in the robust set (1: nominal only)
//! cutoff_hz = 1.0
//! m1 = 0.6
//! n1 = 0.01
//! m2 = 0.5
//! n2 = 0.01
//! margin = 1e-9
//! seed = 1
//! ws_s_hinf = 0.99999999       # continuous, nominal model
//! wt_t_hinf = 0.99999999
//! sampled_ws_s_hinf = 0.9999   # optional: the sampled loop at ts_s
//! sampled_wt_t_hinf = 0.84
//! delay_samples = 3            # optional: samples of delay in that sampled loop
//! gamma = 0.99999999           # worst certified upper bound over every constrained loop
//!
//! [[certificate.model]]        # optional, one per model of the set
//! index = 0
//! ws_s_hinf = 0.99
//! wt_t_hinf = 0.99
//! sampled_ws_s_hinf = 0.99     # optional
//! sampled_wt_t_hinf = 0.84     # optional
//! delay_samples = 3            # optional: delay_s/ts_s + computation delay
//! ```
//!
//! Defaults: a file with only `[pid] kp, ki, kd` (a `pid.toml`) reads, with
//! `ts_s` absent (the caller's sample time), `tau_f_s` absent (`ts/10`),
//! `integrator = "tustin"`, `anti_windup = "clamping"`, no output limits
//! (the structure's own), no `[structure]` (the caller's) and no
//! certificate. Unknown keys are rejected; every number must be finite;
//! `ts_s > 0`, `tau_f_s >= 0`, `output_min < output_max`, `anti_windup_kb`
//! in `(0, 1]` and only with `"back-calculation"`, `kv_v_per_lpm > 0`.
//! Every problem is one [`ArtefactError`] line naming file, line and field.
//!
//! Reading and writing go through [`Artefact`] (`ControllerFile::read`,
//! `c.write(path, comment)`, …); `ehvs run`, `simulate` and `analyze`
//! share the reader.
//!
//! ```
//! use ehvs::data::controller_file::ControllerFile;
//! use ehvs::data::toml::Artefact;
//! let c = ControllerFile::parse("pid.toml", "[pid]\nkp = 0.011537\nki = 3.67703857\nkd = 9.18e-6\n")?;
//! assert_eq!(c.gains.ki, 3.67703857);
//! assert!(c.ts_s.is_none() && c.structure.is_none() && c.certificate.is_none());
//! let e = ControllerFile::parse("c.toml", "[pid]\nkp = 1.0\nki = 1.0\nkd = 0.0\nts_s = 0.0\n").unwrap_err();
//! assert_eq!(e.to_string(), "c.toml:5: pid.ts_s: 0 must be finite and > 0");
//! # Ok::<(), ehvs::data::toml::ArtefactError>(())
//! ```

use ehvs_core::pid::{AntiWindup, Integrator, PidGains};
use ehvs_core::structure::StructureKind;
use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::toml::{Artefact, ArtefactError, parse_error};

/// The contents of a `controller.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerFile {
    /// The gains.
    pub gains: PidGains,
    /// Sample time, s (`None`: the caller's).
    pub ts_s: Option<f64>,
    /// Derivative filter time constant, s (`None`: `ts/10`).
    pub tau_f_s: Option<f64>,
    /// Discretisation of the integral.
    pub integrator: Integrator,
    /// Anti-windup mode.
    pub anti_windup: AntiWindup,
    /// PID output limits `(min, max)`, L/min (`None`: the structure's).
    pub output_limits: Option<(f64, f64)>,
    /// The structure around the PID (`None`: the caller's).
    pub structure: Option<StructureSpec>,
    /// What the design was certified against.
    pub certificate: Option<Certificate>,
}

impl ControllerFile {
    /// A file holding only the gains (the defaults of the module docs).
    #[must_use]
    pub fn from_gains(gains: PidGains) -> Self {
        Self {
            gains,
            ts_s: None,
            tau_f_s: None,
            integrator: Integrator::Tustin,
            anti_windup: AntiWindup::Clamping,
            output_limits: None,
            structure: None,
            certificate: None,
        }
    }
}

/// `[structure]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructureSpec {
    /// The structure.
    pub kind: StructureKind,
    /// `k_v`, V per L/min (`None`: the caller's rule).
    pub kv_v_per_lpm: Option<f64>,
}

/// `[certificate]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    /// The plant file the design used (`None`: coefficients or the paper's
    /// plant).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_file: Option<String>,
    /// The model the gains are reported for (0: nominal).
    pub model_index: usize,
    /// Models in the set the constraints held on.
    pub models: usize,
    /// Cutoff of the weights, Hz.
    pub cutoff_hz: f64,
    /// `M1` of eq. (19).
    pub m1: f64,
    /// `N1` of eq. (19).
    pub n1: f64,
    /// `M2` of eq. (20).
    pub m2: f64,
    /// `N2` of eq. (20).
    pub n2: f64,
    /// The margin: certified norms `<= 1 − margin`.
    pub margin: f64,
    /// The swarm's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// `‖W_S S‖∞`, continuous, model `model_index`.
    pub ws_s_hinf: f64,
    /// `‖W_T T‖∞`, continuous, model `model_index`.
    pub wt_t_hinf: f64,
    /// `‖W_S S_d‖` on the sampled loop at `ts_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampled_ws_s_hinf: Option<f64>,
    /// `‖W_T T_d‖` on the sampled loop at `ts_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampled_wt_t_hinf: Option<f64>,
    /// Samples of delay in model `model_index`'s sampled loop (its
    /// `delay_s / ts_s` plus the computation delay); absent in files
    /// written before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_samples: Option<u32>,
    /// The worst certified upper bound over every constrained loop.
    pub gamma: f64,
    /// Per model.
    #[serde(default, rename = "model", skip_serializing_if = "Vec::is_empty")]
    pub per_model: Vec<CertifiedModel>,
}

/// `[[certificate.model]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CertifiedModel {
    /// The model's index (0 nominal, `i + 1` candidate `i`).
    pub index: usize,
    /// `‖W_S S‖∞`, continuous.
    pub ws_s_hinf: f64,
    /// `‖W_T T‖∞`, continuous.
    pub wt_t_hinf: f64,
    /// `‖W_S S_d‖`, sampled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampled_ws_s_hinf: Option<f64>,
    /// `‖W_T T_d‖`, sampled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampled_wt_t_hinf: Option<f64>,
    /// Samples of delay in this model's sampled loop (as
    /// [`Certificate::delay_samples`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_samples: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    pid: RawPid,
    #[serde(default)]
    structure: Option<RawStructure>,
    #[serde(default)]
    certificate: Option<Spanned<Certificate>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPid {
    kp: Spanned<f64>,
    ki: Spanned<f64>,
    kd: Spanned<f64>,
    #[serde(default)]
    ts_s: Option<Spanned<f64>>,
    #[serde(default)]
    tau_f_s: Option<Spanned<f64>>,
    #[serde(default)]
    integrator: Option<Integrator>,
    #[serde(default)]
    anti_windup: Option<Spanned<String>>,
    #[serde(default)]
    anti_windup_kb: Option<Spanned<f64>>,
    #[serde(default)]
    output_min: Option<Spanned<f64>>,
    #[serde(default)]
    output_max: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStructure {
    kind: StructureKind,
    #[serde(default)]
    kv_v_per_lpm: Option<Spanned<f64>>,
}

#[derive(Serialize)]
struct OutFile<'a> {
    pid: OutPid,
    #[serde(skip_serializing_if = "Option::is_none")]
    structure: Option<OutStructure>,
    #[serde(skip_serializing_if = "Option::is_none")]
    certificate: Option<&'a Certificate>,
}

#[derive(Serialize)]
struct OutPid {
    kp: f64,
    ki: f64,
    kd: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    ts_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tau_f_s: Option<f64>,
    integrator: Integrator,
    anti_windup: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    anti_windup_kb: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    output_min: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    output_max: Option<f64>,
}

#[derive(Serialize)]
struct OutStructure {
    kind: StructureKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    kv_v_per_lpm: Option<f64>,
}

/// `controller.toml`; see the [module docs](self).
impl Artefact for ControllerFile {
    const TABLE: &'static str = "pid";

    fn parse(file: &str, text: &str) -> Result<Self, ArtefactError> {
        let raw: RawFile = toml::from_str(text).map_err(|e| parse_error(file, text, &e))?;
        let bad = |v: &Spanned<f64>, key: &str, what: &str| {
            ArtefactError::invalid(
                file,
                text,
                Some(v.span().start),
                key.to_owned(),
                format!("{} {what}", v.get_ref()),
            )
        };
        let p = &raw.pid;
        for (key, v) in [("pid.kp", &p.kp), ("pid.ki", &p.ki), ("pid.kd", &p.kd)] {
            if !v.get_ref().is_finite() {
                return Err(bad(v, key, "is not a finite number"));
            }
        }
        let opt = |v: &Option<Spanned<f64>>| v.as_ref().map(|s| *s.get_ref());
        if let Some(v) = &p.ts_s
            && !(v.get_ref().is_finite() && *v.get_ref() > 0.0)
        {
            return Err(bad(v, "pid.ts_s", "must be finite and > 0"));
        }
        if let Some(v) = &p.tau_f_s
            && !(v.get_ref().is_finite() && *v.get_ref() >= 0.0)
        {
            return Err(bad(v, "pid.tau_f_s", "must be finite and >= 0"));
        }
        let anti_windup = match (p.anti_windup.as_ref(), &p.anti_windup_kb) {
            (None, None) => AntiWindup::Clamping,
            (Some(s), kb) if s.get_ref() == "clamping" => {
                if let Some(kb) = kb {
                    return Err(bad(
                        kb,
                        "pid.anti_windup_kb",
                        "is only for anti_windup = \"back-calculation\"",
                    ));
                }
                AntiWindup::Clamping
            }
            (Some(s), Some(kb)) if s.get_ref() == "back-calculation" => {
                let k = *kb.get_ref();
                if !(k > 0.0 && k <= 1.0) {
                    return Err(bad(kb, "pid.anti_windup_kb", "must be in (0, 1]"));
                }
                AntiWindup::BackCalculation { kb: k }
            }
            (Some(s), _) => {
                return Err(ArtefactError::invalid(
                    file,
                    text,
                    Some(s.span().start),
                    "pid.anti_windup",
                    format!(
                        "{:?}: must be \"clamping\", or \"back-calculation\" with anti_windup_kb",
                        s.get_ref()
                    ),
                ));
            }
            (None, Some(kb)) => {
                return Err(bad(
                    kb,
                    "pid.anti_windup_kb",
                    "needs anti_windup = \"back-calculation\"",
                ));
            }
        };
        let output_limits = match (&p.output_min, &p.output_max) {
            (None, None) => None,
            (Some(lo), Some(hi)) => {
                let (l, h) = (*lo.get_ref(), *hi.get_ref());
                if !(l.is_finite() && h.is_finite() && l < h) {
                    return Err(bad(hi, "pid.output_max", "must be finite and > output_min"));
                }
                Some((l, h))
            }
            (Some(v), None) => return Err(bad(v, "pid.output_min", "needs output_max too")),
            (None, Some(v)) => return Err(bad(v, "pid.output_max", "needs output_min too")),
        };
        let structure = match &raw.structure {
            Some(s) => {
                if let Some(kv) = &s.kv_v_per_lpm
                    && !(kv.get_ref().is_finite() && *kv.get_ref() > 0.0)
                {
                    return Err(bad(kv, "structure.kv_v_per_lpm", "must be finite and > 0"));
                }
                Some(StructureSpec {
                    kind: s.kind,
                    kv_v_per_lpm: opt(&s.kv_v_per_lpm),
                })
            }
            None => None,
        };
        let certificate = match raw.certificate {
            Some(c) => {
                let at = c.span().start;
                let c = c.into_inner();
                let mut nums = vec![
                    ("cutoff_hz", c.cutoff_hz),
                    ("m1", c.m1),
                    ("n1", c.n1),
                    ("m2", c.m2),
                    ("n2", c.n2),
                    ("margin", c.margin),
                    ("ws_s_hinf", c.ws_s_hinf),
                    ("wt_t_hinf", c.wt_t_hinf),
                    ("gamma", c.gamma),
                ];
                nums.extend(c.sampled_ws_s_hinf.map(|v| ("sampled_ws_s_hinf", v)));
                nums.extend(c.sampled_wt_t_hinf.map(|v| ("sampled_wt_t_hinf", v)));
                for (key, v) in nums {
                    if !v.is_finite() {
                        return Err(ArtefactError::invalid(
                            file,
                            text,
                            Some(at),
                            format!("certificate.{key}"),
                            format!("{v} is not a finite number"),
                        ));
                    }
                }
                Some(c)
            }
            None => None,
        };
        Ok(Self {
            gains: PidGains {
                kp: *p.kp.get_ref(),
                ki: *p.ki.get_ref(),
                kd: *p.kd.get_ref(),
            },
            ts_s: opt(&p.ts_s),
            tau_f_s: opt(&p.tau_f_s),
            integrator: p.integrator.unwrap_or_default(),
            anti_windup,
            output_limits,
            structure,
            certificate,
        })
    }

    fn check_writable(&self, file: &str) -> Result<(), ArtefactError> {
        let g = self.gains;
        let mut nums = vec![("pid.kp", g.kp), ("pid.ki", g.ki), ("pid.kd", g.kd)];
        nums.extend(self.ts_s.map(|v| ("pid.ts_s", v)));
        nums.extend(self.tau_f_s.map(|v| ("pid.tau_f_s", v)));
        if let Some((l, h)) = self.output_limits {
            nums.push(("pid.output_min", l));
            nums.push(("pid.output_max", h));
        }
        if let Some(c) = &self.certificate {
            nums.push(("certificate.gamma", c.gamma));
            nums.push(("certificate.ws_s_hinf", c.ws_s_hinf));
            nums.push(("certificate.wt_t_hinf", c.wt_t_hinf));
        }
        for (key, x) in nums {
            if !x.is_finite() {
                return Err(ArtefactError::unwritable(
                    file,
                    key.to_owned(),
                    format!("{x} is not finite"),
                ));
            }
        }
        Ok(())
    }

    fn document(&self) -> impl Serialize {
        let (anti_windup, anti_windup_kb) = match self.anti_windup {
            AntiWindup::Clamping => ("clamping", None),
            AntiWindup::BackCalculation { kb } => ("back-calculation", Some(kb)),
        };
        OutFile {
            pid: OutPid {
                kp: self.gains.kp,
                ki: self.gains.ki,
                kd: self.gains.kd,
                ts_s: self.ts_s,
                tau_f_s: self.tau_f_s,
                integrator: self.integrator,
                anti_windup,
                anti_windup_kb,
                output_min: self.output_limits.map(|l| l.0),
                output_max: self.output_limits.map(|l| l.1),
            },
            structure: self.structure.map(|s| OutStructure {
                kind: s.kind,
                kv_v_per_lpm: s.kv_v_per_lpm,
            }),
            certificate: self.certificate.as_ref(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full() -> ControllerFile {
        ControllerFile {
            gains: PidGains {
                kp: 0.010_480_001_639_946_572,
                ki: 3.731_142_685_980_485_5,
                kd: 9.107_775_995_380_32e-6,
            },
            ts_s: Some(0.05),
            tau_f_s: Some(0.005),
            integrator: Integrator::BackwardEuler,
            anti_windup: AntiWindup::BackCalculation { kb: 0.25 },
            output_limits: Some((-50.0, 50.0)),
            structure: Some(StructureSpec {
                kind: StructureKind::Parallel,
                kv_v_per_lpm: Some(0.49),
            }),
            certificate: Some(Certificate {
                plant_file: Some("plant.toml".to_owned()),
                model_index: 0,
                models: 2,
                cutoff_hz: 1.0,
                m1: 0.6,
                n1: 0.01,
                m2: 0.5,
                n2: 0.01,
                margin: 1e-9,
                seed: Some(1),
                ws_s_hinf: 0.99,
                wt_t_hinf: 0.98,
                sampled_ws_s_hinf: Some(0.999),
                sampled_wt_t_hinf: Some(0.8),
                delay_samples: Some(3),
                gamma: 0.999,
                per_model: vec![
                    CertifiedModel {
                        index: 0,
                        ws_s_hinf: 0.99,
                        wt_t_hinf: 0.98,
                        sampled_ws_s_hinf: Some(0.999),
                        sampled_wt_t_hinf: Some(0.8),
                        delay_samples: Some(3),
                    },
                    CertifiedModel {
                        index: 3,
                        ws_s_hinf: 0.97,
                        wt_t_hinf: 0.96,
                        sampled_ws_s_hinf: None,
                        sampled_wt_t_hinf: None,
                        delay_samples: None,
                    },
                ],
            }),
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let c = full();
        let text = c.encode(&["ehvs design pid".to_owned()]).unwrap();
        assert!(text.starts_with("# ehvs design pid\n[pid]\n"), "{text}");
        let back = ControllerFile::parse("x", &text).unwrap();
        assert_eq!(back, c);
        let minimal = ControllerFile::from_gains(c.gains);
        let back = ControllerFile::parse("x", &minimal.encode(&[]).unwrap()).unwrap();
        assert_eq!(back, minimal);
    }

    #[test]
    fn errors_are_one_line_with_position() {
        let head = "[pid]\nkp = 1.0\nki = 2.0\nkd = 0.0\n";
        let cases = [
            (format!("{head}kf = 1.0\n"), "p:5: unknown field `kf`"),
            (
                format!("{head}tau_f_s = -1.0\n"),
                "p:5: pid.tau_f_s: -1 must be finite and >= 0",
            ),
            (
                format!("{head}integrator = \"euler\"\n"),
                "p:5: unknown variant `euler`",
            ),
            (
                format!("{head}anti_windup = \"none\"\n"),
                "p:5: pid.anti_windup: \"none\"",
            ),
            (
                format!("{head}anti_windup_kb = 0.5\n"),
                "p:5: pid.anti_windup_kb: 0.5 needs",
            ),
            (
                format!("{head}output_min = 1.0\n"),
                "p:5: pid.output_min: 1 needs output_max",
            ),
            (
                format!("{head}output_min = 1.0\noutput_max = 0.0\n"),
                "p:6: pid.output_max: 0 must be finite and > output_min",
            ),
            (
                format!("{head}[structure]\nkind = \"serial\"\n"),
                "p:6: unknown variant `serial`",
            ),
            (
                format!("{head}[structure]\nkind = \"parallel\"\nkv_v_per_lpm = 0.0\n"),
                "p:7: structure.kv_v_per_lpm: 0 must be finite and > 0",
            ),
            (
                format!("{head}[certificate]\nmodel_index = 0\n"),
                "p:5: missing field",
            ),
        ];
        for (text, want) in cases {
            let got = ControllerFile::parse("p", &text).unwrap_err().to_string();
            assert!(got.starts_with(want), "{text:?}\n got: {got}\nwant: {want}");
            assert!(!got.contains('\n'));
        }
    }
}
