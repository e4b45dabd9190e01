//! # gyrocal-model — the calibration model, shared by the STM32 firmware and the host
//!
//! Per axis, the lab procedure's model (§3.2):
//!
//! `calibrated_dps = S(T) · measured_dps − B(T)`
//!
//! optionally with constant cross-axis terms (scale matrix with misalignment, as imu_tk):
//! `calibrated_i = S_i(T)·m_i + Σ_{j≠i} C_ij·m_j − B_i(T)`.
//!
//! with `S` (dimensionless) and `B` (deg/s) polynomials in the sensor temperature `T` (°C),
//! coefficients in ascending powers, fitted over a calibrated range `[lo, hi]`.
//!
//! Outside the range a polynomial is never evaluated. The [`Extrapolation`] policy says what
//! is used there instead:
//! * [`Extrapolation::Clamp`] (PX4 and ArduPilot's choice): `P(clamp(T, lo, hi))`;
//! * [`Extrapolation::Linear`] with a margin `M` °C: the tangent at the nearer end,
//!   `P(e) + P'(e)·d` with `e` that end and `d = clamp(T − e, −M, M)`, so the slope the data
//!   showed is kept for `M` °C and the value is held beyond.
//!
//! **Thermal hysteresis** (optional, [`RateTerm`]): where the bias depends on the way the
//! temperature goes (the die lags the thermometer), the bias gains a term in the rate of
//! change of the reported temperature, `B(T, Ṫ) = B(T) + h·Ṫ`, with `Ṫ` in °C/min from
//! [`TempRate`] (a first-order lag over a window `W`: exact for a steady ramp):
//! `calibrated_i = … − B_i(T) − h_i·Ṫ`.
//!
//! Evaluation is Horner's rule in `f64` (with the derivative alongside for the tangent); the
//! host's `gyrocal apply` and the firmware call this same code, so they cannot disagree.
#![no_std]
#![deny(missing_docs)]

/// Most coefficients a polynomial may have (order 5).
pub const MAX_COEFFS: usize = 6;

/// Polynomial `c0 + c1·T + c2·T² + …` in temperature (°C), ascending powers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Poly {
    coeffs: [f64; MAX_COEFFS],
    len: usize,
}

/// A polynomial with no coefficient or more than [`MAX_COEFFS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PolyLenError(pub usize);

impl core::fmt::Display for PolyLenError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "a polynomial needs 1..={MAX_COEFFS} coefficients, got {}",
            self.0
        )
    }
}

impl Poly {
    /// From ascending coefficients (1 to [`MAX_COEFFS`] of them).
    pub fn new(coeffs: &[f64]) -> Result<Self, PolyLenError> {
        if coeffs.is_empty() || coeffs.len() > MAX_COEFFS {
            return Err(PolyLenError(coeffs.len()));
        }
        let mut c = [0.0; MAX_COEFFS];
        c[..coeffs.len()].copy_from_slice(coeffs);
        Ok(Self {
            coeffs: c,
            len: coeffs.len(),
        })
    }

    /// Const constructor for generated code: `coeffs[..len]` are used.
    pub const fn from_array(coeffs: [f64; MAX_COEFFS], len: usize) -> Self {
        Self { coeffs, len }
    }

    /// The constant polynomial `c0`.
    pub const fn constant(c0: f64) -> Self {
        Self {
            coeffs: [c0, 0.0, 0.0, 0.0, 0.0, 0.0],
            len: 1,
        }
    }

    /// Ascending coefficients.
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs[..self.len]
    }

    /// Order (number of coefficients − 1).
    pub fn order(&self) -> usize {
        self.len - 1
    }

    /// Value at `t` by Horner's rule.
    pub fn eval(&self, t: f64) -> f64 {
        self.coeffs[..self.len]
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * t + c)
    }

    /// Value and first derivative (per °C) at `t`, by Horner's rule carried for both.
    pub fn eval_with_slope(&self, t: f64) -> (f64, f64) {
        self.coeffs[..self.len]
            .iter()
            .rev()
            .fold((0.0, 0.0), |(v, d), &c| (v * t + c, d * t + v))
    }

    /// Value at a [`TempPoint`]: `P(at_c)` inside the range, the tangent
    /// `P(at_c) + P'(at_c)·beyond_c` outside.
    pub fn eval_at(&self, p: TempPoint) -> f64 {
        if p.beyond_c == 0.0 {
            self.eval(p.at_c)
        } else {
            let (v, d) = self.eval_with_slope(p.at_c);
            v + d * p.beyond_c
        }
    }
}

