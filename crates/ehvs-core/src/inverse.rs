//! The inverse generalized Prandtl–Ishlinskii model of the paper's
//! eqs. (1)–(5), scaled as in its Section 2.2.
//!
//! # Model
//! With the scaled input r(k) = y(k)/c_y (y the desired flow in L/min),
//!
//! ```text
//! z(k)   = g₀ r(k) + Σ_{j=1..N} g_j R_{q_j}[r](k)                 (1)
//! u(k)   = γ_l⁻¹(z(k)) if r(k) > r(k−1),  γ_r⁻¹(z(k)) if r(k) < r(k−1)
//! γ⁻¹(z) = a₁ atanh(a₂ z − a₃) − a₄   (left and right coefficients)  (3)
//! q_j    = b_q · j                                                   (4)
//! g₀ = c_g0,   g_j = c_g1 · exp(c_g2 · q_j)                           (5)
//! v(k)   = c_v · u(k)   [V]          Φ̂⁻¹[y](k) = c_v·Φ⁻¹[y/c_y](k)
//! ```
//!
//! R_q is the classical play operator of eq. (2) ([`crate::play`]); the
//! j = 0 term has q₀ = 0, where the play operator is the identity.
//!
//! # Decisions where eq. (1) is silent
//! - **Equal inputs.** Eq. (1) allows either branch when r(k) = r(k−1); the
//!   model keeps the previous branch, so a held input never switches the
//!   envelope (and never chatters).
//! - **First sample.** A fresh model is at rest at r = 0 on the left branch:
//!   r(−1) = 0 and all play states 0, which is exactly eq. (2)'s initial
//!   condition. So r(0) > 0 selects the left branch, r(0) < 0 the right,
//!   and r(0) = 0 keeps the left.
//! - **Domain.** Where a₂z − a₃ leaves (−1, 1) the modelled valve is at its
//!   flow limit. The argument is clamped to ±(1 − [`DOMAIN_EPS`]) (see
//!   [`crate::envelope`]), the voltage is then clamped to the actuator range
//!   [`VoltRange`] (default ±10 V), the sample is flagged `saturated` and
//!   counted in [`SeriesStats`]. The output is finite for every finite (and
//!   even NaN or infinite) input: the clamps are NaN-safe.
//!
//! # Evaluation: O(1) per sample, O(1) per reversal
//! Evaluating eq. (1) literally costs N play updates per sample. The model
//! instead uses the structure of the play operators on a monotone stretch of
//! input (a *segment*, between two branch changes). While r rises,
//! R_j = max(r − q_j, P_j) with P_j the output when the segment started:
//! play j is either *frozen* at P_j or *dragged* at r − q_j, and it is
//! dragged once r > T_j = P_j + q_j (falling: R_j = min(r + q_j, P_j),
//! dragged once r < T_j = P_j − q_j). The play is 1-Lipschitz in its
//! threshold, |R_{q_i} − R_{q_j}| ≤ |q_i − q_j| for every history from the
//! common state 0 (by induction: R = clamp(R_prev, r − q, r + q) and clamp is
//! 1-Lipschitz in its value and its bounds). Hence T_j is monotone in j and
//! the dragged plays are always the first m ones.
//!
//! **The frozen plays form a stack of groups.** A segment of direction σ
//! that ends at input ρ with plays 1..=m dragged leaves them at
//! P_j = ρ − σ q_j. So the frozen plays m < j ≤ N split into contiguous
//! groups (lo, hi], each with its own (ρ, σ), the most recent on top with
//! `hi` strictly growing downwards; plays never moved are a group with
//! ρ = σ = 0. In the current direction s, play j of a group is dragged once
//! r passes T_j = ρ + (s − σ) q_j: all at once at ρ for a group frozen in
//! the same direction (the memory wipe-out of the classical P–I model), one
//! by one at ρ + 2s q_j for a group frozen in the other. Each group stores
//! F, the sum Σ g_j P_j over all groups below it, so with A_m = g₀ + Σ_{j≤m}
//! g_j and B_m = Σ_{j≤m} g_j q_j (parameters only)
//!
//! ```text
//! z   = A_m·r + C_m,     C_m = Σ_{j>m} g_j P_j − s·B_m,
//! Σ_{j>m} g_j P_j = F + ρ (A_hi − A_m) − σ (B_hi − B_m)    (top group).
//! ```
//!
//! A branch change pushes one group (ρ = r(k−1), σ, hi = m), nothing is
//! copied; dragging pops the groups it empties. Every group is pushed and
//! popped once, so a reversal costs O(1) amortised and a sample one
//! comparison, one multiply and one add, whatever N is (at most N groups:
//! a sample is O(N) in the worst case, never more). The result equals the
//! literal sum of eq. (1) up to rounding (tested against
//! [`crate::play::PlayOperator`] to ≤ 1e-13, also under noise of the order
//! of the thresholds, which builds and wipes deep stacks), and every path
//! ([`InversePi::step`], [`InversePi::eval_series`],
//! [`InversePi::sum_abs_error`]) runs this same arithmetic, so they agree
//! to the bit.
//!
//! # Capacity
//! At most [`MAX_PLAYS`] play operators (N ≤ 32; the paper uses N = 10).
//! All storage is inline: no allocation, ever.

