//! The statistics gyrocal computes and their conventions.

use core::fmt;
use core::str::FromStr;

/// One member of the Allan family (NIST SP 1065 section 5).
///
/// All are computed from phase (angle) data `x`, sampled every `τ0 = 1/rate` seconds, at
/// averaging time `τ = m·τ0`. Rate data `y` (deg/s for a gyro) becomes phase (deg) as
/// `x = [0, cumsum(y - mean(y))·τ0]`, exactly as Stable32 and allantools do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stat {
    /// Allan deviation, non-overlapping (SP 1065 eq. 7).
    Adev,
    /// Overlapping Allan deviation (SP 1065 eq. 11). The default.
    Oadev,
    /// Modified Allan deviation (SP 1065 eq. 14).
    Mdev,
    /// Time deviation `τ·MDEV/√3` (SP 1065 eq. 15).
    Tdev,
    /// Hadamard deviation, non-overlapping (SP 1065 eq. 17).
    Hdev,
    /// Overlapping Hadamard deviation (SP 1065 eq. 18).
    Ohdev,
    /// Total deviation, doubly reflected phase (SP 1065 eq. 25).
    Totdev,
    /// Modified total deviation (SP 1065 eq. 27).
    Mtotdev,
    /// Time total deviation `τ·MTOTDEV/√3` (SP 1065 eq. 28).
    Ttotdev,
    /// Hadamard total deviation (SP 1065 eq. 29), no bias correction; OHDEV at m = 1.
    Htotdev,
    /// Theo1 deviation (SP 1065 eq. 30), reported at τ = 0.75·m·τ0, no bias correction.
    Theo1,
    /// Maximum time interval error (SP 1065 eq. 31).
    Mtie,
    /// RMS time interval error (SP 1065 eq. 32).
    Tierms,
}

impl Stat {
    /// Every statistic, in the order of the `--stat` help.
    pub const ALL: [Stat; 13] = [
        Stat::Adev,
        Stat::Oadev,
        Stat::Mdev,
        Stat::Tdev,
        Stat::Hdev,
        Stat::Ohdev,
        Stat::Totdev,
        Stat::Mtotdev,
        Stat::Ttotdev,
        Stat::Htotdev,
        Stat::Theo1,
        Stat::Mtie,
        Stat::Tierms,
    ];

    /// The lower-case name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Stat::Adev => "adev",
            Stat::Oadev => "oadev",
            Stat::Mdev => "mdev",
            Stat::Tdev => "tdev",
            Stat::Hdev => "hdev",
            Stat::Ohdev => "ohdev",
            Stat::Totdev => "totdev",
            Stat::Mtotdev => "mtotdev",
            Stat::Ttotdev => "ttotdev",
            Stat::Htotdev => "htotdev",
            Stat::Theo1 => "theo1",
            Stat::Mtie => "mtie",
            Stat::Tierms => "tierms",
        }
    }

    /// Whether the result is a time (phase) quantity, in the input's angle units (deg for a
    /// gyro), rather than a rate quantity in the input's rate units (deg/s).
    pub fn is_time_domain(self) -> bool {
        matches!(self, Stat::Tdev | Stat::Ttotdev | Stat::Mtie | Stat::Tierms)
    }

    /// Order of the phase difference behind the statistic: 2 for the Allan variances, 3 for
    /// the Hadamard ones. `None` for MTIE and TIE rms, which have no interval.
    pub fn difference_order(self) -> Option<u32> {
        match self {
            Stat::Hdev | Stat::Ohdev | Stat::Htotdev => Some(3),
            Stat::Mtie | Stat::Tierms => None,
            _ => Some(2),
        }
    }
}

impl fmt::Display for Stat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error for an unknown statistic name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownStat(pub String);

impl fmt::Display for UnknownStat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = Stat::ALL.iter().map(|s| s.name()).collect();
        write!(
            f,
            "unknown statistic '{}' (expected one of: {})",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownStat {}

impl FromStr for Stat {
    type Err = UnknownStat;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.to_ascii_lowercase();
        Stat::ALL
            .iter()
            .copied()
            .find(|st| st.name() == lower)
            .ok_or_else(|| UnknownStat(s.to_string()))
    }
}