/// What a calibration does with a temperature outside its calibrated range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Extrapolation {
    /// Evaluate at the nearer end of the range: the value there, held.
    Clamp,
    /// Continue the tangent at the nearer end for `margin_c` °C, then hold its value.
    Linear {
        /// How far beyond the range the tangent is followed, °C (≥ 0).
        margin_c: f64,
    },
}

/// Where S and B are evaluated for one temperature: at `at_c` (inside the range, or its
/// nearer end), continued along the tangent by `beyond_c` °C (0 inside the range).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TempPoint {
    /// Temperature at which the polynomial and its slope are evaluated, °C.
    pub at_c: f64,
    /// Signed distance followed along the tangent beyond `at_c`, °C.
    pub beyond_c: f64,
}

impl TempPoint {
    /// A temperature inside the range.
    pub const fn at(temp_c: f64) -> Self {
        Self {
            at_c: temp_c,
            beyond_c: 0.0,
        }
    }

    /// The gradient of a polynomial's value here over its coefficients `c_0 … c_{n−1}`:
    /// `e^j + j·e^(j−1)·d` (`e` = `at_c`, `d` = `beyond_c`: beyond the range the value
    /// follows the tangent). Entries from `n` on are 0; `n` is at most [`MAX_COEFFS`].
    pub fn gradient(&self, n: usize) -> [f64; MAX_COEFFS] {
        let slope = self.slope_gradient(n);
        let mut g = [0.0; MAX_COEFFS];
        let mut e_j = 1.0;
        for (j, gj) in g.iter_mut().enumerate().take(n) {
            *gj = e_j + slope[j] * self.beyond_c;
            e_j *= self.at_c;
        }
        g
    }

    /// The gradient of a polynomial's slope dP/dT at `at_c` over its coefficients:
    /// `j·e^(j−1)`. Entries from `n` on are 0.
    pub fn slope_gradient(&self, n: usize) -> [f64; MAX_COEFFS] {
        let mut g = [0.0; MAX_COEFFS];
        let mut e_j = 1.0;
        for (j, gj) in g.iter_mut().enumerate().take(n).skip(1) {
            *gj = j as f64 * e_j;
            e_j *= self.at_c;
        }
        g
    }
}

/// Where a sample's temperature lies against the calibrated range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum RangeUse {
    /// Inside the calibrated range.
    Inside,
    /// Outside the range but within the linear margin: extrapolated along the tangent.
    Extrapolated,
    /// Beyond what the policy follows (or NaN): a held value.
    Held,
}

/// One axis: `calibrated = sensitivity(T) · measured − bias_dps(T)` (+ cross-axis terms).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisCal {
    /// Sensitivity S(T), dimensionless.
    pub sensitivity: Poly,
    /// Bias B(T) in deg/s.
    pub bias_dps: Poly,
    /// Cross-axis coefficients on the measured x, y, z (the entry of this axis itself is
    /// unused and 0): misalignment and cross-coupling, constant in T.
    pub cross: [f64; 3],
}

impl AxisCal {
    /// The identity calibration (S = 1, B = 0, no cross-axis terms).
    pub const IDENTITY: AxisCal = AxisCal {
        sensitivity: Poly::constant(1.0),
        bias_dps: Poly::constant(0.0),
        cross: [0.0; 3],
    };

    /// `S(T)·m[axis] + Σ_{j≠axis} cross[j]·m[j] − B(T)`, for all three measured rates.
    pub fn apply3(&self, axis: usize, measured_dps: [f64; 3], temp_c: f64) -> f64 {
        self.apply3_at(axis, measured_dps, TempPoint::at(temp_c))
    }