use core::fmt;

use crate::actuator::{ActuatorError, VoltRange};
use crate::envelope::InverseEnvelope;
use crate::feedforward::{Branch, Feedforward, FfOutput};

pub use crate::envelope::DOMAIN_EPS;

/// Largest number N of play operators with q > 0 (the j = 0 term is extra).
pub const MAX_PLAYS: usize = 32;

/// Block length of the batch functions: the memory part (plays, branch) of
/// a block runs before its envelopes, so the atanh of neighbouring samples
/// overlap and vectorise (stack buffers of 24 bytes per sample).
pub const BLOCK: usize = 128;

/// A field of [`InversePiParams`], named as in the `[inverse]` TOML table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamField {
    /// `n`: number of play operators N.
    N,
    /// `c_v`: output scaling.
    CV,
    /// `c_y`: input scaling.
    CY,
    /// `a_l[i]`: left-branch envelope coefficient a_ℓ(i+1).
    AL(usize),
    /// `a_r[i]`: right-branch envelope coefficient a_r(i+1).
    AR(usize),
    /// `b_q`: threshold step of eq. (4).
    BQ,
    /// `c_g[i]`: density coefficient c_g(i) of eq. (5).
    CG(usize),
}

impl ParamField {
    /// The TOML key of the field (`"a_l"` for `a_l[2]`).
    #[must_use]
    pub fn key(&self) -> &'static str {
        match self {
            Self::N => "n",
            Self::CV => "c_v",
            Self::CY => "c_y",
            Self::AL(_) => "a_l",
            Self::AR(_) => "a_r",
            Self::BQ => "b_q",
            Self::CG(_) => "c_g",
        }
    }

    /// The array index for array fields, `None` for scalars.
    #[must_use]
    pub fn index(&self) -> Option<usize> {
        match self {
            Self::AL(i) | Self::AR(i) | Self::CG(i) => Some(*i),
            _ => None,
        }
    }
}

impl fmt::Display for ParamField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index() {
            Some(i) => write!(f, "{}[{i}]", self.key()),
            None => f.write_str(self.key()),
        }
    }
}

/// Why an inverse model cannot be built or evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InverseError {
    /// A parameter is NaN or infinite.
    NotFinite {
        /// The offending field.
        field: ParamField,
        /// The rejected value.
        value: f64,
    },
    /// `c_v` or `c_y` is not > 0.
    NotPositive {
        /// The offending field.
        field: ParamField,
        /// The rejected value.
        value: f64,
    },
    /// `b_q` is negative.
    Negative {
        /// The offending field.
        field: ParamField,
        /// The rejected value.
        value: f64,
    },
    /// a₂ of an envelope (`a_l[1]` or `a_r[1]`) is zero.
    ZeroSlope {
        /// The offending field.
        field: ParamField,
    },
    /// `n` exceeds [`MAX_PLAYS`].
    TooManyPlays {
        /// The requested N.
        n: usize,
        /// [`MAX_PLAYS`].
        max: usize,
    },
    /// A derived threshold q_j = b_q·j or weight g_j = c_g1·exp(c_g2·q_j)
    /// overflows; `field` is the parameter to change (`b_q` or `c_g[2]`).
    DerivedOverflow {
        /// The parameter whose size overflows.
        field: ParamField,
        /// The play index j of the first non-finite value.
        j: usize,
    },
    /// The actuator range is rejected ([`VoltRange::validate`]); printed
    /// as its cause.
    Range(ActuatorError),
    /// Input and output slices of a batch function differ in length.
    LengthMismatch {
        /// Input length.
        input: usize,
        /// Output (or measurement) length.
        output: usize,
    },
}

impl InverseError {
    /// The parameter field the error is about, if any.
    #[must_use]
    pub fn field(&self) -> Option<ParamField> {
        match self {
            Self::NotFinite { field, .. }
            | Self::NotPositive { field, .. }
            | Self::Negative { field, .. }
            | Self::ZeroSlope { field }
            | Self::DerivedOverflow { field, .. } => Some(*field),
            Self::TooManyPlays { .. } => Some(ParamField::N),
            Self::Range(_) | Self::LengthMismatch { .. } => None,
        }
    }
}

impl fmt::Display for InverseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite { field, value } => write!(f, "{field} = {value} is not finite"),
            Self::NotPositive { field, value } => write!(f, "{field} = {value} must be > 0"),
            Self::Negative { field, value } => write!(f, "{field} = {value} must be >= 0"),
            Self::ZeroSlope { field } => write!(f, "{field} (a2) must be nonzero"),
            Self::TooManyPlays { n, max } => write!(f, "n = {n} exceeds the maximum {max}"),
            Self::DerivedOverflow { field, j } => write!(
                f,
                "{field} is too large: threshold or weight of play j = {j} overflows"
            ),
            Self::Range(e) => write!(f, "{e}"),
            Self::LengthMismatch { input, output } => write!(
                f,
                "input has {input} samples but output/measurement has {output}"
            ),
        }
    }
}

