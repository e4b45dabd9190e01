//! Readers for the reference data shipped in `refdata/` (copied from allantools' tests:
//! Stable32 result tables and the data sets behind them), and the naive formulas more
//! than one test compares against.
#![allow(dead_code)]

use std::io::Read;
use std::path::PathBuf;

pub fn refdata(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../refdata")
        .join(rel)
}

/// Numbers from a one-column text file (`#` comments), gzip-aware.
pub fn read_column(rel: &str) -> Vec<f64> {
    let path = refdata(rel);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let text = if rel.ends_with(".gz") {
        let mut s = String::new();
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_string(&mut s)
            .unwrap();
        s
    } else {
        String::from_utf8(bytes).unwrap()
    };
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.split_whitespace().next().unwrap().parse::<f64>().unwrap())
        .collect()
}

/// One row of a Stable32 result table.
#[derive(Debug, Clone)]
pub struct S32Row {
    pub af: usize,
    pub tau: f64,
    pub n: usize,
    /// Stable32 printed `#` in floating point (5 significant digits), e.g. Theo1 tables.
    pub n_printed_as_float: bool,
    pub alpha: Option<i32>,
    pub min: f64,
    pub sigma: f64,
    pub max: f64,
}

/// Rows of a Stable32 table; rows commented out with `#` are skipped (allantools does).
pub fn read_table(rel: &str) -> Vec<S32Row> {
    let path = refdata(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let words: Vec<&str> = l.split_whitespace().collect();
            let n_printed_as_float = words[2].contains(['e', 'E', '.']);
            let c: Vec<f64> = words.iter().map(|v| v.parse().unwrap()).collect();
            if c.len() == 4 {
                S32Row {
                    af: c[0] as usize,
                    tau: c[1],
                    n: c[2].round() as usize,
                    n_printed_as_float,
                    alpha: None,
                    min: 0.0,
                    sigma: c[3],
                    max: 0.0,
                }
            } else {
                S32Row {
                    af: c[0] as usize,
                    tau: c[1],
                    n: c[2].round() as usize,
                    n_printed_as_float,
                    alpha: Some(c[3] as i32),
                    min: c[4],
                    sigma: c[5],
                    max: c[6],
                }
            }
        })
        .collect()
}

pub fn rel_err(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// Theo1 straight from SP 1065 eq. 30 (m even).
pub fn theo1_naive(x: &[f64], tau0: f64, m: usize) -> f64 {
    let n = x.len();
    let h = m / 2;
    let mut s = 0.0;
    for i in 0..n - m {
        for d in 0..h {
            let v = x[i] - x[i + h - d] + x[i + m] - x[i + h + d];
            s += v * v / (h - d) as f64;
        }
    }
    let tau = m as f64 * tau0;
    (s / (0.75 * (n - m) as f64 * tau * tau)).sqrt()
}
