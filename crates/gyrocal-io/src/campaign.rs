//! The campaign manifest's file schema (`campaign.toml`): the keys as written, read by the
//! calibration (`gyrocal_cal::manifest`, which checks them and says where a key is wrong)
//! and written by the simulator's campaigns, so the two cannot drift apart. See
//! `gyrocal_cal::manifest` for the file's description and an example.

use serde::{Deserialize, Serialize};

/// How to read a session file: at the top of the manifest (for every session) or per session.
#[derive(Serialize, Deserialize, Debug, Default, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ReadKeys {
    /// `rate_unit`: dps (default), rad/s, mrad/s or counts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_unit: Option<String>,
    /// `counts_per_dps`, with `rate_unit = "counts"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub counts_per_dps: Option<f64>,
    /// `columns`: the x, y, z rate columns.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub columns: Option<Vec<String>>,
    /// `temp_column`, °C.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub temp_column: Option<String>,
    /// `time_column`, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_column: Option<String>,
    /// `rate_hz`, for a file without a time column.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

impl ReadKeys {
    /// These keys, the manifest's `defaults` where these have none.
    pub fn or(&self, defaults: &ReadKeys) -> ReadKeys {
        ReadKeys {
            rate_unit: self.rate_unit.clone().or(defaults.rate_unit.clone()),
            counts_per_dps: self.counts_per_dps.or(defaults.counts_per_dps),
            columns: self.columns.clone().or(defaults.columns.clone()),
            temp_column: self.temp_column.clone().or(defaults.temp_column.clone()),
            time_column: self.time_column.clone().or(defaults.time_column.clone()),
            rate_hz: self.rate_hz.or(defaults.rate_hz),
        }
    }
}

/// What the platform did: a constant rate, or a turn by a known angle.
#[derive(Serialize, Deserialize, Debug, Default, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TruthKeys {
    /// `true_rate_dps = [x, y, z]`, deg/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub true_rate_dps: Option<Vec<f64>>,
    /// `true_angle_deg = [x, y, z]`, deg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub true_angle_deg: Option<Vec<f64>>,
    /// `angle_uncertainty_deg`, one standard deviation, with `true_angle_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_uncertainty_deg: Option<f64>,
}

/// One entry of a session's `segments`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SegmentKeys {
    /// `rows = [start, end]`: data rows, 0-based, end exclusive.
    pub rows: Vec<usize>,
    /// The segment's truth.
    #[serde(flatten)]
    pub truth: TruthKeys,
    /// `label`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// One `[[session]]`.
#[derive(Serialize, Deserialize, Debug, Default, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SessionKeys {
    /// `file`, relative to the manifest.
    pub file: String,
    /// The whole session's truth (or per segment).
    #[serde(flatten)]
    pub truth: TruthKeys,
    /// `ref_temp_c`: an external thermometer's reading, °C.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ref_temp_c: Option<f64>,
    /// `label`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// `verify = true`: kept out of the fit, used to check the calibration.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub verify: bool,
    /// `segments`: row ranges with their own truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segments: Option<Vec<SegmentKeys>>,
    /// The reading keys of the entry's file (the manifest's apply where it gives none).
    #[serde(flatten)]
    pub read: ReadKeys,
}

/// The whole manifest.
#[derive(Serialize, Deserialize, Debug, Default, Clone, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CampaignKeys {
    /// `sensor`: what was calibrated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
    /// `operator`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operator: Option<String>,
    /// `date`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub date: Option<String>,
    /// `notes`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notes: Option<String>,
    /// How to read every session's file (a session's own keys win).
    #[serde(flatten)]
    pub read: ReadKeys,
    /// The `[[session]]` entries, in file order.
    #[serde(default)]
    pub session: Vec<SessionKeys>,
}