impl core::error::Error for InverseError {}

/// Parameters of the inverse generalized P–I model, eqs. (1)–(5) and the
/// scalings of Section 2.2: the `[inverse]` table of an inverse-model file.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct InversePiParams {
    /// N: play operators j = 1..N besides the j = 0 term (≤ [`MAX_PLAYS`]).
    pub n: usize,
    /// c_v > 0: output scaling, v = c_v·u (u dimensionless, v in V).
    pub c_v: f64,
    /// c_y > 0: input scaling, r = y/c_y (y in L/min).
    pub c_y: f64,
    /// [a_ℓ1, a_ℓ2, a_ℓ3, a_ℓ4] of γ_l⁻¹ (rising input), eq. (3).
    pub a_l: [f64; 4],
    /// [a_r1, a_r2, a_r3, a_r4] of γ_r⁻¹ (falling input), eq. (3).
    pub a_r: [f64; 4],
    /// b_q ≥ 0: threshold step, q_j = b_q·j, eq. (4) (scaled input units).
    pub b_q: f64,
    /// [c_g0, c_g1, c_g2]: g₀ = c_g0, g_j = c_g1·exp(c_g2·q_j), eq. (5).
    pub c_g: [f64; 3],
}

impl InversePiParams {
    /// The parameters printed in the paper, eqs. (7)–(10), with N = 10 and
    /// c_v = c_y = 10.
    ///
    /// # They saturate at half the tracked flow
    /// Measured with this crate (test `paper_preset_domain` in
    /// `tests/hysteresis_inverse.rs`, checked against a 30-digit mpmath
    /// evaluation of the same formulas). With c_y = 10, G = Σg_j = 4.538966
    /// and S = Σ_{j≥1} g_j q_j = −0.019208:
    ///
    /// - **atanh domain.** Rising from rest the plays follow r − q_j, so
    ///   z = G·r − S, and the left argument a_ℓ2·z − a_ℓ3 reaches 1 at
    ///   **y = 4.7907 L/min**. Falling (plays at r + q_j, z = G·r + S) the
    ///   right argument a_r2·z − a_r3 stays ≥ 1 down to **y = 3.8457 L/min**.
    ///   The paper tracks triangles up to **9.6 L/min**, where the left
    ///   argument is 2.88.
    /// - **Actuator range.** Already inside the domain the command passes
    ///   +10 V: v = 10 V at **y = 3.6393 L/min** rising and 3.4955 L/min
    ///   falling (v = 0.61 V at y = 0). The paper's valve needs about 7.5 V
    ///   for 10 L/min (its Figure 3), so the printed values cannot be the
    ///   ones that produced Figures 5 and 6.
    ///
    /// So on the paper's 0–9.6 L/min triangle (0.01 Hz, T_s = 0.1 s) this
    /// preset sits at the +10 V limit for 628 of 1001 samples, 3.64–9.6 L/min
    /// rising and 9.6–3.50 L/min falling. The printed values are probably
    /// rounded or mis-transcribed (c_g2 = −0.000001 makes all g_j ≈ c_g1);
    /// identify your own.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            n: 10,
            c_v: 10.0,
            c_y: 10.0,
            a_l: [0.461584, 0.860918, 0.888605, -0.714533],
            a_r: [0.376703, 1.079503, 0.863578, -0.554349],
            b_q: 0.000403,
            c_g: [13.204966, -0.866600, -0.000001],
        }
    }

    /// Checks every rule: N ≤ [`MAX_PLAYS`], all numbers finite, c_v > 0,
    /// c_y > 0, b_q ≥ 0, a₂ ≠ 0 for both envelopes, and all derived q_j and
    /// g_j finite. Fields are checked in declaration order; the first
    /// failure is returned.
    ///
    /// # Errors
    /// The first [`InverseError`] found, naming the field.
    pub fn validate(&self) -> Result<(), InverseError> {
        self.validate_fields()?;
        for j in 1..=self.n {
            check_derived(j, self.threshold(j), self.weight(j))?;
        }
        Ok(())
    }

    /// Every rule of [`validate`](Self::validate) except the derived q_j,
    /// g_j (which [`InversePi::new`] checks as it computes them).
    fn validate_fields(&self) -> Result<(), InverseError> {
        if self.n > MAX_PLAYS {
            return Err(InverseError::TooManyPlays {
                n: self.n,
                max: MAX_PLAYS,
            });
        }
        positive(ParamField::CV, self.c_v)?;
        positive(ParamField::CY, self.c_y)?;
        for (side, a) in [(0, &self.a_l), (1, &self.a_r)] {
            let field = |i| {
                if side == 0 {
                    ParamField::AL(i)
                } else {
                    ParamField::AR(i)
                }
            };
            for (i, &value) in a.iter().enumerate() {
                finite(field(i), value)?;
            }
            if a[1] == 0.0 {
                return Err(InverseError::ZeroSlope { field: field(1) });
            }
        }
        finite(ParamField::BQ, self.b_q)?;
        if self.b_q < 0.0 {
            return Err(InverseError::Negative {
                field: ParamField::BQ,
                value: self.b_q,
            });
        }
        for (i, &value) in self.c_g.iter().enumerate() {
            finite(ParamField::CG(i), value)?;
        }
        Ok(())
    }

    /// q_j = b_q·j (eq. 4), in scaled input units.
    #[must_use]
    pub fn threshold(&self, j: usize) -> f64 {
        self.b_q * j as f64
    }

    /// g_j of eq. (5): c_g0 for j = 0, c_g1·exp(c_g2·q_j) for j ≥ 1.
    #[must_use]
    pub fn weight(&self, j: usize) -> f64 {
        if j == 0 {
            self.c_g[0]
        } else {
            self.c_g[1] * libm::exp(self.c_g[2] * self.threshold(j))
        }
    }
}

