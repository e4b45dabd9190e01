//! PNG copies of the SVG figures, rendered in pure Rust ([`gyrocal_plot::png`]).

use std::path::{Path, PathBuf};

/// Why a PNG figure was not made.
#[derive(Debug)]
pub enum PngError {
    /// A file could not be read or written.
    File(PathBuf, std::io::Error),
    /// The figure could not be rendered (no fonts, for one).
    Render(PathBuf, gyrocal_plot::png::PngError),
    /// A figure extension other than `.svg` or `.png`.
    Extension(PathBuf),
}

impl std::fmt::Display for PngError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PngError::File(p, e) => write!(f, "{}: {e}", p.display()),
            PngError::Render(p, e) => write!(f, "{}: {e}", p.display()),
            PngError::Extension(p) => write!(f, "{}: the plot must be .svg or .png", p.display()),
        }
    }
}

impl std::error::Error for PngError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PngError::File(_, e) => Some(e),
            PngError::Render(_, e) => Some(e),
            PngError::Extension(_) => None,
        }
    }
}

/// Writes the PNG of the SVG document `svg` to `png`.
fn write_png(svg: &str, png: &Path) -> Result<(), PngError> {
    let bytes = gyrocal_plot::png::svg_to_png(svg).map_err(|e| PngError::Render(png.into(), e))?;
    std::fs::write(png, bytes).map_err(|e| PngError::File(png.into(), e))
}

/// A PNG beside each SVG file, at the SVG's size.
pub fn convert_all(svgs: &[PathBuf]) -> Result<Vec<PathBuf>, PngError> {
    svgs.iter()
        .map(|svg| {
            let text = std::fs::read_to_string(svg).map_err(|e| PngError::File(svg.clone(), e))?;
            let png = svg.with_extension("png");
            write_png(&text, &png)?;
            Ok(png)
        })
        .collect()
}

/// Writes `fig` to `path` at `width`×`height` px: `.svg` as SVG, `.png` rendered from it.
/// Any other extension is an error.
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
        Some("png") => write_png(&svg, path),
        _ => Err(PngError::Extension(path.into())),
    }
}