    /// [`AxisCal::apply3`] with S and B evaluated at a [`TempPoint`].
    pub fn apply3_at(&self, axis: usize, measured_dps: [f64; 3], p: TempPoint) -> f64 {
        let mut acc = self.sensitivity.eval_at(p) * measured_dps[axis % 3];
        for (j, (&c, &m)) in self.cross.iter().zip(measured_dps.iter()).enumerate() {
            if j != axis {
                acc += c * m;
            }
        }
        acc - self.bias_dps.eval_at(p)
    }

    /// `S(T)·measured − B(T)` at a temperature already clamped.
    pub fn apply(&self, measured_dps: f64, temp_c: f64) -> f64 {
        self.sensitivity.eval(temp_c) * measured_dps - self.bias_dps.eval(temp_c)
    }

    /// The measured rate the model predicts for a true rate: `(true + B(T)) / S(T)`.
    pub fn predict_measured(&self, true_dps: f64, temp_c: f64) -> f64 {
        (true_dps + self.bias_dps.eval(temp_c)) / self.sensitivity.eval(temp_c)
    }
}

/// A three-axis calibration fitted over `temp_range_c`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// `[low, high]` in °C, the range the coefficients were fitted over.
    pub temp_range_c: [f64; 2],
    /// What is used outside the range.
    pub extrapolation: Extrapolation,
    /// x, y, z.
    pub axes: [AxisCal; 3],
    /// The bias's dependence on the temperature's rate of change (thermal hysteresis), if
    /// the calibration has one.
    pub rate_term: Option<RateTerm>,
}

/// The bias per rate of change of the reported temperature: `B(T, Ṫ) = B(T) + h·Ṫ` per axis,
/// `Ṫ` from a [`TempRate`] over `window_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateTerm {
    /// The [`TempRate`] window, s.
    pub window_s: f64,
    /// `h` per axis (x, y, z), deg/s per °C/min.
    pub bias_dps_per_c_per_min: [f64; 3],
}

/// The rate of change of a temperature stream, °C/min: a first-order lag `L` of the
/// temperature, `L_k = L_{k−1} + a·(T_k − L_{k−1})` with `a = Δt/(W + Δt)`, and
/// `Ṫ_k = (T_k − L_k)/W`. On a steady ramp of `r` °C/s the lag settles at exactly `r·W`
/// behind, so `Ṫ` is the ramp's rate; the noise of the reading is averaged over about `W`.
/// It starts at 0 (`L` = the first reading); a NaN reading leaves the state as it was and
/// gives the rate before it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TempRate {
    window_s: f64,
    lagged_c: f64,
    rate_c_per_min: f64,
    started: bool,
}

impl TempRate {
    /// A filter over `window_s` seconds (> 0).
    pub const fn new(window_s: f64) -> TempRate {
        TempRate {
            window_s,
            lagged_c: 0.0,
            rate_c_per_min: 0.0,
            started: false,
        }
    }

    /// The rate at a new reading `temp_c` taken `dt_s` after the one before, °C/min.
    pub fn update(&mut self, temp_c: f64, dt_s: f64) -> f64 {
        if temp_c.is_nan() {
            return self.rate_c_per_min;
        }
        if !self.started {
            self.lagged_c = temp_c;
            self.started = true;
            return 0.0;
        }
        let a = dt_s / (self.window_s + dt_s);
        self.lagged_c += a * (temp_c - self.lagged_c);
        self.rate_c_per_min = 60.0 * (temp_c - self.lagged_c) / self.window_s;
        self.rate_c_per_min
    }
}

/// The result of calibrating one three-axis sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied {
    /// Calibrated rates in deg/s, x, y, z.
    pub rate_dps: [f64; 3],
    /// Where the temperature was against the calibrated range.
    pub range: RangeUse,
}

