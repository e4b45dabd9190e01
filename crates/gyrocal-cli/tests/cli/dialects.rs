//! Files as labs write them: a European spreadsheet export (`;`, decimal comma), rad/s with
//! a time in ms, raw counts with the lab's own column names. Each gives the same Allan
//! deviation and noise terms as the deg/s session CSV it was made from.

use crate::common::*;

/// The session CSV's rows: time_s and the three rates in deg/s, and temp_c.
fn rows(csv: &str) -> Vec<[f64; 5]> {
    csv.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            // seq,time_s,gx_dps,gy_dps,gz_dps,temp_c
            [f[1], f[2], f[3], f[4], f[5]]
        })
        .collect()
}

fn oadev(args: &[&str]) -> Vec<f64> {
    let mut all = vec!["allan"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--json", "-"]);
    let o = gyrocal(&all);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    assert_eq!(v["series"][0]["unit"], "deg/s", "{}", o.stdout);
    v["series"][0]["dev"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a.iter().zip(b) {
        assert!((x / y - 1.0).abs() < 1e-9, "{what}: {x} vs {y}");
    }
}

#[test]
fn european_csv_rad_s_with_ms_and_counts_read_as_the_deg_s_file() {
    let d = TempDir::new("dialects");
    let src = d.0.join("s.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&src),
        "--duration",
        "120",
        "--rate-hz",
        "100",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let r = rows(&std::fs::read_to_string(&src).unwrap());
    let reference = oadev(&[p(&src), "--column", "gx_dps"]);

    // ';' between fields, decimal commas, detected
    let mut eu = String::from("time_s;gx_dps;gy_dps;gz_dps;temp_c\n");
    for x in &r {
        let f: Vec<String> = x
            .iter()
            .map(|v| format!("{v:?}").replace('.', ","))
            .collect();
        eu.push_str(&f.join(";"));
        eu.push('\n');
    }
    let eu_path = d.file("eu.csv", eu.as_bytes());
    close(
        &oadev(&[p(&eu_path), "--column", "gx_dps"]),
        &reference,
        "european",
    );

    // rad/s by the names' suffix, time in ms by its suffix
    let rad = std::f64::consts::PI / 180.0;
    let mut rs = String::from("time_ms,gx_rad_s,gy_rad_s,gz_rad_s,temp_c\n");
    for x in &r {
        rs.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?}\n",
            x[0] * 1e3,
            x[1] * rad,
            x[2] * rad,
            x[3] * rad,
            x[4]
        ));
    }
    let rs_path = d.file("rad.csv", rs.as_bytes());
    close(
        &oadev(&[p(&rs_path), "--column", "gx_rad_s"]),
        &reference,
        "rad/s + ms",
    );

    // the lab's own names and raw counts, tab-separated, given on the command line
    let mut counts = String::from("t\tgyro_x\tgyro_y\tgyro_z\ttemperature\n");
    for x in &r {
        counts.push_str(&format!(
            "{:?}\t{:?}\t{:?}\t{:?}\t{:?}\n",
            x[0],
            x[1] * 16.4,
            x[2] * 16.4,
            x[3] * 16.4,
            x[4]
        ));
    }
    let c_path = d.file("counts.tsv.csv", counts.as_bytes());
    let c_args = [
        p(&c_path),
        "--gyro-columns",
        "gyro_x",
        "--time-column",
        "t",
        "--temp-column",
        "temperature",
        "--rate-unit",
        "counts",
        "--counts-per-dps",
        "16.4",
    ];
    close(&oadev(&c_args), &reference, "counts");

    // noise terms agree too
    let noise = |args: &[&str]| -> serde_json::Value {
        let mut all = vec!["noise"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--json", "-"]);
        let o = gyrocal(&all);
        assert_eq!(o.code, 0, "{}", o.stderr);
        serde_json::from_str(&o.stdout).unwrap()
    };
    let a = noise(&[p(&src), "--column", "gx_dps"]);
    let b = noise(&[p(&eu_path), "--column", "gx_dps"]);
    let arw = |v: &serde_json::Value| v["series"][0]["arw_deg_per_sqrt_h"].as_f64().unwrap();
    assert!(
        (arw(&a) / arw(&b) - 1.0).abs() < 1e-9,
        "{} {}",
        arw(&a),
        arw(&b)
    );

    // rad/s under deg/s names: the noise terms say they look wrong
    let renamed = d.file(
        "renamed.csv",
        rs.replace(
            "time_ms,gx_rad_s,gy_rad_s,gz_rad_s",
            "time_ms,gx_dps,gy_dps,gz_dps",
        )
        .as_bytes(),
    );
    let o = gyrocal(&["noise", p(&renamed), "--column", "gx_dps"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("--rate-unit rad/s"), "{}", o.stderr);
    let o = gyrocal(&["noise", p(&src), "--column", "gx_dps"]);
    assert!(!o.stderr.contains("--rate-unit rad/s"), "{}", o.stderr);
    // a time column in ms read as seconds says so
    let o = gyrocal(&[
        "allan",
        p(&rs_path),
        "--column",
        "gx_rad_s",
        "--time-unit",
        "s",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("(ms, us or ns)"), "{}", o.stderr);
    // a semicolon file read at commas names the cause
    let o = gyrocal(&["allan", p(&eu_path), "--delimiter", ","]);
    assert_bad(&o, &["eu.csv:1", "--delimiter"]);
    // bad values are usage errors
    assert_eq!(gyrocal(&["allan", p(&src), "--time-unit", "min"]).code, 2);
    assert_eq!(gyrocal(&["allan", p(&src), "--delimiter", "|"]).code, 2);
    assert_bad(
        &gyrocal(&["allan", p(&src), "--rate-unit", "counts"]),
        &["--rate-unit", "counts_per_dps"],
    );
}
