//! `gyrocal` through the real binary, one module per command (one test binary: one link
//! instead of twelve).

mod common;

mod allan;
mod cal;
#[cfg(unix)]
mod capture;
mod dialects;
mod fleet;
mod handoff;
mod help;
mod layout;
mod noise;
mod realdata;
mod report;
mod simulate_average;