/// q_j and g_j must be finite.
fn check_derived(j: usize, q: f64, g: f64) -> Result<(), InverseError> {
    if !q.is_finite() {
        return Err(InverseError::DerivedOverflow {
            field: ParamField::BQ,
            j,
        });
    }
    if !g.is_finite() {
        return Err(InverseError::DerivedOverflow {
            field: ParamField::CG(2),
            j,
        });
    }
    Ok(())
}

fn finite(field: ParamField, value: f64) -> Result<(), InverseError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(InverseError::NotFinite { field, value })
    }
}

fn positive(field: ParamField, value: f64) -> Result<(), InverseError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(InverseError::NotPositive { field, value })
    }
}

/// Saturation counts of a run (batch call, or stepping since the last
/// reset).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SeriesStats {
    /// Samples evaluated.
    pub samples: u64,
    /// Samples whose atanh argument left (−1 + ε, 1 − ε) and was clamped.
    pub domain_clamped: u64,
    /// Samples whose voltage reached the actuator range and was clamped.
    pub range_clamped: u64,
    /// Samples with either clamp (the `saturated` flag).
    pub saturated: u64,
}

/// Everything that is fixed once the parameters are known.
#[derive(Debug, Clone, PartialEq)]
struct Plan {
    params: InversePiParams,
    range: VoltRange,
    /// q_j at index j (index 0 unused, 0).
    q: [f64; MAX_PLAYS + 1],
    /// g_j at index j (g₀ at 0).
    g: [f64; MAX_PLAYS + 1],
    /// A_m = g₀ + g₁ + … + g_m (summed in that order).
    a: [f64; MAX_PLAYS + 1],
    /// B_m = g₁q₁ + … + g_m q_m (B₀ = 0).
    b: [f64; MAX_PLAYS + 1],
    env: [InverseEnvelope; 2],
}

/// Plays lo < j ≤ `hi` that were last dragged by one earlier segment and
/// are frozen at P_j = ρ − σ·q_j (see the module docs); `lo` is the `hi`
/// of the group above it, or m for the top group.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Group {
    /// ρ: the input at which that segment ended (0 for plays never moved).
    rho: f64,
    /// σ: that segment's direction, +1 rising, −1 falling; 0 for plays
    /// never moved (P_j = 0).
    sigma: f64,
    /// Σ g_j P_j over the plays of all groups below this one.
    f_below: f64,
    /// The highest play index of the group.
    hi: usize,
}

impl Group {
    /// Plays 1..=n at rest: P_j = 0.
    const fn rest(n: usize) -> Self {
        Self {
            rho: 0.0,
            sigma: 0.0,
            f_below: 0.0,
            hi: n,
        }
    }
}

/// The frozen groups, bottom (hi = N) at index 0, `hi` strictly
/// decreasing upwards, so at most N of them; the slot above the top is
/// scratch.
type Groups = [Group; MAX_PLAYS + 1];

/// The small, hot part of the model's memory: the current segment.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    /// Groups in use, 1..=N (1 when N = 0).
    depth: usize,
    /// Plays 1..=m are dragged; m < hi of the top group unless the bottom
    /// group is the top and m = N.
    m: usize,
    /// C_m of the current segment.
    c: f64,
    /// The input play m + 1 is dragged beyond (s·∞ when all N are).
    t_next: f64,
    r_prev: f64,
    branch: Branch,
}

/// The memory of the model: the current segment and the stack of frozen
/// groups (see the module docs).
#[derive(Debug, Clone, PartialEq)]
struct State {
    seg: Segment,
    groups: Groups,
}

/// One evaluated sample, before it is packed for a caller.
struct Sample {
    v: f64,
    branch: Branch,
    domain: bool,
    range: bool,
}

