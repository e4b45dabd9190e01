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
    /// Parabolic deviation (Vernotte et al. 2015, 2020; allantools 2024.6), OADEV at m = 1.
    Pdev,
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
    pub const ALL: [Stat; 14] = [
        Stat::Adev,
        Stat::Oadev,
        Stat::Mdev,
        Stat::Tdev,
        Stat::Pdev,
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

    /// The statistic's specification: names, units, τ convention, data needs.
    pub fn spec(self) -> &'static StatSpec {
        &SPECS[self as usize]
    }

    /// The lower-case name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// Whether the result is a time (phase) quantity, in the input's angle units (deg for a
    /// gyro), rather than a rate quantity in the input's rate units (deg/s).
    pub fn is_time_domain(self) -> bool {
        self.spec().time_domain
    }

    /// Order of the phase difference behind the statistic: 2 for the Allan variances, 3 for
    /// the Hadamard ones. `None` for MTIE and TIE rms, which have no interval.
    pub fn difference_order(self) -> Option<u32> {
        self.spec().difference_order
    }
}

/// What defines a statistic outside its estimator: one entry per statistic in [`SPECS`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StatSpec {
    /// Name on the command line and in JSON.
    pub name: &'static str,
    /// Title for figures and tables.
    pub title: &'static str,
    /// A time (angle) quantity rather than a rate one.
    pub time_domain: bool,
    /// Order of the phase difference (2 Allan, 3 Hadamard); `None`: no interval.
    pub difference_order: Option<u32>,
    /// τ = `tau_factor`·m·τ0 (Theo1: 0.75).
    pub tau_factor: f64,
    /// Only even averaging factors (Theo1).
    pub even_m_only: bool,
    /// Fewest phase points for factor m: `a·m + b`, as (a, b).
    pub min_phase_points: (usize, usize),
    /// Largest factor: m ≤ series length / this (the total family's 3m-point subsequences,
    /// allantools' `maximum_m`); `None`: no limit beyond the points.
    pub max_m_divisor: Option<usize>,
    /// τ values are drawn from the rate series, one shorter than the phase (HTOTDEV, as
    /// allantools).
    pub tau_from_rate: bool,
    /// One line for `--help`.
    pub help: &'static str,
}

impl StatSpec {
    /// Fewest phase points for factor `m`.
    pub fn min_points(&self, m: usize) -> usize {
        self.min_phase_points.0 * m + self.min_phase_points.1
    }
}

const fn spec(
    name: &'static str,
    title: &'static str,
    time_domain: bool,
    difference_order: Option<u32>,
    min_phase_points: (usize, usize),
    help: &'static str,
) -> StatSpec {
    StatSpec {
        name,
        title,
        time_domain,
        difference_order,
        tau_factor: 1.0,
        even_m_only: false,
        min_phase_points,
        max_m_divisor: None,
        tau_from_rate: false,
        help,
    }
}

/// The specification of every statistic, in the order of [`Stat`] (and [`Stat::ALL`]).
pub const SPECS: [StatSpec; 14] = [
    spec(
        "adev",
        "Allan deviation",
        false,
        Some(2),
        (2, 2),
        "Allan deviation, non-overlapping (SP 1065 eq. 7)",
    ),
    spec(
        "oadev",
        "Overlapping Allan deviation",
        false,
        Some(2),
        (2, 2),
        "overlapping Allan deviation (SP 1065 eq. 11), the default",
    ),
    spec(
        "mdev",
        "Modified Allan deviation",
        false,
        Some(2),
        (3, 2),
        "modified Allan deviation (SP 1065 eq. 14)",
    ),
    spec(
        "tdev",
        "Time deviation",
        true,
        Some(2),
        (3, 2),
        "time deviation, tau*MDEV/sqrt(3) (SP 1065 eq. 15)",
    ),
    spec(
        "pdev",
        "Parabolic deviation",
        false,
        Some(2),
        (2, 1),
        "parabolic deviation (Vernotte et al. 2015), OADEV at m = 1; no interval",
    ),
    spec(
        "hdev",
        "Hadamard deviation",
        false,
        Some(3),
        (3, 2),
        "Hadamard deviation, non-overlapping (SP 1065 eq. 17)",
    ),
    spec(
        "ohdev",
        "Overlapping Hadamard deviation",
        false,
        Some(3),
        (3, 2),
        "overlapping Hadamard deviation (SP 1065 eq. 18)",
    ),
    spec(
        "totdev",
        "Total deviation",
        false,
        Some(2),
        (1, 2),
        "total deviation, doubly reflected phase (SP 1065 eq. 25)",
    ),
    StatSpec {
        max_m_divisor: Some(3),
        ..spec(
            "mtotdev",
            "Modified total deviation",
            false,
            Some(2),
            (3, 2),
            "modified total deviation (SP 1065 eq. 27)",
        )
    },
    StatSpec {
        max_m_divisor: Some(3),
        ..spec(
            "ttotdev",
            "Time total deviation",
            true,
            Some(2),
            (3, 2),
            "time total deviation, tau*MTOTDEV/sqrt(3) (SP 1065 eq. 28)",
        )
    },
    StatSpec {
        max_m_divisor: Some(3),
        tau_from_rate: true,
        ..spec(
            "htotdev",
            "Hadamard total deviation",
            false,
            Some(3),
            (3, 2),
            "Hadamard total deviation (SP 1065 eq. 29), no bias correction",
        )
    },
    StatSpec {
        tau_factor: 0.75,
        even_m_only: true,
        ..spec(
            "theo1",
            "Theo1 deviation",
            false,
            Some(2),
            (1, 2),
            "Theo1 (SP 1065 eq. 30) at tau = 0.75*m*tau0, even m, no bias correction",
        )
    },
    spec(
        "mtie",
        "MTIE",
        true,
        None,
        (1, 2),
        "maximum time interval error (SP 1065 eq. 31)",
    ),
    spec(
        "tierms",
        "TIE rms",
        true,
        None,
        (1, 2),
        "RMS time interval error (SP 1065 eq. 32)",
    ),
];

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_statistic_has_its_own_specification() {
        for (k, st) in Stat::ALL.iter().enumerate() {
            assert_eq!(*st as usize, k, "Stat::ALL is in the enum's order");
            assert_eq!(st.name().parse::<Stat>(), Ok(*st));
            assert!(!st.spec().title.is_empty() && !st.spec().help.is_empty());
        }
        let names: std::collections::HashSet<&str> = SPECS.iter().map(|s| s.name).collect();
        assert_eq!(names.len(), SPECS.len());
        assert_eq!(Stat::Theo1.spec().tau_factor, 0.75);
        assert_eq!(Stat::Oadev.spec().min_points(4), 10);
    }
}