impl Calibration {
    /// Where S and B are evaluated for `temp_c` under the extrapolation policy, and where
    /// `temp_c` lies. A NaN temperature is held at the range's middle.
    pub fn temp_point(&self, temp_c: f64) -> (TempPoint, RangeUse) {
        let [lo, hi] = self.temp_range_c;
        if temp_c.is_nan() {
            return (TempPoint::at(0.5 * (lo + hi)), RangeUse::Held);
        }
        let edge = if temp_c < lo {
            lo
        } else if temp_c > hi {
            hi
        } else {
            return (TempPoint::at(temp_c), RangeUse::Inside);
        };
        match self.extrapolation {
            Extrapolation::Clamp => (TempPoint::at(edge), RangeUse::Held),
            Extrapolation::Linear { margin_c } => {
                let d = temp_c - edge;
                if d.abs() <= margin_c {
                    (
                        TempPoint {
                            at_c: edge,
                            beyond_c: d,
                        },
                        RangeUse::Extrapolated,
                    )
                } else {
                    let beyond_c = if d < 0.0 { -margin_c } else { margin_c };
                    (
                        TempPoint {
                            at_c: edge,
                            beyond_c,
                        },
                        RangeUse::Held,
                    )
                }
            }
        }
    }

    /// Calibrates one sample (x, y, z in deg/s) at the sensor temperature `temp_c` (°C),
    /// the temperature steady (a [`RateTerm`] adds nothing).
    pub fn apply(&self, measured_dps: [f64; 3], temp_c: f64) -> Applied {
        self.apply_with_rate(measured_dps, temp_c, 0.0)
    }