/// The inverse generalized P–I model Φ̂⁻¹ = c_v·Φ⁻¹[·/c_y], ready to run:
/// thresholds and weights precomputed, state inline, no allocation.
///
/// # Example
/// ```
/// use ehvs_core::feedforward::Branch;
/// use ehvs_core::actuator::VoltRange;
/// use ehvs_core::inverse::{InversePi, InversePiParams};
///
/// let mut ff = InversePi::new(InversePiParams::paper(), VoltRange::default())?;
/// let up = ff.step(2.0); // rising from rest: left branch
/// assert_eq!(up.branch, Branch::Left);
/// assert!(!up.saturated && (up.v - 6.726).abs() < 1e-3);
/// let top = ff.step(6.0); // beyond the preset's domain: clamped
/// assert!(top.saturated && top.v == 10.0);
/// assert_eq!(ff.step(5.0).branch, Branch::Right);
/// assert_eq!(ff.stats().saturated, 2);
/// # Ok::<(), ehvs_core::inverse::InverseError>(())
/// ```
///
/// Stepping ([`step`](Self::step) or the [`Feedforward`] trait) advances
/// the model's own state; the batch functions ([`eval_series`](Self::eval_series),
/// [`sum_abs_error`](Self::sum_abs_error)) start from rest and leave it
/// untouched, and give bit-identical numbers to stepping a fresh model.
#[derive(Debug, Clone, PartialEq)]
pub struct InversePi {
    plan: Plan,
    state: State,
    stats: SeriesStats,
}

