//! Writing a session CSV: the `#` metadata lines, the header, and the rows, for every tool
//! that writes one (the simulator, capture, the moving average). `gyrocal apply` rewrites
//! its input's own lines instead ([`super::rewrite_session`]), keeping their delimiter and
//! decimal mark.

use std::fmt::Write as _;
use std::io::Write as _;

/// Decimals of `time_s` that represent every sample time at `rate_hz` to 1e-3 of a
/// sample: `ceil(log10(1000·rate_hz))`, 1 to 12.
pub fn time_decimals(rate_hz: f64) -> usize {
    ((rate_hz * 1000.0).log10().ceil().max(1.0) as usize).min(12)
}

/// The layout of the rows a tool writes: which columns, and how each is printed (rates
/// always in their shortest exact form, deg/s).
#[derive(Clone, Debug, PartialEq)]
pub struct SessionFormat {
    /// A `seq` column first (the sample counter).
    pub seq: bool,
    /// Decimals of `time_s`, s.
    pub time_decimals: usize,
    /// The rate columns' names, deg/s.
    pub rate_columns: Vec<String>,
    /// A `temp_c` column last, °C.
    pub temp: bool,
    /// Decimals of `temp_c`; `None` prints the shortest exact form.
    pub temp_decimals: Option<usize>,
}

impl SessionFormat {
    /// The session CSV contract, `seq,time_s,gx_dps,gy_dps,gz_dps,temp_c`, with the
    /// temperature to 0.1 m°C (finer than the IIM-42652's 1/132.48 °C step).
    pub fn contract(time_decimals: usize) -> Self {
        SessionFormat {
            seq: true,
            time_decimals,
            rate_columns: ["gx_dps", "gy_dps", "gz_dps"].map(String::from).to_vec(),
            temp: true,
            temp_decimals: Some(4),
        }
    }

    /// The `# ` metadata lines and the header line, each ending in a newline.
    pub fn header<S: AsRef<str>>(&self, metadata: &[S]) -> String {
        let mut s = String::new();
        for m in metadata {
            let _ = writeln!(s, "# {}", m.as_ref());
        }
        let mut names: Vec<&str> = Vec::with_capacity(self.rate_columns.len() + 3);
        if self.seq {
            names.push("seq");
        }
        names.push("time_s");
        names.extend(self.rate_columns.iter().map(String::as_str));
        if self.temp {
            names.push("temp_c");
        }
        s.push_str(&names.join(","));
        s.push('\n');
        s
    }

    /// Appends one row to `out`: `seq` (written where the format has the column), `time_s`,
    /// the rates (one per rate column, deg/s; NaN for a lost value) and `temp_c` (where the
    /// format has it).
    pub fn push_row(
        &self,
        out: &mut String,
        seq: u64,
        time_s: f64,
        rates_dps: &[f64],
        temp_c: Option<f64>,
    ) {
        debug_assert_eq!(rates_dps.len(), self.rate_columns.len());
        if self.seq {
            let _ = write!(out, "{seq},");
        }
        let _ = write!(out, "{time_s:.*}", self.time_decimals);
        for r in rates_dps {
            let _ = write!(out, ",{r}");
        }
        if let (true, Some(t)) = (self.temp, temp_c) {
            let _ = match self.temp_decimals {
                Some(d) => write!(out, ",{t:.d$}"),
                None => write!(out, ",{t}"),
            };
        }
        out.push('\n');
    }
}

/// A session CSV written through a buffer: [`SessionFormat::header`] at creation, then
/// [`SessionWriter::row`] per sample.
pub struct SessionWriter<W: std::io::Write> {
    out: std::io::BufWriter<W>,
    format: SessionFormat,
    line: String,
}

impl<W: std::io::Write> SessionWriter<W> {
    /// Writes the metadata lines and the header to `out`.
    pub fn new<S: AsRef<str>>(
        out: W,
        format: SessionFormat,
        metadata: &[S],
    ) -> std::io::Result<Self> {
        let mut out = std::io::BufWriter::new(out);
        out.write_all(format.header(metadata).as_bytes())?;
        Ok(SessionWriter {
            out,
            format,
            line: String::new(),
        })
    }

    /// Writes one row ([`SessionFormat::push_row`]).
    pub fn row(
        &mut self,
        seq: u64,
        time_s: f64,
        rates_dps: &[f64],
        temp_c: Option<f64>,
    ) -> std::io::Result<()> {
        self.line.clear();
        self.format
            .push_row(&mut self.line, seq, time_s, rates_dps, temp_c);
        self.out.write_all(self.line.as_bytes())
    }

    /// Flushes the buffer and gives the writer back.
    pub fn finish(self) -> std::io::Result<W> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// Creates the file `path` and the folders above it that do not exist yet. The error says
/// which failed: "cannot create the folder …: reason" or "cannot create: reason".
pub fn create_file(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    let said =
        |e: std::io::Error, what: String| std::io::Error::new(e.kind(), format!("{what}: {e}"));
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| said(e, format!("cannot create the folder {}", dir.display())))?;
    }
    std::fs::File::create(path).map_err(|e| said(e, "cannot create".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contract_row_and_header() {
        let f = SessionFormat::contract(time_decimals(100.0));
        assert_eq!(f.time_decimals, 5);
        assert_eq!(
            f.header(&["gyrocal x"]),
            "# gyrocal x\nseq,time_s,gx_dps,gy_dps,gz_dps,temp_c\n"
        );
        let mut s = String::new();
        f.push_row(
            &mut s,
            7,
            0.07,
            &[0.1, -2.5, f64::NAN],
            Some(25.123_046_875),
        );
        assert_eq!(s, "7,0.07000,0.1,-2.5,NaN,25.1230\n");
        let g = SessionFormat {
            seq: false,
            time_decimals: 2,
            rate_columns: vec!["a_dps".into()],
            temp: true,
            temp_decimals: None,
        };
        assert_eq!(g.header::<&str>(&[]), "time_s,a_dps,temp_c\n");
        s.clear();
        g.push_row(&mut s, 0, 1.0, &[3.0], Some(25.123_046_875));
        assert_eq!(s, "1.00,3,25.123046875\n");
    }

    #[test]
    fn time_has_the_decimals_the_rate_needs() {
        assert_eq!(time_decimals(1.0), 3);
        assert_eq!(time_decimals(10.0), 4);
        assert_eq!(time_decimals(1000.0), 6);
        assert_eq!(time_decimals(1e-9), 1);
        assert_eq!(time_decimals(1e12), 12);
    }
}