    /// Calibrates one sample at `temp_c` changing by `temp_rate_c_per_min` (°C/min, from a
    /// [`TempRate`] over the [`RateTerm`]'s window): `… − h_i·Ṫ` where the calibration has
    /// a rate term.
    pub fn apply_with_rate(
        &self,
        measured_dps: [f64; 3],
        temp_c: f64,
        temp_rate_c_per_min: f64,
    ) -> Applied {
        let (p, range) = self.temp_point(temp_c);
        let mut rate_dps = [0.0; 3];
        for (i, (out, axis)) in rate_dps.iter_mut().zip(self.axes.iter()).enumerate() {
            *out = axis.apply3_at(i, measured_dps, p);
            if let Some(r) = &self.rate_term {
                *out -= r.bias_dps_per_c_per_min[i] * temp_rate_c_per_min;
            }
        }
        Applied { rate_dps, range }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_rate_settles_on_a_ramp_and_averages_noise() {
        // 0.5 degC/min at 1 Hz: after ten windows the rate is the ramp's to 1e-4
        let mut f = TempRate::new(120.0);
        let mut last = 0.0;
        for k in 0..1200 {
            last = f.update(20.0 + 0.5 * f64::from(k) / 60.0, 1.0);
        }
        assert!((last - 0.5).abs() < 1e-4, "{last}");
        // a NaN reading keeps the state
        assert_eq!(f.update(f64::NAN, 1.0), last);
        // steady: the rate decays to zero
        let mut g = TempRate::new(60.0);
        for _ in 0..2000 {
            last = g.update(25.0, 0.1);
        }
        assert_eq!(last, 0.0);
    }

    #[test]
    fn horner_matches_powers() {
        let p = Poly::new(&[1.5, -0.25, 0.01, 3e-4]).unwrap();
        for &t in &[-16.0, 0.0, 10.0, 25.0, 40.0] {
            let direct = 1.5 - 0.25 * t + 0.01 * t * t + 3e-4 * t * t * t;
            assert!((p.eval(t) - direct).abs() < 1e-12);
        }
        assert_eq!(p.order(), 3);
        assert!(Poly::new(&[]).is_err());
        assert!(Poly::new(&[0.0; 7]).is_err());
    }

    #[test]
    fn apply_inverts_predict_and_clamps() {
        let axis = AxisCal {
            sensitivity: Poly::new(&[1.05, -0.0009231]).unwrap(),
            bias_dps: Poly::new(&[-0.1716, 0.01388]).unwrap(),
            cross: [0.0; 3],
        };
        let cal = Calibration {
            temp_range_c: [-16.0, 40.0],
            extrapolation: Extrapolation::Clamp,
            axes: [axis, AxisCal::IDENTITY, axis],
            rate_term: None,
        };
        let m = axis.predict_measured(13.6, 25.0);
        let out = cal.apply([m, 2.0, m], 25.0);
        assert!((out.rate_dps[0] - 13.6).abs() < 1e-12);
        assert_eq!(out.rate_dps[1], 2.0);
        assert_eq!(out.range, RangeUse::Inside);
        let hot = cal.apply([m, 0.0, 0.0], 60.0);
        assert_eq!(hot.range, RangeUse::Held);
        assert_eq!(hot.rate_dps[0], axis.apply(m, 40.0));
        assert_eq!(cal.apply([0.0; 3], f64::NAN).range, RangeUse::Held);
        // cross-axis terms: z picks up 1 % of x
        let mut c2 = cal;
        c2.axes[2].cross = [0.01, 0.0, 0.0];
        let out = c2.apply([10.0, 0.0, m], 25.0);
        assert!((out.rate_dps[2] - (axis.apply(m, 25.0) + 0.1)).abs() < 1e-12);
        assert_eq!(out.rate_dps[0], axis.apply(10.0, 25.0));
    }

    #[test]
    fn slope_is_the_derivative() {
        let p = Poly::new(&[1.5, -0.25, 0.01, 3e-4]).unwrap();
        for &t in &[-16.0, 0.0, 10.0, 40.0] {
            let (v, d) = p.eval_with_slope(t);
            assert_eq!(v, p.eval(t));
            assert!((d - (-0.25 + 0.02 * t + 9e-4 * t * t)).abs() < 1e-12);
        }
    }

    #[test]
    fn linear_extrapolation_follows_the_tangent_for_the_margin_then_holds() {
        // a cubic bias whose tail turns away fast outside [0, 30]
        let axis = AxisCal {
            sensitivity: Poly::new(&[1.0, 1e-3]).unwrap(),
            bias_dps: Poly::new(&[0.1, 0.01, 0.0, 2e-5]).unwrap(),
            cross: [0.0; 3],
        };
        let cal = Calibration {
            temp_range_c: [0.0, 30.0],
            extrapolation: Extrapolation::Linear { margin_c: 5.0 },
            axes: [axis; 3],
            rate_term: None,
        };
        let (b_hi, db_hi) = axis.bias_dps.eval_with_slope(30.0);
        let (s_hi, ds_hi) = axis.sensitivity.eval_with_slope(30.0);
        // inside: the polynomial itself, bit for bit
        let r = cal.apply([2.0; 3], 12.5);
        assert_eq!(r.range, RangeUse::Inside);
        assert_eq!(r.rate_dps[0], axis.apply(2.0, 12.5));
        // 3 degC above: the tangent
        let r = cal.apply([2.0; 3], 33.0);
        assert_eq!(r.range, RangeUse::Extrapolated);
        let want = (s_hi + 3.0 * ds_hi) * 2.0 - (b_hi + 3.0 * db_hi);
        assert!(
            (r.rate_dps[0] - want).abs() < 1e-14,
            "{} {want}",
            r.rate_dps[0]
        );
        // beyond the margin: the tangent's value at the margin, held
        let far = cal.apply([2.0; 3], 50.0);
        assert_eq!(far.range, RangeUse::Held);
        assert_eq!(far.rate_dps[0], cal.apply([2.0; 3], 35.0).rate_dps[0]);
        // below: the tangent at the low end, continued downwards
        let (b_lo, db_lo) = axis.bias_dps.eval_with_slope(0.0);
        let r = cal.apply([0.0; 3], -2.0);
        assert!((r.rate_dps[0] + (b_lo - 2.0 * db_lo)).abs() < 1e-14);
        // a zero margin is the clamp
        let zero = Calibration {
            extrapolation: Extrapolation::Linear { margin_c: 0.0 },
            ..cal
        };
        let clamp = Calibration {
            extrapolation: Extrapolation::Clamp,
            ..cal
        };
        assert_eq!(
            zero.apply([2.0; 3], 41.0).rate_dps,
            clamp.apply([2.0; 3], 41.0).rate_dps
        );
    }
}
