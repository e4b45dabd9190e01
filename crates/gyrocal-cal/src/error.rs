//! Why a calibration could not be made or read: the session reader's error, the manifest's
//! or the calibration file's problem with where it is, fit options that do not go
//! together, or what the campaign lacks. Messages speak of the library's options
//! ([`crate::FitOptions`]); a front end names its own flags for them.

use gyrocal_io::InputError;
use std::path::PathBuf;

/// Why a calibration could not be made or read.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CalError {
    /// A session file could not be read: the reader's error, with its file:line:column.
    Input(InputError),
    /// The campaign manifest cannot be read, does not parse, or lists a session wrongly:
    /// `at` names the file and, where it applies, the session and segment.
    Manifest {
        /// The manifest, and the session and segment concerned.
        at: String,
        /// What is wrong and what to give instead.
        problem: String,
    },
    /// A session's data do not suit the fit (a file not found, rows past its end, a turn
    /// with missing samples): `at` names the session and segment.
    Session {
        /// The session, and the segment concerned.
        at: String,
        /// What is wrong.
        problem: String,
    },
    /// A calibration file (cal.json) that cannot be used: `what` names it.
    CalFile {
        /// The file, or the field concerned.
        what: String,
        /// What is wrong.
        problem: String,
    },
    /// Fit options that do not go together.
    Options(OptionConflict),
    /// What the campaign lacks for the fit asked, and what to record.
    Campaign(Shortfall),
}

/// Fit options ([`crate::FitOptions`]) that do not go together.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum OptionConflict {
    /// Polynomial orders given to the lab procedure's method, which fits straight lines.
    OrdersWithLabProcedure,
    /// A sensitivity order given to a bias-only calibration, whose S(T) is given.
    SensitivityOrderWithBiasOnly,
    /// A given S(T) (an earlier calibration's) with the lab procedure's method, which
    /// measures S from its rotations.
    SensitivityFromWithLabProcedure,
    /// The matrix model with a method other than the joint fit.
    MatrixModelNeedsJoint,
    /// A polynomial order above the largest supported.
    OrderAboveMax {
        /// The largest order supported.
        max: usize,
    },
}

/// Which temperature polynomial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Curve {
    /// The bias B(T).
    Bias,
    /// The sensitivity S(T).
    Sensitivity,
}

/// What the campaign lacks for the fit asked.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Shortfall {
    /// Every session is a verification session.
    NoSessions {
        /// The manifest.
        manifest: PathBuf,
        /// How many verification sessions it lists.
        verification: usize,
    },
    /// Some sessions have a temperature column and `session` has none.
    TemperatureMissing {
        /// The manifest.
        manifest: PathBuf,
        /// The first session without one.
        session: String,
    },
    /// The lab procedure's method without session temperatures.
    LabNeedsTemperatures {
        /// The manifest.
        manifest: PathBuf,
    },
    /// No session rotates about `axis`, and no S(T) is given.
    NoRotation {
        /// The manifest.
        manifest: PathBuf,
        /// The axis, `"x"`, `"y"` or `"z"`.
        axis: &'static str,
    },
    /// The lab procedure's slope line of `axis` needs a static session and a rotation at
    /// two temperatures or more; `found` temperatures have both.
    LabSlopeTemperatures {
        /// The axis.
        axis: &'static str,
        /// Temperatures with a static session and a rotation about the axis.
        found: usize,
    },
    /// The lab procedure's slope temperatures of `axis` are all equal.
    LabSlopeTemperaturesEqual {
        /// The axis.
        axis: &'static str,
    },
    /// The lab procedure's bias line needs static sessions at two temperatures or more.
    LabBiasTemperatures {
        /// Static sessions found.
        found: usize,
    },
    /// A polynomial of `order` needs `order + 1` temperatures; the campaign has `have`.
    OrderNeedsTemperatures {
        /// The axis.
        axis: &'static str,
        /// Which polynomial.
        curve: Curve,
        /// The order asked.
        order: usize,
        /// Temperatures the campaign has for it (with rotations about the axis for S).
        have: usize,
    },
    /// The normal equations are singular: the data cannot determine the polynomials.
    Underdetermined {
        /// The axis.
        axis: &'static str,
        /// The order of S(T), where it is fitted.
        sensitivity_order: Option<usize>,
        /// The order of B(T).
        bias_order: usize,
    },
}

impl std::fmt::Display for OptionConflict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OptionConflict::OrdersWithLabProcedure => f.write_str(
                "polynomial orders apply to the joint fit: the lab procedure's method fits straight lines",
            ),
            OptionConflict::SensitivityOrderWithBiasOnly => f.write_str(
                "a sensitivity order does not apply to a bias-only calibration: S(T) is given, not fitted",
            ),
            OptionConflict::SensitivityFromWithLabProcedure => f.write_str(
                "an earlier calibration's S(T) goes with the joint fit: the lab procedure's method measures S from its rotations",
            ),
            OptionConflict::MatrixModelNeedsJoint => f.write_str(
                "the matrix model needs the joint fit: the lab procedure and the bias-only calibration fit one sensitivity per axis",
            ),
            OptionConflict::OrderAboveMax { max } => {
                write!(f, "polynomial order above {max} is not supported")
            }
        }
    }
}

