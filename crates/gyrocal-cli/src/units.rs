//! Units of a series, derived from its column name (`*_dps` → deg/s).

use gyrocal_stats::Stat;

/// Units of the deviations of `stat` on a series named `column`; `in_dps`: the reader
/// converted it to deg/s from a known unit.
pub fn dev_unit(column: &str, in_dps: bool, phase_input: bool, stat: Stat) -> &'static str {
    let is_dps = in_dps || column.ends_with("_dps") || column.ends_with("_deg_s");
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

/// `--rate`: a positive, finite number of Hz (checked by the argument parser, so a bad value
/// is a usage error, exit 2).
pub fn parse_rate_hz(s: &str) -> Result<f64, String> {
    let r: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number of Hz"))?;
    if r.is_finite() && r > 0.0 {
        Ok(r)
    } else {
        Err(format!("must be a positive number of Hz, got {s}"))
    }
}

/// A finite temperature difference of 0 °C or more (a usage error otherwise, exit 2).
pub fn parse_margin_c(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("must be 0 or more degC, got '{s}'")),
    }
}

/// `--ci`: a confidence level strictly between 0 and 1 (e.g. 0.683, 0.95).
pub fn parse_ci_level(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v < 1.0 => Ok(v),
        _ => Err(format!(
            "must be a confidence level between 0 and 1 (e.g. 0.683, 0.95), got '{s}'"
        )),
    }
}

/// A positive, finite number of seconds (a usage error otherwise, exit 2).
pub fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("must be a positive number of seconds, got '{s}'")),
    }
}

/// A positive number of seconds (`--bias-window-s`, `--duration-s`).
pub fn parse_positive_s(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(_) => Err(format!("must be a positive number of seconds, got {s}")),
        Err(_) => Err(format!("'{s}' is not a number of seconds")),
    }
}

/// `--fs-dps`: one of the IIM-42652's gyro full scales (GYRO_FS_SEL), ±deg/s.
pub fn parse_full_scale_dps(s: &str) -> Result<iim42652::GyroFs, String> {
    let scales = iim42652::GYRO_FULL_SCALES_DPS;
    match s
        .trim()
        .parse::<f64>()
        .ok()
        .and_then(iim42652::GyroFs::from_dps)
    {
        Some(fs) => Ok(fs),
        None => Err(format!(
            "must be one of the IIM-42652's full scales {}, got {s}",
            list(&scales)
        )),
    }
}

/// `--rate-hz` of `capture` and `emulate`: what the board streams ([`gyrocal_board::STREAM_RATES_HZ`]).
pub fn parse_stream_rate_hz(s: &str) -> Result<u16, String> {
    let range = gyrocal_board::STREAM_RATES_HZ;
    match s.trim().parse::<u16>() {
        Ok(v) if range.contains(&v) => Ok(v),
        _ => Err(format!(
            "must be a whole number of Hz in {range:?} (what the board streams), got {s}"
        )),
    }
}

/// `--window` of `capture`: what the board averages ([`gyrocal_board::WINDOWS_SAMPLES`]).
pub fn parse_board_window(s: &str) -> Result<u16, String> {
    let range = gyrocal_board::WINDOWS_SAMPLES;
    match s.trim().parse::<u16>() {
        Ok(v) if range.contains(&v) => Ok(v),
        _ => Err(format!(
            "must be a whole number of samples in {range:?} (what the board averages), got {s}"
        )),
    }
}

/// `--window-samples` of `average`: 1 ..= [`crate::average::MAX_WINDOW`].
pub fn parse_window_samples(s: &str) -> Result<usize, String> {
    let max = crate::average::MAX_WINDOW;
    match s.trim().parse::<usize>() {
        Ok(v) if (1..=max).contains(&v) => Ok(v),
        _ => Err(format!(
            "must be a whole number of samples in 1..={max}, got {s}"
        )),
    }
}

/// A die temperature within the IIM-42652's operating range
/// ([`iim42652::OPERATING_RANGE_C`]), °C.
pub fn parse_operating_temp_c(s: &str) -> Result<f64, String> {
    let [lo, hi] = iim42652::OPERATING_RANGE_C;
    match s.trim().parse::<f64>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(format!(
            "must be a temperature within the IIM-42652's operating range {lo}..{hi} degC, got {s}"
        )),
    }
}

/// A whole number of samples, at least 2 (a session or a campaign's sessions).
pub fn parse_session_samples(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(v) if v >= 2 => Ok(v),
        _ => Err(format!(
            "must be a whole number of samples, at least 2, got {s}"
        )),
    }
}

/// A fraction in 0..=1 (`--corrupt-rate`).
pub fn parse_fraction(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("must be a fraction in 0..1, got {s}")),
    }
}

/// `a, b, …` of numbers as they print.
fn list(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A non-negative number (datasheet noise terms).
pub fn parse_non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("must be a number at or above 0, got {s}")),
    }
}

/// `--target TERM=PCT`: a term letter (Q, N, B, K, R) and a relative standard error in
/// percent (`B=20%`, `B=20`).
pub fn parse_target(s: &str) -> Result<(gyrocal_noise::Term, f64), String> {
    use gyrocal_noise::Term;
    let (t, v) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not TERM=PCT (e.g. B=20%)"))?;
    let term = match t.trim().to_ascii_uppercase().as_str() {
        "Q" => Term::Quantization,
        "N" => Term::AngleRandomWalk,
        "B" => Term::BiasInstability,
        "K" => Term::RateRandomWalk,
        "R" => Term::RateRamp,
        other => return Err(format!("unknown term '{other}': one of Q, N, B, K, R")),
    };
    let pct: f64 = v
        .trim()
        .trim_end_matches('%')
        .trim()
        .parse()
        .map_err(|_| format!("'{v}' is not a percentage"))?;
    if !(pct > 0.0 && pct < 100.0) {
        return Err(format!(
            "the target must be above 0 % and below 100 %, got {v}"
        ));
    }
    Ok((term, pct / 100.0))
}

/// `--gauss-markov SIGMA_DPS,TAU_S`.
pub fn parse_gauss_markov(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("'{s}' is not SIGMA_DPS,TAU_S"))?;
    let sigma = parse_non_negative(a)?;
    let tau = parse_positive_s(b)?;
    Ok((sigma, tau))
}
