//! The temperature summary of a log analysed for noise (`noise`, `allan`), its warning on
//! stderr.

pub use gyrocal_io::temperature::TemperatureSummary;

/// [`gyrocal_io::temperature::summarize`], with its warning printed on stderr for `path`.
pub fn check(path: &std::path::Path, temp_c: Option<&[f64]>) -> Option<TemperatureSummary> {
    let t = temp_c.and_then(gyrocal_io::temperature::summarize);
    if let Some(w) = t.as_ref().and_then(|t| t.warning.as_ref()) {
        eprintln!("gyrocal: warning: {}: {w}", path.display());
    }
    t
}
