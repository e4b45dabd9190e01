//! The Rust export compiles (it is included here) and evaluates exactly as the host model;
//! the C header compiles with gcc -std=c99 -Wall -Wextra -Werror and agrees with it.
use gyrocal_cal::export::{c_header, rust_const};
use gyrocal_cal::CalFile;

mod generated {
    include!("fixtures/cal_const.rs");
}

fn fixture() -> CalFile {
    CalFile::parse(include_str!("fixtures/cal.json"), "fixtures/cal.json").unwrap()
}

#[test]
fn rust_export_is_current_and_exact() {
    let text = rust_const(&fixture());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/cal_const.rs");
    if std::env::var_os("GYROCAL_BLESS").is_some() {
        std::fs::write(path, &text).unwrap();
    }
    assert_eq!(
        text,
        std::fs::read_to_string(path).unwrap(),
        "tests/fixtures/cal_const.rs is stale: rerun with GYROCAL_BLESS=1"
    );
    let host = fixture().model().unwrap();
    assert_eq!(generated::CALIBRATION, host);
    for t in [-30.0, -20.0, -16.25, 0.0, 12.5, 40.5, 45.0, 60.0] {
        for m in [-13.6, 0.0, 0.3, 250.0] {
            assert_eq!(
                generated::CALIBRATION.apply([m, m, m], t),
                host.apply([m, m, m], t)
            );
        }
    }
}

#[test]
fn c_header_compiles_and_agrees() {
    let d = gyrocal_testkit::TempDir::new("c-header");
    d.file("gyro_cal.h", c_header(&fixture()).as_bytes());
    let main = d.file(
        "main.c",
        b"#include <stdio.h>\n#include \"gyro_cal.h\"\nint main(void) {\n  float m[3], t, c[3];\n  while (scanf(\"%f %f %f %f\", &m[0], &m[1], &m[2], &t) == 4) {\n    gyro_cal_apply(m, t, c);\n    printf(\"%.9g %.9g %.9g\\n\", c[0], c[1], c[2]);\n  }\n  return 0;\n}\n",
    );
    let exe = d.0.join("cal");
    gyrocal_testkit::compile_c(&[&main], &[], &exe);
    let host = fixture().model().unwrap();
    let mut input = String::new();
    let mut want = Vec::new();
    for t in [
        -30.0f32,
        -20.0,
        -16.25,
        0.0,
        12.5,
        40.5,
        45.0,
        60.0,
        f32::NAN,
    ] {
        for m in [-13.6f32, 0.0, 0.3, 250.0] {
            input.push_str(&format!("{m} {} {} {t}\n", -m, 0.5 * m));
            want.push(
                host.apply(
                    [f64::from(m), -f64::from(m), 0.5 * f64::from(m)],
                    f64::from(t),
                )
                .rate_dps,
            );
        }
    }
    let text = gyrocal_testkit::run_with_stdin(&exe, &input);
    let got: Vec<Vec<f64>> = text
        .lines()
        .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        for k in 0..3 {
            // float (C) against f64 (host): a few float ULPs of the larger operand
            assert!(
                (g[k] - w[k]).abs() <= 2e-6 * (1.0 + w[k].abs()),
                "{g:?} vs {w:?}"
            );
        }
    }
}
