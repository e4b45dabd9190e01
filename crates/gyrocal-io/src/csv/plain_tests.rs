use super::*;

/// What a parsed piece gives, bit for bit: values, temperatures, first row, rows, lines
/// and error.
type Outcome = (
    Vec<Vec<u64>>,
    Vec<u64>,
    Option<(u64, usize)>,
    usize,
    usize,
    Option<String>,
);

fn outcome(p: Piece) -> Outcome {
    let bits = |c: &[f64]| c.iter().map(|v| v.to_bits()).collect();
    (
        p.values.iter().map(|c| bits(c)).collect(),
        bits(&p.temp),
        p.first.map(|(t, l)| (t.to_bits(), l)),
        p.rows,
        p.lines,
        p.field_error.map(|e| e.to_string()),
    )
}

/// Every line the plain path reads gives what the general path gives, and every line
/// it declines the general path reads (or refuses) as before.
#[test]
fn plain_lines_read_as_the_general_path() {
    let path = Path::new("plain.csv");
    let opts = ReadOptions {
        columns: vec!["gz_dps".into(), "gx_dps".into()],
        ..ReadOptions::default()
    };
    let lay = Layout::from_header_line(path, &opts, "seq,time_ms,gx_dps,gy_dps,gz_dps,temp_c", 1)
        .unwrap();
    let lines = [
        "0,0.000000,0.35858154296875,-0.274658203125,0.1068115234375,24.9849",
        "1,1.000000,+0.5,-0.0,-.25,25",
        "2,2,1e-3,0,2.5E2,25.1",
        "3,3.0, 0.1,0,0.2,25.2",
        "4,4.0,0.1 ,0,0.2,25.2\r",
        "5,5.0,0.1,0,0.2,25.3\r",
        "  6,6.0,0.1,0,0.2,25.3",
        "7,7.0,0.1,0,0.2,25.3\t",
        "8,8.0,0.1,0,0.2",
        "9,9.0,0.1,0,0.2,25.4,",
        "10,10.0,,0,0.2,25.4",
        "11,11.0,nan,0,0.2,25.4",
        "12,12.0,0.1,x,0.2,25.4",
        "13,13.0,0.1,0,0.2,NaN",
        "# a comment, with commas,,,",
        "",
        "14,14.0,0.100000000000000000001,0,0.2,25.5",
        "15,15.0,0.1,0,0.2,25.5 # note",
        "16,16.0,99999999999999999999,0,0.2,25.5",
        "17,17.0,0.1,0,0.2,25.5",
    ];
    for line in lines {
        let text = format!("{line}\n");
        let read = |plain: bool| {
            let p = parse_piece_with(
                path,
                &lay,
                text.as_bytes(),
                (7, 100),
                false,
                plain,
                Piece::default(),
            );
            outcome(p)
        };
        assert_eq!(read(true), read(false), "{line:?}");
    }
    // the plain path does read the plain lines (its values are those of str::parse)
    let plain = PlainLayout::new(&lay).unwrap();
    let p = plain_row(
        &plain,
        lines[0].as_bytes(),
        0,
        lines[0].len(),
        &mut Vec::new(),
    );
    assert_eq!(p, Some((Some(0.0), Some(24.9849))));
    let mut v = Vec::new();
    let p = plain_row(&plain, b"5,5.0,0.1,0,0.2,25.3\r", 0, 21, &mut v);
    assert_eq!((p, v), (Some((Some(5e-3), Some(25.3))), vec![0.2, 0.1]));
}

/// A random field: mostly plain decimals of 0 to 22 digits, sometimes with a sign, an
/// exponent, blanks, letters, a byte that is not ASCII or nothing at all.
fn random_field(next: &mut impl FnMut() -> u64) -> Vec<u8> {
    let mut f = Vec::new();
    match next() % 8 {
        0 => f.push(b'-'),
        1 => f.push(b'+'),
        _ => {}
    }
    let (int, frac) = ((next() % 12) as usize, (next() % 23) as usize);
    f.extend((0..int).map(|_| b'0' + (next() % 10) as u8));
    if !next().is_multiple_of(4) {
        f.push(b'.');
        f.extend((0..frac).map(|_| b'0' + (next() % 10) as u8));
    }
    match next() % 40 {
        0 => f.extend_from_slice(b"e-3"),
        1 => f.insert(0, b' '),
        2 => f.push(b' '),
        3 => f.push(b'x'),
        4 => f.extend_from_slice("\u{b0}".as_bytes()),
        5 => f.clear(),
        6 => f.push(b'.'),
        _ => {}
    }
    f
}

/// Random lines, read as one piece: the plain path and the general path give the same
/// values, rows and error, and a plain decimal followed by any byte reads as the field
/// alone does.
#[test]
fn random_lines_read_as_the_general_path() {
    let mut rng = gyrocal_testkit::Rng::new(2);
    let mut next = move || rng.next_u64() >> 33;
    let path = Path::new("random.csv");
    let opts = ReadOptions {
        allow_gaps: true,
        ..ReadOptions::default()
    };
    let lay =
        Layout::from_header_line(path, &opts, "time_s,gx_dps,gy_dps,gz_dps,temp_c,x", 1).unwrap();
    for _ in 0..300 {
        let mut text = Vec::new();
        for row in 0..40 {
            let fields = if next().is_multiple_of(50) { 5 } else { 6 };
            for k in 0..fields {
                if k > 0 {
                    text.push(b',');
                }
                if k == 0 {
                    text.extend_from_slice(format!("{row}.5").as_bytes());
                } else {
                    text.extend(random_field(&mut next));
                }
            }
            text.extend_from_slice(if next().is_multiple_of(5) {
                b"\r\n"
            } else {
                b"\n"
            });
        }
        let read = |plain: bool| {
            let p = parse_piece_with(path, &lay, &text, (2, 0), false, plain, Piece::default());
            outcome(p)
        };
        assert_eq!(
            read(true),
            read(false),
            "{}",
            String::from_utf8_lossy(&text)
        );
    }
    let mut plain = 0;
    for _ in 0..20_000 {
        let field = random_field(&mut next);
        let mut text = field.clone();
        text.push(b',');
        text.extend((0..next() % 12).map(|_| (next() % 256) as u8));
        let prefix = decimal_prefix(&text, 0).filter(|&(_, end)| end == field.len());
        // the bytes after the field change nothing, and the value is str::parse's
        let want = fast_decimal(&field);
        plain += usize::from(want.is_some());
        assert_eq!(
            prefix.map(|p| p.0.to_bits()),
            want.map(f64::to_bits),
            "{:?}",
            String::from_utf8_lossy(&field)
        );
        if let Some(v) = want {
            let parsed: f64 = std::str::from_utf8(&field).unwrap().parse().unwrap();
            assert_eq!(v.to_bits(), parsed.to_bits(), "{parsed}");
        }
    }
    assert!(plain > 10_000, "{plain}");
    // 20 digits overflow a u64 (18446744073709551617 would wrap to 1)
    for big in ["18446744073709551617", "-18446744073709551617"] {
        assert_eq!(fast_decimal(big.as_bytes()), None);
        assert_eq!(decimal_prefix(big.as_bytes(), 0), None);
    }
}
