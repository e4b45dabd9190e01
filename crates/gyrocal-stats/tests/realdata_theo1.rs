//! Theo1 on real gyroscopes (`../shared/realdata`, read its README; the files are not in
//! the repository): the FFT sum over detrended stretches against SP 1065 eq. 30 as written,
//! on a filtered, quantized ADIS16405 axis and on a CATS tag warming by 11 degC (a bias
//! ramp under the noise), at every octave m from the direct range to N/2.

mod common;
#[path = "../../../tests-support/realdata.rs"]
mod support;

use common::{rel_err, theo1_naive};
use gyrocal_stats::{averaging_factors, deviations, rate_to_phase, Stat, TauSpec};
use support::{adis16405, npz_f64, realdata};

fn check(name: &str, rate_dps: &[f64], rate_hz: f64) {
    let x = rate_to_phase(rate_dps, rate_hz);
    let ms = averaging_factors(Stat::Theo1, &TauSpec::Octave, x.len(), rate_hz);
    let got = deviations(Stat::Theo1, &x, rate_hz, &ms);
    assert_eq!(got.len(), ms.len(), "{name}");
    assert!(
        ms.iter().filter(|&&m| m > 56).count() >= 6,
        "{name}: {ms:?}"
    );
    for p in &got {
        let want = theo1_naive(&x, 1.0 / rate_hz, p.m);
        let rel = rel_err(p.dev, want);
        assert!(
            rel < 1e-9,
            "{name} m {}: {} vs {want} ({rel:e})",
            p.m,
            p.dev
        );
    }
}

#[test]
fn theo1_equals_eq_30_on_real_gyros() {
    if let Some((axes, rate_hz)) = adis16405(1) {
        check("ADIS16405 run 1 x", &axes[0][..20_000], rate_hz);
    }
    if let Some(path) = realdata("cats_tag_period1_1hz.npz") {
        let zip = std::fs::read(path).unwrap();
        let gy = npz_f64(&zip, "gy_mrad_s.npy");
        check("CATS gy", &gy[..20_000], 1.0);
    }
}