impl std::fmt::Display for Shortfall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Shortfall::NoSessions { manifest, verification } => write!(
                f,
                "{}: no sessions to fit ({verification} verification sessions only)",
                manifest.display()
            ),
            Shortfall::TemperatureMissing { manifest, session } => write!(
                f,
                "{}: {session} has no temperature column but other sessions have one: give every session its sensor temperature (temp_c), or none for a calibration at one temperature",
                manifest.display()
            ),
            Shortfall::LabNeedsTemperatures { manifest } => write!(
                f,
                "{}: the lab procedure's method needs each session's temperature (temp_c): it fits straight lines in temperature; without temperatures use the joint fit (constant S and B)",
                manifest.display()
            ),
            Shortfall::NoRotation { manifest, axis: n } => write!(
                f,
                "{}: no session rotates about {n}: the sensitivity of {n} cannot be determined; record a rotation about {n} at a known rate (the lab procedure: 13.6 deg/s) at two temperatures (e.g. 25 and 40 degC), or a turn by a known angle (true_angle_deg), or keep an earlier calibration's S(T)",
                manifest.display()
            ),
            Shortfall::LabSlopeTemperatures { axis: n, found } => write!(
                f,
                "the lab procedure's method needs, for axis {n}, a static session and a rotation about {n} at two or more temperatures; found {found} such temperature(s): record a rotation about {n} (e.g. 13.6 deg/s) at another temperature, e.g. 40 degC"
            ),
            Shortfall::LabSlopeTemperaturesEqual { axis } => {
                write!(f, "axis {axis}: the slope temperatures are all equal")
            }
            Shortfall::LabBiasTemperatures { found } => write!(
                f,
                "the lab procedure's method needs static sessions at two or more temperatures for the bias line; found {found}: record static sessions at other temperatures (the lab procedure: -16, 10, 25, 40 degC)"
            ),
            Shortfall::OrderNeedsTemperatures { axis, curve, order, have } => match curve {
                Curve::Sensitivity => write!(
                    f,
                    "a sensitivity of order {order} needs rotations about {axis} at {} or more temperatures; the campaign has {have}",
                    order + 1
                ),
                Curve::Bias => write!(
                    f,
                    "a bias of order {order} needs sessions at {} or more temperatures; the campaign has {have}",
                    order + 1
                ),
            },
            Shortfall::Underdetermined { axis, sensitivity_order, bias_order } => {
                write!(f, "axis {axis}: the data cannot determine ")?;
                if let Some(k) = sensitivity_order {
                    write!(f, "S(T) of order {k} and ")?;
                }
                write!(f, "B(T) of order {bias_order} (too few temperatures or rotations)")
            }
        }
    }
}

impl std::fmt::Display for CalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CalError::Input(e) => e.fmt(f),
            CalError::Manifest { at, problem } | CalError::Session { at, problem } => {
                write!(f, "{at}: {problem}")
            }
            CalError::CalFile { what, problem } => write!(f, "{what}: {problem}"),
            CalError::Options(c) => c.fmt(f),
            CalError::Campaign(s) => s.fmt(f),
        }
    }
}

impl std::error::Error for CalError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CalError::Input(e) => Some(e),
            _ => None,
        }
    }
}

impl From<InputError> for CalError {
    fn from(e: InputError) -> Self {
        CalError::Input(e)
    }
}

impl From<OptionConflict> for CalError {
    fn from(c: OptionConflict) -> Self {
        CalError::Options(c)
    }
}

impl From<Shortfall> for CalError {
    fn from(s: Shortfall) -> Self {
        CalError::Campaign(s)
    }
}

/// A manifest problem at `at` (the file, and the session and segment concerned).
pub(crate) fn manifest<T>(
    at: impl Into<String>,
    problem: impl Into<String>,
) -> Result<T, CalError> {
    Err(CalError::Manifest {
        at: at.into(),
        problem: problem.into(),
    })
}

/// A problem with a session's data at `at` (the session and segment).
pub(crate) fn session<T>(at: impl Into<String>, problem: impl Into<String>) -> Result<T, CalError> {
    Err(CalError::Session {
        at: at.into(),
        problem: problem.into(),
    })
}

impl CalError {
    /// The same calibration-file error, located within `outer` (the file around a field).
    pub(crate) fn within(self, outer: &str) -> CalError {
        match self {
            CalError::CalFile { what, problem } => CalError::CalFile {
                what: format!("{outer}: {what}"),
                problem,
            },
            other => CalError::CalFile {
                what: outer.into(),
                problem: other.to_string(),
            },
        }
    }
}

/// A calibration-file problem with `what` (the file or field).
pub(crate) fn cal_file<T>(
    what: impl Into<String>,
    problem: impl Into<String>,
) -> Result<T, CalError> {
    Err(CalError::CalFile {
        what: what.into(),
        problem: problem.into(),
    })
}
