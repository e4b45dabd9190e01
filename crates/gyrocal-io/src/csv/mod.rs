//! Session CSV: `time_s`, rate columns in deg/s, `temp_c` in °C, any order, extra columns
//! ignored.
//!
//! The file is read in one streaming pass of [`BATCH_BYTES`] at a time, each batch cut at
//! a line end and parsed in pieces on every core while the batch before is gathered; only
//! the columns asked for are kept, as f64 columns. A plain line (ASCII, no blanks, plain
//! decimals) is read straight from its bytes; any other line by the general path, which
//! gives every error. The time column is not kept: its order is checked as it is read, its
//! spacings are counted by value (the median spacing is exact from the counts), and the
//! spacings that may be gaps are noted with their lines.
//!
//! Modules: `pipeline` (the streaming read and the dataset it gathers), `piece` (a piece
//! of lines into columns, the general path), `plain` (the fast path for plain lines),
//! `number` (decimal parsing), `layout` (the header), `spacing` (time order, spacing,
//! gaps, the rate), `rewrite` (the streaming rewrite `gyrocal apply` uses), `write`
//! (the session CSV writer).

use crate::{
    check_rate, Dataset, Delimiter, InputError, RateUnit, ReadOptions, Remedy, Series, TimeUnit,
    DEFAULT_RATE_COLUMNS, GAP_FACTOR,
};
use std::collections::HashMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::Arc;

/// Bytes read and parsed at a time.
const BATCH_BYTES: usize = 4 << 20;

/// Distinct time spacings counted before the median falls back to keeping every spacing.
const MAX_DISTINCT_SPACINGS: usize = 1 << 20;

mod layout;
mod number;
mod piece;
mod pipeline;
mod plain;
#[cfg(test)]
mod plain_tests;
mod rewrite;
mod spacing;
#[cfg(test)]
mod tests;
mod write;

use layout::*;
use number::*;
use piece::*;
pub(crate) use pipeline::read_session;
use pipeline::*;
use plain::*;
pub use rewrite::{rewrite_session, session_columns, RateMap, RewriteError, Rewritten};
use spacing::*;
pub use write::{create_file, time_decimals, SessionFormat, SessionWriter};
