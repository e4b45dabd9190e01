//! Units of a series, derived from its column name (`*_dps` → deg/s).

use gyrocal_stats::Stat;

/// Units of the deviations of `stat` on a series named `column`.
pub fn dev_unit(column: &str, phase_input: bool, stat: Stat) -> &'static str {
    let is_dps = column.ends_with("_dps") || column.ends_with("_deg_s");
    let is_deg = column.ends_with("_deg");
    let (rate, angle) = if is_dps || (phase_input && is_deg) {
        ("deg/s", "deg")
    } else {
        ("input rate units", "input rate units × s")
    };
    if stat.is_time_domain() {
        angle
    } else {
        rate
    }
}

/// A short token for CSV headers: `dps`, `deg`, or `units`.
pub fn unit_token(unit: &str) -> &'static str {
    match unit {
        "deg/s" => "dps",
        "deg" => "deg",
        _ => "units",
    }
}
