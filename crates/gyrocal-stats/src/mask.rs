//! ITU-T limit masks for TDEV and MTIE of primary reference clocks (allantools 2024.6
//! `mask`), τ in seconds, limits in seconds:
//!
//! * PRC, ITU-T G.811 (1997) Tables 1 and 3;
//! * PRTC-A and PRTC-B, ITU-T G.8272 (2018) Tables 1 and 2;
//! * ePRTC, ITU-T G.8272.1 (2016) Tables 1 and 2.

/// One of the masks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mask {
    /// G.811 PRC, TDEV.
    PrcTdev,
    /// G.811 PRC, MTIE.
    PrcMtie,
    /// G.8272.1 ePRTC, TDEV.
    EprtcTdev,
    /// G.8272.1 ePRTC, MTIE.
    EprtcMtie,
    /// G.8272 PRTC-A, TDEV.
    PrtcATdev,
    /// G.8272 PRTC-B, TDEV.
    PrtcBTdev,
    /// G.8272 PRTC-A, MTIE.
    PrtcAMtie,
    /// G.8272 PRTC-B, MTIE.
    PrtcBMtie,
}

impl Mask {
    /// The limit at `tau_s`, in seconds.
    pub fn limit_s(self, tau_s: f64) -> f64 {
        let t = tau_s;
        match self {
            Mask::PrcTdev | Mask::PrtcATdev => {
                if t < 100.0 {
                    3e-9
                } else if t < 1000.0 {
                    0.03e-9 * t
                } else {
                    30e-9
                }
            }
            Mask::PrcMtie => {
                if t < 1000.0 {
                    1e-6 * (0.275e-3 * t + 0.025)
                } else {
                    1e-6 * (1.0e-5 * t + 0.29)
                }
            }
            Mask::EprtcTdev => {
                if t < 30e3 {
                    1e-9
                } else if t < 300e3 {
                    3.33333e-5 * 1e-9 * t
                } else {
                    10e-9
                }
            }
            Mask::EprtcMtie => {
                if t <= 1.0 {
                    4e-9
                } else if t <= 100.0 {
                    1e-9 * (0.11114 * t + 3.89)
                } else if t <= 400_000.0 {
                    1e-9 * (0.0375e-3 * t + 15.0)
                } else {
                    30e-9
                }
            }
            Mask::PrtcBTdev => {
                if t < 100.0 {
                    1e-9
                } else if t < 500.0 {
                    0.01e-9 * t
                } else {
                    5e-9
                }
            }
            Mask::PrtcAMtie => {
                if t < 273.0 {
                    1e-6 * (0.275e-3 * t + 0.025)
                } else {
                    100e-9
                }
            }
            Mask::PrtcBMtie => {
                if t < 54.5 {
                    1e-6 * (0.275e-3 * t + 0.025)
                } else {
                    40e-9
                }
            }
        }
    }

    /// The mask of allantools' function name (`prc_tdev`, `prtcA_mtie`, …).
    pub fn from_name(name: &str) -> Option<Mask> {
        Some(match name {
            "prc_tdev" => Mask::PrcTdev,
            "prc_mtie" => Mask::PrcMtie,
            "eprtc_tdev" => Mask::EprtcTdev,
            "eprtc_mtie" => Mask::EprtcMtie,
            "prtcA_tdev" => Mask::PrtcATdev,
            "prtcB_tdev" => Mask::PrtcBTdev,
            "prtcA_mtie" => Mask::PrtcAMtie,
            "prtcB_mtie" => Mask::PrtcBMtie,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_are_continuous_where_the_standards_join_them() {
        assert!((Mask::PrcTdev.limit_s(100.0) - 3e-9).abs() < 1e-18);
        assert!((Mask::PrcTdev.limit_s(1000.0) - 30e-9).abs() < 1e-18);
        assert!((Mask::PrtcBTdev.limit_s(500.0) - 5e-9).abs() < 1e-18);
        assert!((Mask::EprtcMtie.limit_s(100.0) - 15.004e-9).abs() < 1e-15);
        assert!((Mask::PrtcAMtie.limit_s(272.9) - 100e-9).abs() < 1e-10);
        assert_eq!(Mask::from_name("prtcB_mtie"), Some(Mask::PrtcBMtie));
    }
}
