//! PNG copies of the SVG figures, rendered by a headless Chromium when one is installed
//! (Debian's `chromium`); nothing else on the system is needed for the SVG and HTML.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Why a PNG figure was not made.
#[derive(Debug)]
pub enum PngError {
    /// No headless Chromium on PATH (nor `GYROCAL_CHROMIUM`); the path asked for, if one.
    NoChromium(Option<PathBuf>),
    /// A file could not be read or written.
    File(PathBuf, std::io::Error),
    /// Chromium would not start.
    Start(PathBuf, std::io::Error),
    /// Chromium ran and made no PNG: the input and its last line of stderr.
    Render {
        /// The SVG or HTML.
        input: PathBuf,
        /// Chromium's last words.
        stderr: String,
    },
    /// A figure extension other than `.svg` or `.png`.
    Extension(PathBuf),
    /// A worker thread panicked.
    Panicked,
}

impl std::fmt::Display for PngError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const HOW: &str = "apt-get install chromium, or set GYROCAL_CHROMIUM";
        match self {
            PngError::NoChromium(None) => write!(f, "no headless Chromium found ({HOW})"),
            PngError::NoChromium(Some(p)) => write!(
                f,
                "{}: PNG needs a headless Chromium ({HOW}); use .svg",
                p.display()
            ),
            PngError::File(p, e) => write!(f, "{}: {e}", p.display()),
            PngError::Start(c, e) => write!(f, "cannot run {}: {e}", c.display()),
            PngError::Render { input, stderr } => {
                write!(f, "Chromium failed on {}: {stderr}", input.display())
            }
            PngError::Extension(p) => write!(f, "{}: the plot must be .svg or .png", p.display()),
            PngError::Panicked => f.write_str("PNG worker panicked"),
        }
    }
}

impl std::error::Error for PngError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PngError::File(_, e) | PngError::Start(_, e) => Some(e),
            _ => None,
        }
    }
}

/// A headless Chromium on PATH (`GYROCAL_CHROMIUM` overrides).
pub fn find_chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("GYROCAL_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in [
            "chromium",
            "chromium-browser",
            "google-chrome",
            "google-chrome-stable",
        ] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Renders `html_or_svg` to `png` at `width`×`height` CSS px.
pub fn screenshot(
    chromium: &Path,
    input: &Path,
    png: &Path,
    width: u32,
    height: u32,
) -> Result<(), PngError> {
    let abs = std::fs::canonicalize(input).map_err(|e| PngError::File(input.into(), e))?;
    let out = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
            "--disable-dev-shm-usage",
            &format!("--window-size={width},{height}"),
            &format!("--screenshot={}", png.display()),
        ])
        .arg(format!("file://{}", abs.display()))
        .output()
        .map_err(|e| PngError::Start(chromium.into(), e))?;
    if !out.status.success() || !png.exists() {
        return Err(PngError::Render {
            input: input.into(),
            stderr: String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
                .to_string(),
        });
    }
    Ok(())
}

/// PNG beside each SVG (900×600 px, the SVG's size), two at a time.
pub fn convert_all(svgs: &[PathBuf]) -> Result<Vec<PathBuf>, PngError> {
    let chromium = find_chromium().ok_or(PngError::NoChromium(None))?;
    let pngs: Vec<PathBuf> = svgs.iter().map(|s| s.with_extension("png")).collect();
    let results: Vec<Result<(), PngError>> = std::thread::scope(|scope| {
        let chunks: Vec<Vec<(PathBuf, PathBuf)>> = (0..2)
            .map(|k| {
                svgs.iter()
                    .cloned()
                    .zip(pngs.iter().cloned())
                    .skip(k)
                    .step_by(2)
                    .collect()
            })
            .collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                let chromium = chromium.clone();
                scope.spawn(move || {
                    for (svg, png) in chunk {
                        screenshot(&chromium, &svg, &png, 900, 600)?;
                    }
                    Ok(())
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or(Err(PngError::Panicked)))
            .collect()
    });
    for r in results {
        r?;
    }
    Ok(pngs)
}

/// Writes `fig` to `path`: `.svg` as SVG; `.png` rendered by headless Chromium (the SVG is
/// written beside it first, then removed). Any other extension is an error.
pub fn save_figure(
    path: &Path,
    fig: &gyrocal_plot::Figure,
    width: u32,
    height: u32,
) -> Result<(), PngError> {
    let svg = fig.to_svg(f64::from(width), f64::from(height));
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg") => std::fs::write(path, svg).map_err(|e| PngError::File(path.into(), e)),
        Some("png") => {
            let chromium =
                find_chromium().ok_or_else(|| PngError::NoChromium(Some(path.into())))?;
            let tmp = path.with_extension("tmp.svg");
            std::fs::write(&tmp, svg).map_err(|e| PngError::File(tmp.clone(), e))?;
            let r = screenshot(&chromium, &tmp, path, width, height);
            let _ = std::fs::remove_file(&tmp);
            r
        }
        _ => Err(PngError::Extension(path.into())),
    }
}