impl InversePi {
    /// Builds the model from validated parameters and an actuator range.
    ///
    /// # Errors
    /// Any [`InverseError`] of [`InversePiParams::validate`], and
    /// [`InverseError::Range`] where [`VoltRange::validate`] fails.
    pub fn new(params: InversePiParams, range: VoltRange) -> Result<Self, InverseError> {
        // Same checks and order as `InversePiParams::validate`, but each
        // exponential of eq. (5) is computed once.
        params.validate_fields()?;
        let n = params.n;
        let mut q = [0.0; MAX_PLAYS + 1];
        let mut g = [0.0; MAX_PLAYS + 1];
        let mut a = [0.0; MAX_PLAYS + 1];
        let mut b = [0.0; MAX_PLAYS + 1];
        g[0] = params.weight(0);
        a[0] = g[0];
        for j in 1..=n {
            q[j] = params.threshold(j);
            g[j] = params.weight(j);
            check_derived(j, q[j], g[j])?;
            a[j] = a[j - 1] + g[j];
            b[j] = b[j - 1] + g[j] * q[j];
        }
        range.validate().map_err(InverseError::Range)?;
        // Validated above, so these cannot fail.
        let env = [
            InverseEnvelope::new(params.a_l).map_err(|_| InverseError::ZeroSlope {
                field: ParamField::AL(1),
            })?,
            InverseEnvelope::new(params.a_r).map_err(|_| InverseError::ZeroSlope {
                field: ParamField::AR(1),
            })?,
        ];
        let plan = Plan {
            params,
            range,
            q,
            g,
            a,
            b,
            env,
        };
        let state = plan.rest();
        Ok(Self {
            plan,
            state,
            stats: SeriesStats::default(),
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &InversePiParams {
        &self.plan.params
    }

    /// The actuator range.
    #[must_use]
    pub fn range(&self) -> VoltRange {
        self.plan.range
    }

    /// The branch of the last sample (`Left` at rest).
    #[must_use]
    pub fn branch(&self) -> Branch {
        self.state.seg.branch
    }

    /// Saturation counts since construction or the last reset.
    #[must_use]
    pub fn stats(&self) -> SeriesStats {
        self.stats
    }

    /// The current play outputs R_{q_j}\[r\](k) for j = 1..N (index j − 1;
    /// entries beyond N are 0): for inspection and tests.
    #[must_use]
    pub fn play_outputs(&self) -> [f64; MAX_PLAYS] {
        let mut out = [0.0; MAX_PLAYS];
        let (st, groups) = (&self.state.seg, &self.state.groups);
        let n = self.plan.params.n.min(MAX_PLAYS);
        let s = sign(st.branch);
        let mut lo = st.m.min(n);
        for (j, o) in out.iter_mut().enumerate().take(lo) {
            *o = st.r_prev - s * self.plan.q[j + 1];
        }
        for g in groups.iter().take(st.depth).rev() {
            let hi = g.hi.min(n);
            for (j, o) in out.iter_mut().enumerate().take(hi).skip(lo) {
                *o = g.rho - g.sigma * self.plan.q[j + 1];
            }
            lo = lo.max(hi);
        }
        out
    }

    /// Advances one sample with desired flow `y_lpm` (L/min) and returns the
    /// valve command Φ̂⁻¹\[y\](k) in V, always finite and inside the range.
    #[inline]
    pub fn step(&mut self, y_lpm: f64) -> FfOutput {
        let r = y_lpm / self.plan.params.c_y;
        let st = &mut self.state;
        let (z, branch) = self.plan.advance(&mut st.seg, &mut st.groups, r);
        let s = self.plan.output(z, branch);
        self.stats.add(&s);
        FfOutput {
            v: s.v,
            branch: s.branch,
            saturated: s.domain | s.range,
        }
    }

    /// Returns to rest (r = 0, all plays 0, left branch) and clears the
    /// counts: afterwards the model equals a freshly built one.
    pub fn reset(&mut self) {
        self.state = self.plan.rest();
        self.stats = SeriesStats::default();
    }

    /// Evaluates Φ̂⁻¹ over a whole record `y_lpm` (L/min) from rest, writing
    /// volts to `out_v`; the model's own state is not used or changed.
    ///
    /// Built for speed (identification calls it for every candidate): the
    /// record runs in blocks of [`BLOCK`] samples, the O(1) memory part of
    /// a block first (r = y/c_y, the plays, z and each sample's envelope
    /// coefficients), then all its envelopes in one loop with per-sample
    /// coefficients, so that the atanh of neighbouring samples overlap and
    /// vectorise even when noise flips the branch every other sample. The
    /// operations are those of [`step`](Self::step), in the same order: the
    /// results are the same bits as stepping a fresh model. About 7 ns per
    /// sample for N = 10 (bench `eval_series_1001`).
    ///
    /// # Errors
    /// [`InverseError::LengthMismatch`] if the slices differ in length.
    pub fn eval_series(
        &self,
        y_lpm: &[f64],
        out_v: &mut [f64],
    ) -> Result<SeriesStats, InverseError> {
        if y_lpm.len() != out_v.len() {
            return Err(InverseError::LengthMismatch {
                input: y_lpm.len(),
                output: out_v.len(),
            });
        }
        let mut stats = SeriesStats::default();
        self.plan.batch(y_lpm, |start, blk| {
            if let Some(vs) = out_v.get_mut(start..start + blk.len) {
                let (mut dom, mut rng, mut sat) = (0u64, 0u64, 0u64);
                let coef = blk.x.iter().zip(blk.a1.iter().zip(&blk.a4));
                for (v, (&x, (&a1, &a4))) in vs.iter_mut().zip(coef) {
                    let (vi, d, r) = self.plan.envelope_output(x, a1, a4);
                    *v = vi;
                    dom += u64::from(d);
                    rng += u64::from(r);
                    sat += u64::from(d | r);
                }
                stats.merge(&SeriesStats {
                    samples: blk.len as u64,
                    domain_clamped: dom,
                    range_clamped: rng,
                    saturated: sat,
                });
            }
        });
        Ok(stats)
    }

    /// The identification cost of eq. (6) for measured input voltages
    /// `v_meas_v` (V) and measured flows `y_lpm` (L/min), from rest:
    ///
    /// ```text
    /// L = Σ_k |v(k)/c_v − Φ⁻¹[y/c_y](k)| = (1/c_v) Σ_k |v(k) − Φ̂⁻¹[y](k)|,
    /// ```
    ///
    /// evaluated as the right-hand side with Φ̂⁻¹ exactly as in
    /// [`eval_series`](Self::eval_series) (clamps included). The absolute
    /// errors are summed in four interleaved partial sums (sample k into
    /// sum k mod 4, each in sample order), then ((s₀ + s₁) + (s₂ + s₃)),
    /// then divided by c_v once. Never NaN; it overflows to +∞ only for
    /// absurd scales (a range near ±f64::MAX or c_v near 1e-308).
    ///
    /// # Errors
    /// [`InverseError::LengthMismatch`] if the slices differ in length.
    pub fn sum_abs_error(&self, y_lpm: &[f64], v_meas_v: &[f64]) -> Result<f64, InverseError> {
        if y_lpm.len() != v_meas_v.len() {
            return Err(InverseError::LengthMismatch {
                input: y_lpm.len(),
                output: v_meas_v.len(),
            });
        }
        let mut sums = [0.0; 4];
        self.plan.batch(y_lpm, |start, blk| {
            if let Some(ms) = v_meas_v.get(start..start + blk.len) {
                // `start` is a multiple of BLOCK, so sample start + k goes
                // to sum k mod 4: four lanes, each in sample order.
                let mut lanes = ms
                    .chunks_exact(4)
                    .zip(blk.x.chunks_exact(4))
                    .zip(blk.a1.chunks_exact(4).zip(blk.a4.chunks_exact(4)));
                for ((vm, x), (a1, a4)) in &mut lanes {
                    for l in 0..4 {
                        let v = self.plan.envelope_output(x[l], a1[l], a4[l]).0;
                        sums[l] += (vm[l] - v).abs();
                    }
                }
                let done = ms.len() - ms.len() % 4;
                for (l, (&vm, i)) in ms[done..].iter().zip(done..).enumerate() {
                    let v = self.plan.envelope_output(blk.x[i], blk.a1[i], blk.a4[i]).0;
                    sums[l] += (vm - v).abs();
                }
            }
        });
        Ok(((sums[0] + sums[1]) + (sums[2] + sums[3])) / self.plan.params.c_v)
    }
}

/// Whether r is beyond threshold t in the direction of `branch` (never for
/// t = s·∞ or a NaN input).
#[inline(always)]
fn passed(branch: Branch, r: f64, t: f64) -> bool {
    match branch {
        Branch::Left => r > t,
        Branch::Right => r < t,
    }
}

/// s = +1 on the left (rising) branch, −1 on the right.
#[inline(always)]
fn sign(branch: Branch) -> f64 {
    match branch {
        Branch::Left => 1.0,
        Branch::Right => -1.0,
    }
}

impl Plan {
    /// The state at rest: r = 0, all plays 0, left branch, no play dragged.
    fn rest(&self) -> State {
        let groups = [Group::rest(self.params.n); MAX_PLAYS + 1];
        let mut seg = Segment {
            depth: 1,
            m: 0,
            c: 0.0,
            t_next: 0.0,
            r_prev: 0.0,
            branch: Branch::Left,
        };
        seg.t_next = self.next_threshold(&seg, &groups);
        State { seg, groups }
    }

    /// The top group (the one holding play m + 1).
    #[inline(always)]
    fn top(seg: &Segment, groups: &Groups) -> Group {
        let i = seg.depth.saturating_sub(1);
        groups.get(i).copied().unwrap_or(groups[0])
    }

    /// Σ_{j>m} g_j P_j: the frozen plays' part of z.
    #[inline(always)]
    fn frozen_sum(&self, seg: &Segment, groups: &Groups) -> f64 {
        let g = Self::top(seg, groups);
        let (m, hi) = (seg.m.min(MAX_PLAYS), g.hi.min(MAX_PLAYS));
        g.f_below + g.rho * (self.a[hi] - self.a[m]) - g.sigma * (self.b[hi] - self.b[m])
    }

    /// C_m = Σ_{j>m} g_j P_j − s·B_m of the current segment.
    #[inline(always)]
    fn segment_offset(&self, seg: &Segment, groups: &Groups) -> f64 {
        self.frozen_sum(seg, groups) - sign(seg.branch) * self.b[seg.m.min(MAX_PLAYS)]
    }

    /// The input beyond which play m + 1 is dragged: P + s·q = ρ + (s − σ)·q
    /// of the top group. That is ρ for a group frozen in this direction
    /// (all its plays at once), ρ + 2s·q_j for one frozen in the other and
    /// s·q_j at rest; s·∞ (never passed) when all N plays are dragged.
    #[inline(always)]
    fn next_threshold(&self, seg: &Segment, groups: &Groups) -> f64 {
        let g = Self::top(seg, groups);
        let s = sign(seg.branch);
        let q = self.q[(seg.m + 1).min(MAX_PLAYS)];
        let t = g.rho + (s - g.sigma) * q;
        if seg.m < self.params.n {
            t
        } else {
            s * f64::INFINITY
        }
    }

    /// A branch change at input `seg.r_prev`: the dragged plays 1..=m freeze
    /// as a new top group (O(1), nothing is copied) and a segment starts
    /// in direction `branch` with no play dragged.
    #[inline(always)]
    fn reverse(&self, seg: &mut Segment, groups: &mut Groups, branch: Branch) {
        seg.branch = branch;
        if seg.m > 0 {
            let n = self.params.n;
            let wipe = seg.m >= n;
            let group = Group {
                rho: seg.r_prev,
                sigma: -sign(branch),
                f_below: if wipe {
                    0.0
                } else {
                    self.frozen_sum(seg, groups)
                },
                hi: seg.m,
            };
            // Every play dragged: the old groups are wiped out.
            let slot = if wipe { 0 } else { seg.depth };
            if let Some(g) = groups.get_mut(slot) {
                *g = group;
                seg.depth = slot + 1;
            }
            seg.m = 0;
            seg.c = self.segment_offset(seg, groups);
        }
        // (With m = 0 the segment moved no play: nothing to freeze, and C₀
        // does not depend on the direction; the threshold does.)
        seg.t_next = self.next_threshold(seg, groups);
    }

    /// Drags plays from m + 1 on while r is beyond their thresholds, a
    /// whole group at once where it was frozen in this direction; pops the
    /// groups it empties; updates C_m and the next threshold.
    #[inline(always)]
    fn drag(&self, seg: &mut Segment, groups: &mut Groups, r: f64) {
        let s = sign(seg.branch);
        loop {
            let g = Self::top(seg, groups);
            // Frozen in this direction (σ = s exactly: both are ±1 or 0).
            let same = g.sigma.to_bits() == s.to_bits();
            seg.m = if same { g.hi } else { seg.m + 1 };
            if seg.m >= g.hi && seg.depth > 1 {
                seg.depth -= 1;
            }
            seg.t_next = self.next_threshold(seg, groups);
            if !passed(seg.branch, r, seg.t_next) {
                break;
            }
        }
        seg.c = self.segment_offset(seg, groups);
    }

    /// The memory part of one sample, for the scaled input r = y/c_y: the
    /// branch rule, the plays (as dragged/frozen segment) and z of eq. (1).
    /// What every path runs.
    #[inline(always)]
    fn advance(&self, seg: &mut Segment, groups: &mut Groups, r: f64) -> (f64, Branch) {
        // The branch rule as bit arithmetic, not jumps: falling, or held
        // on the right branch.
        let (up, down) = (r > seg.r_prev, r < seg.r_prev);
        let right = down | (!up & (seg.branch == Branch::Right));
        let branch = if right { Branch::Right } else { Branch::Left };
        if branch != seg.branch {
            self.reverse(seg, groups, branch);
        }
        seg.r_prev = r;
        if passed(branch, r, seg.t_next) {
            self.drag(seg, groups, r);
        }
        let m = seg.m.min(MAX_PLAYS);
        (self.a[m] * r + seg.c, branch)
    }

    /// The envelope coefficients [a₁, a₂, a₃, a₄] of a branch.
    #[inline(always)]
    fn coefficients(&self, branch: Branch) -> [f64; 4] {
        self.env[branch as usize].coefficients()
    }

    /// The memoryless part of one sample: the envelope, c_v scaling and
    /// both clamps, as [`envelope_output`](Self::envelope_output) (the one
    /// place this arithmetic is written).
    #[inline(always)]
    fn output(&self, z: f64, branch: Branch) -> Sample {
        let [a1, a2, a3, a4] = self.coefficients(branch);
        let (v, domain, range) = self.envelope_output(a2 * z - a3, a1, a4);
        Sample {
            v,
            branch,
            domain,
            range,
        }
    }

    /// Runs the memory part over `y_lpm` from rest, in blocks of [`BLOCK`]
    /// samples, and hands each block to `finish(start, block)` in order
    /// (`start` indexes `y_lpm`). The block holds, per sample, the atanh
    /// argument a₂z − a₃ and the coefficients a₁, a₄ of that sample's
    /// branch, so the caller's envelope loop is the same arithmetic for
    /// every sample, whatever the branches: it vectorises even when noise
    /// reverses the input every other sample.
    #[inline(always)]
    fn batch(&self, y_lpm: &[f64], mut finish: impl FnMut(usize, &Block)) {
        let mut st = self.rest();
        let mut blk = Block {
            len: 0,
            x: [0.0; BLOCK],
            a1: [0.0; BLOCK],
            a4: [0.0; BLOCK],
        };
        let coef = [
            self.coefficients(Branch::Left),
            self.coefficients(Branch::Right),
        ];
        let c_y = self.params.c_y;
        for (b, yb) in y_lpm.chunks(BLOCK).enumerate() {
            // r = y/c_y first, as one vectorised pass (a division per sample
            // is otherwise a large part of the memory pass).
            for (x, &y) in blk.x.iter_mut().zip(yb) {
                *x = y / c_y;
            }
            for i in 0..yb.len().min(BLOCK) {
                let (z, branch) = self.advance(&mut st.seg, &mut st.groups, blk.x[i]);
                let [a1, a2, a3, a4] = coef[branch as usize];
                blk.x[i] = a2 * z - a3;
                blk.a1[i] = a1;
                blk.a4[i] = a4;
            }
            blk.len = yb.len().min(BLOCK);
            finish(b * BLOCK, &blk);
        }
    }
}

/// One block of [`Plan::batch`]: the memory part done, the envelopes to do.
struct Block {
    len: usize,
    /// a₂z − a₃ of the sample's branch (not yet clamped).
    x: [f64; BLOCK],
    /// a₁ of the sample's branch.
    a1: [f64; BLOCK],
    /// a₄ of the sample's branch.
    a4: [f64; BLOCK],
}

impl Plan {
    /// γ⁻¹ of eq. (3) for the argument x = a₂z − a₃ with the domain clamp
    /// of [`crate::envelope`] (the arithmetic of [`InverseEnvelope::eval`]),
    /// then v = c_v·u and the actuator clamp. Returns (v, domain clamped,
    /// range clamped).
    #[inline(always)]
    fn envelope_output(&self, x: f64, a1: f64, a4: f64) -> (f64, bool, bool) {
        let (x, domain) = crate::envelope::clamp_arg(x);
        let u = a1 * crate::envelope::atanh(x) - a4;
        let (v, range) = self.range.clamp(self.params.c_v * u);
        (v, domain, range)
    }
}

impl SeriesStats {
    #[inline(always)]
    fn merge(&mut self, other: &Self) {
        self.samples += other.samples;
        self.domain_clamped += other.domain_clamped;
        self.range_clamped += other.range_clamped;
        self.saturated += other.saturated;
    }

    #[inline(always)]
    fn add(&mut self, s: &Sample) {
        self.samples += 1;
        self.domain_clamped += u64::from(s.domain);
        self.range_clamped += u64::from(s.range);
        self.saturated += u64::from(s.domain | s.range);
    }
}

impl Feedforward for InversePi {
    fn step(&mut self, y_d_lpm: f64) -> FfOutput {
        InversePi::step(self, y_d_lpm)
    }

    fn reset(&mut self) {
        InversePi::reset(self);
    }
}

/// [`InversePi::eval_series`] for a parameter set: validates, precomputes
/// q_j, g_j (N exponentials) and the prefix sums, and evaluates `y_lpm`
/// from rest.
///
/// # Errors
/// Invalid parameters or range, or slices of different length.
pub fn eval_series(
    params: &InversePiParams,
    range: VoltRange,
    y_lpm: &[f64],
    out_v: &mut [f64],
) -> Result<SeriesStats, InverseError> {
    InversePi::new(*params, range)?.eval_series(y_lpm, out_v)
}

/// [`InversePi::sum_abs_error`] for a parameter set: the cost of eq. (6).
///
/// # Errors
/// Invalid parameters or range, or slices of different length.
pub fn sum_abs_error(
    params: &InversePiParams,
    range: VoltRange,
    y_lpm: &[f64],
    v_meas_v: &[f64],
) -> Result<f64, InverseError> {
    InversePi::new(*params, range)?.sum_abs_error(y_lpm, v_meas_v)
}
