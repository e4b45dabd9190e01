//! How to read a lab's own files: column names, units, delimiter and decimal comma, shared
//! by the commands that read logs (`allan`, `noise`, `average`, `apply`). The conversion
//! itself is gyrocal-io's.

use anyhow::Result;
use clap::Args;
use gyrocal_io::{Delimiter, RateUnit, ReadOptions, Remedy, TimeUnit};

/// The flags that are an input error's remedy ([`gyrocal_io::InputError::remedy`]).
pub fn remedy_flag(r: Remedy) -> Option<&'static str> {
    match r {
        Remedy::SampleRate => Some("--rate HZ"),
        Remedy::AllowGaps => Some("--allow-gaps"),
        Remedy::Column => Some("--column"),
        Remedy::Delimiter => Some("--delimiter"),
        Remedy::ColumnNames => Some("--gyro-columns and --time-column"),
        _ => None,
    }
}

/// The campaign manifest's keys that are a session's input error's remedy (`gyrocal fit`).
pub fn remedy_key(r: Remedy) -> Option<&'static str> {
    match r {
        Remedy::SampleRate => Some("rate_hz in the campaign manifest"),
        Remedy::ColumnNames => Some("columns and time_column in the campaign manifest"),
        _ => None,
    }
}

/// The remedy of the input error behind `e`, in this CLI's words: a flag, or a manifest key
/// for a campaign's session.
pub fn remedy_of(e: &anyhow::Error) -> Option<&'static str> {
    e.chain().find_map(|c| {
        if let Some(i) = c.downcast_ref::<gyrocal_io::InputError>() {
            return Some(i.remedy.and_then(remedy_flag));
        }
        match c.downcast_ref::<gyrocal_cal::CalError>() {
            Some(gyrocal_cal::CalError::Input(i)) => Some(i.remedy.and_then(remedy_key)),
            _ => None,
        }
    })?
}

/// Reading options of a log.
#[derive(Args, Debug, Clone, Default)]
pub struct InputArgs {
    /// Rate columns, comma-separated (x,y,z; default gx_dps,gy_dps,gz_dps, or gx_rad_s…
    /// and gx_mrad_s… by their names).
    #[arg(long, value_name = "A,B,C", value_delimiter = ',', alias = "columns")]
    pub gyro_columns: Vec<String>,
    /// Unit of the rate columns: dps, rad/s, mrad/s or counts (with --counts-per-dps);
    /// default from the names' suffix (_dps, _rad_s, _mrad_s). Results are in deg/s.
    #[arg(long, value_name = "UNIT", value_parser = ["dps", "deg/s", "rad/s", "mrad/s", "counts"])]
    pub rate_unit: Option<String>,
    /// Nominal counts per deg/s, with --rate-unit counts.
    #[arg(long, value_name = "COUNTS")]
    pub counts_per_dps: Option<f64>,
    /// Time column (default time_s, or time_ms, time_us, time_ns).
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Unit of the time column: s, ms, us or ns (default from its suffix).
    #[arg(long, value_name = "UNIT", value_parser = TimeUnit::parse)]
    pub time_unit: Option<TimeUnit>,
    /// Temperature column, degC (default temp_c).
    #[arg(long, value_name = "NAME")]
    pub temp_column: Option<String>,
    /// Field separator: ',', ';' or tab (default: detected from the header).
    #[arg(long, value_name = "SEP", value_parser = Delimiter::parse)]
    pub delimiter: Option<Delimiter>,
    /// Numbers with a decimal comma (0,25) in a ';'- or tab-separated file (default:
    /// detected).
    #[arg(long)]
    pub decimal_comma: bool,
}

impl InputArgs {
    /// The rate unit asked for, if any.
    pub fn rate_unit(&self) -> Result<Option<RateUnit>> {
        match (&self.rate_unit, self.counts_per_dps) {
            (None, None) => Ok(None),
            (None, Some(_)) => anyhow::bail!("--counts-per-dps goes with --rate-unit counts"),
            (Some(u), c) => Ok(Some(
                RateUnit::parse(u, c).map_err(|e| anyhow::anyhow!("--rate-unit: {e}"))?,
            )),
        }
    }

    /// `base` with these options; `columns` (a command's own `--column`) come first.
    pub fn options(&self, mut base: ReadOptions) -> Result<ReadOptions> {
        base.columns.extend(self.gyro_columns.iter().cloned());
        base.rate_unit = self.rate_unit()?;
        base.time_column = self.time_column.clone();
        base.time_unit = self.time_unit;
        base.temp_column = self.temp_column.clone();
        base.delimiter = self.delimiter;
        base.decimal_comma = self.decimal_comma.then_some(true);
        Ok(base)
    }
}
