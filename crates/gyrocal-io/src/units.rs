//! Units of the columns a lab's files come in, and their conversion to the product's deg/s
//! and seconds.

/// The unit of rate columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RateUnit {
    /// deg/s (the session CSV contract).
    Dps,
    /// rad/s.
    RadPerS,
    /// mrad/s.
    MradPerS,
    /// Raw sensor counts, with the nominal counts per deg/s (the datasheet's sensitivity,
    /// e.g. 16.4 LSB/(deg/s) at ±2000 deg/s).
    Counts {
        /// Nominal counts per deg/s.
        counts_per_dps: f64,
    },
}

impl RateUnit {
    /// Parses a unit name (`dps`/`deg/s`, `rad/s`, `mrad/s`, `counts` with
    /// `counts_per_dps`).
    pub fn parse(unit: &str, counts_per_dps: Option<f64>) -> Result<RateUnit, String> {
        let u = match unit {
            "dps" | "deg/s" => RateUnit::Dps,
            "rad/s" => RateUnit::RadPerS,
            "mrad/s" => RateUnit::MradPerS,
            "counts" => match counts_per_dps {
                Some(c) if c.is_finite() && c > 0.0 => RateUnit::Counts { counts_per_dps: c },
                Some(c) => {
                    return Err(format!(
                        "counts_per_dps must be a positive number, got {c}"
                    ))
                }
                None => return Err(
                    "the unit counts needs counts_per_dps (the nominal sensitivity, e.g. 16.4 counts per deg/s)"
                        .into(),
                ),
            },
            _ => {
                return Err(format!(
                    "unknown rate_unit '{unit}': use dps, rad/s, mrad/s or counts"
                ))
            }
        };
        if counts_per_dps.is_some() && !matches!(u, RateUnit::Counts { .. }) {
            return Err(format!(
                "counts_per_dps is given but the rate unit is '{unit}', not counts"
            ));
        }
        Ok(u)
    }

    /// The unit a column name's suffix says: `_dps`/`_deg_s`, `_rad_s`, `_mrad_s`.
    pub fn from_suffix(column: &str) -> Option<RateUnit> {
        if column.ends_with("_mrad_s") {
            Some(RateUnit::MradPerS)
        } else if column.ends_with("_rad_s") {
            Some(RateUnit::RadPerS)
        } else if column.ends_with("_dps") || column.ends_with("_deg_s") {
            Some(RateUnit::Dps)
        } else {
            None
        }
    }

    /// deg/s per unit.
    pub fn dps_per_unit(self) -> f64 {
        match self {
            RateUnit::Dps => 1.0,
            RateUnit::RadPerS => 180.0 / std::f64::consts::PI,
            RateUnit::MradPerS => 0.18 / std::f64::consts::PI,
            RateUnit::Counts { counts_per_dps } => 1.0 / counts_per_dps,
        }
    }

    /// The unit's name, as it is written.
    pub fn name(self) -> &'static str {
        match self {
            RateUnit::Dps => "dps",
            RateUnit::RadPerS => "rad/s",
            RateUnit::MradPerS => "mrad/s",
            RateUnit::Counts { .. } => "counts",
        }
    }
}

/// The unit of a time column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeUnit {
    /// Seconds.
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
}

impl TimeUnit {
    /// Parses `s`, `ms`, `us`, `ns`.
    pub fn parse(unit: &str) -> Result<TimeUnit, String> {
        match unit {
            "s" => Ok(TimeUnit::S),
            "ms" => Ok(TimeUnit::Ms),
            "us" => Ok(TimeUnit::Us),
            "ns" => Ok(TimeUnit::Ns),
            _ => Err(format!("unknown time unit '{unit}': use s, ms, us or ns")),
        }
    }

    /// The unit a column name's suffix says: `_s`, `_ms`, `_us`, `_ns`.
    pub fn from_suffix(column: &str) -> Option<TimeUnit> {
        [
            ("_ms", TimeUnit::Ms),
            ("_us", TimeUnit::Us),
            ("_ns", TimeUnit::Ns),
            ("_s", TimeUnit::S),
        ]
        .into_iter()
        .find(|(s, _)| column.ends_with(s))
        .map(|(_, u)| u)
    }

    /// Seconds per unit.
    pub fn seconds(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e-3,
            TimeUnit::Us => 1e-6,
            TimeUnit::Ns => 1e-9,
        }
    }
}

/// The field separator of a delimited text file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delimiter {
    /// `,`
    Comma,
    /// `;` (spreadsheets in locales with a decimal comma)
    Semicolon,
    /// tab
    Tab,
}

impl Delimiter {
    /// Parses `,`/`comma`, `;`/`semicolon`, `tab`/`\t`.
    pub fn parse(s: &str) -> Result<Delimiter, String> {
        match s {
            "," | "comma" => Ok(Delimiter::Comma),
            ";" | "semicolon" => Ok(Delimiter::Semicolon),
            "tab" | "\t" | "\\t" => Ok(Delimiter::Tab),
            _ => Err(format!("unknown delimiter '{s}': use ',', ';' or tab")),
        }
    }

    /// The character.
    pub fn char(self) -> char {
        match self {
            Delimiter::Comma => ',',
            Delimiter::Semicolon => ';',
            Delimiter::Tab => '\t',
        }
    }

    /// The delimiter of a header line: the candidate that splits it into the most fields.
    pub fn detect(header: &str) -> Delimiter {
        [Delimiter::Comma, Delimiter::Semicolon, Delimiter::Tab]
            .into_iter()
            .max_by_key(|d| (header.matches(d.char()).count(), *d == Delimiter::Comma))
            .unwrap_or(Delimiter::Comma)
    }
}
