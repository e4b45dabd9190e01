use super::*;

/// The fast path gives `str::parse`'s bits wherever it answers, and answers for the
/// plain decimals of a log.
#[test]
fn fast_decimals_equal_the_standard_parse() {
    let mut cases: Vec<String> = [
        "0",
        "-0",
        "+0",
        "0.0",
        "-0.0",
        ".5",
        "5.",
        "-.5",
        ".",
        "-",
        "+",
        "",
        "1.2.3",
        "1e3",
        "12a",
        " 1",
        "0.35858154296875",
        "-0.274658203125",
        "24.9849",
        "14399.999000",
        "9007199254740992",
        "9007199254740993",
        "123456789.123456789",
        "0.00000000000000000000001",
        "99999999999999999999",
        "1234567890123456789",
        "00000000000000000001.5",
        "٣",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut rng = gyrocal_testkit::Rng::new(1);
    for _ in 0..20_000 {
        let state = rng.next_u64();
        let digits = (state % 20) as usize + 1;
        let point = (state >> 8) as usize % (digits + 2);
        let mut t = String::new();
        if state & (1 << 40) != 0 {
            t.push('-');
        }
        for k in 0..digits {
            if k == point {
                t.push('.');
            }
            t.push((b'0' + ((state >> (k % 60)) % 10) as u8) as char);
        }
        cases.push(t);
    }
    let mut answered = 0;
    for c in &cases {
        if let Some(v) = fast_decimal(c.as_bytes()) {
            let want: f64 = c
                .parse()
                .unwrap_or_else(|_| panic!("{c:?} parsed fast only"));
            assert_eq!(v.to_bits(), want.to_bits(), "{c:?}");
            answered += 1;
        }
    }
    assert!(answered > cases.len() / 2, "{answered} of {}", cases.len());
    for plain in [
        "0.35858154296875",
        "-0.274658203125",
        "24.9849",
        "14399.999000",
        "-0.0",
    ] {
        assert!(fast_decimal(plain.as_bytes()).is_some(), "{plain}");
    }
    for not in [
        ".",
        "-",
        "",
        "1e3",
        "1.2.3",
        " 1",
        "12a",
        "99999999999999999999",
    ] {
        assert!(fast_decimal(not.as_bytes()).is_none(), "{not:?}");
    }
}

/// A session CSV in `dir` with `text`, read in batches of every size given and in one:
/// the same dataset or the same error each time.
fn read_every_way(name: &str, text: &str, opts: &ReadOptions) -> Result<Dataset, InputError> {
    let dir = gyrocal_testkit::TempDir::new("io");
    let path = dir.file(&format!("{name}.csv"), text.as_bytes());
    let whole = read_session(&path, opts);
    for batch_bytes in [16, 64, 100, 257, 1000, 4096] {
        for max_distinct in [1, 3, 1 << 20] {
            let tuning = Tuning {
                batch_bytes,
                max_distinct,
            };
            let got = read_session_in(&path, opts, tuning);
            // as text: NaN (a missing sample) is not equal to itself
            let (a, b) = (format!("{got:?}"), format!("{whole:?}"));
            if a != b {
                let at = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
                let near = |s: &str| s[at.saturating_sub(60)..(at + 60).min(s.len())].to_string();
                panic!(
                    "{name}: batches of {batch_bytes} B, {max_distinct} spacings:\n{}\nvs\n{}",
                    near(&a),
                    near(&b)
                );
            }
        }
    }
    whole
}

/// A log of `rows` rows at 100 Hz with comments, blank and CRLF lines among them, the
/// rows in `slow` at 50 Hz instead (every spacing there a gap of one sample).
fn log(rows: usize, slow: std::ops::Range<usize>) -> String {
    let mut t = 0.0;
    let mut out = String::from("# a comment\n\ntime_s,gx_dps,gy_dps,gz_dps,temp_c\n");
    for i in 0..rows {
        if i % 37 == 5 {
            out.push_str("# mid-file comment\n");
        }
        if i % 53 == 7 {
            out.push('\n');
        }
        let end = if i % 11 == 0 { "\r\n" } else { "\n" };
        // blanks around a row and its fields: trimmed as str::trim does
        let (pre, post) = if i % 41 == 3 { ("  ", " \t") } else { ("", "") };
        out.push_str(&format!(
            "{pre}{t:.2},{:.5}, {},-0.0{},{:.3}{post}{end}",
            (i as f64 * 0.37).sin() * 0.01,
            i % 7,
            i % 3,
            25.0 + i as f64 * 1e-3
        ));
        t += if slow.contains(&i) { 0.02 } else { 0.01 };
    }
    out
}

#[test]
fn batches_and_pieces_read_as_one() {
    let opts = ReadOptions::default();
    let ds = read_every_way("plain", &log(700, 0..0), &opts).unwrap();
    assert_eq!(ds.rate_hz, 100.0);
    assert_eq!(ds.series[0].values.len(), 700);
    assert_eq!(ds.temp_c.as_ref().unwrap().len(), 700);
    // a stretch at half the rate: gaps everywhere in it, also where a whole piece
    // lies inside it (its own spacings all twice the sample interval)
    let slow = log(900, 300..600);
    let e = read_every_way("slow", &slow, &opts).unwrap_err();
    assert!(e.message.starts_with("gap of 0.0"), "{e}");
    let gappy = ReadOptions {
        allow_time_gaps: true,
        ..ReadOptions::default()
    };
    let ds = read_every_way("slow_allowed", &slow, &gappy).unwrap();
    assert_eq!(ds.series[0].values.len(), 900 + 300);
    assert!(
        ds.warnings[0].contains("300 samples missing"),
        "{:?}",
        ds.warnings
    );
    // a partial last line (no final newline) is skipped, a cut number too
    let mut cut = log(300, 0..0);
    cut.push_str("3.00,0.1,2");
    let ds = read_every_way("cut", &cut, &opts).unwrap();
    assert_eq!(ds.series[0].values.len(), 300);
    assert!(
        ds.warnings[0].contains("partial last line"),
        "{:?}",
        ds.warnings
    );
}

#[test]
fn errors_name_the_same_line_however_the_file_is_cut() {
    let opts = ReadOptions::default();
    let text = log(500, 0..0);
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    // a data row near line 400: a repeated time, a wrong field count, a bad number
    let is_data = |l: &str| l.starts_with(|c: char| c.is_ascii_digit());
    let row = (399..).find(|&k| is_data(lines[k])).unwrap();
    let later = (450..).find(|&k| is_data(lines[k])).unwrap();
    let with = |new: String| {
        let mut l = lines.clone();
        l[row] = &new;
        l.concat()
    };
    let prev = lines[..row].iter().rev().find(|l| is_data(l)).unwrap();
    let prev_time = prev.split(',').next().unwrap();
    let repeat = with(format!("{prev_time},0.1,1,2,25\n"));
    let e = read_every_way("repeat", &repeat, &opts).unwrap_err();
    assert_eq!(
        (e.at.line, e.at.column.clone()),
        (Some(row + 1), Some((1, Some("time_s".into()))))
    );
    assert!(e.message.contains("repeats the previous row"), "{e}");
    let short = with("4.00,0.1,1\n".into());
    let e = read_every_way("short", &short, &opts).unwrap_err();
    assert_eq!(e.at.line, Some(row + 1));
    assert!(e.message.contains("has 3 fields"), "{e}");
    let bad = with(format!("{prev_time}5,0.1,x,2,25\n"));
    let e = read_every_way("bad", &bad, &opts).unwrap_err();
    assert_eq!(e.at.line, Some(row + 1));
    assert!(e.message.contains("'x' is not a number"), "{e}");
    // a field error anywhere comes before a time out of order earlier in the file
    let both = {
        let mut l: Vec<String> = with(format!("{prev_time},0.1,1,2,25\n"))
            .split_inclusive('\n')
            .map(str::to_string)
            .collect();
        l[later] = "9999,0.1,y,2,25\n".into();
        l.concat()
    };
    let e = read_every_way("both", &both, &opts).unwrap_err();
    assert_eq!(e.at.line, Some(later + 1), "{e}");
    // a byte that is not UTF-8 is named by its place in the file
    let mut bytes = text.clone().into_bytes();
    bytes[3000] = 0xFF;
    let dir = gyrocal_testkit::TempDir::new("io");
    let path = dir.file("bin.csv", &bytes);
    for batch_bytes in [64, 1000, BATCH_BYTES] {
        let tuning = Tuning {
            batch_bytes,
            max_distinct: 16,
        };
        let e = read_session_in(&path, &opts, tuning).unwrap_err();
        assert!(e.message.contains("(byte 3000)"), "{e}");
    }
}
