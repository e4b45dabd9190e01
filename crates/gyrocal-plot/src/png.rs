//! PNG from a figure's SVG in pure Rust (resvg), the text set in the system's fonts.

use std::sync::OnceLock;

/// Why a PNG was not made.
#[derive(Debug)]
pub enum PngError {
    /// The system has no font for the figure's text (Debian: `apt-get install
    /// fonts-dejavu-core`).
    NoFonts,
    /// The SVG did not parse (a bug: the plotter writes it).
    Svg(String),
    /// A size of zero, or too large for a pixmap.
    Size(u32, u32),
    /// The PNG encoder failed.
    Encode(String),
}

impl std::fmt::Display for PngError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PngError::NoFonts => f.write_str(
                "no fonts found for the figure's text (install one, e.g. apt-get install fonts-dejavu-core)",
            ),
            PngError::Svg(e) => write!(f, "the figure's SVG does not parse: {e}"),
            PngError::Size(w, h) => write!(f, "cannot make a {w}x{h} px image"),
            PngError::Encode(e) => write!(f, "cannot encode the PNG: {e}"),
        }
    }
}

impl std::error::Error for PngError {}

/// The system's fonts, loaded once (a few milliseconds).
fn fonts() -> &'static std::sync::Arc<resvg::usvg::fontdb::Database> {
    static FONTS: OnceLock<std::sync::Arc<resvg::usvg::fontdb::Database>> = OnceLock::new();
    FONTS.get_or_init(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_system_fonts();
        db.set_sans_serif_family("DejaVu Sans");
        std::sync::Arc::new(db)
    })
}

/// Writes `fig` to `path` at `width`×`height` px: `.svg` as SVG, `.png` rendered from it.
/// Any other extension is an error.
pub fn save_figure(
    path: &std::path::Path,
    fig: &crate::Figure,
    width: u32,
    height: u32,
) -> Result<(), SaveError> {
    let svg = fig.to_svg(f64::from(width), f64::from(height));
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("svg") => svg.into_bytes(),
        Some("png") => svg_to_png(&svg).map_err(|e| SaveError::Render(path.into(), e))?,
        _ => return Err(SaveError::Extension(path.into())),
    };
    std::fs::write(path, bytes).map_err(|e| SaveError::File(path.into(), e))
}

/// Why a figure was not saved.
#[derive(Debug)]
pub enum SaveError {
    /// The file could not be written.
    File(std::path::PathBuf, std::io::Error),
    /// The PNG could not be rendered (no fonts, for one).
    Render(std::path::PathBuf, PngError),
    /// An extension other than `.svg` or `.png`.
    Extension(std::path::PathBuf),
}

impl std::fmt::Display for SaveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SaveError::File(p, e) => write!(f, "{}: {e}", p.display()),
            SaveError::Render(p, e) => write!(f, "{}: {e}", p.display()),
            SaveError::Extension(p) => write!(f, "{}: the plot must be .svg or .png", p.display()),
        }
    }
}

impl std::error::Error for SaveError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SaveError::File(_, e) => Some(e),
            SaveError::Render(_, e) => Some(e),
            SaveError::Extension(_) => None,
        }
    }
}

/// The PNG bytes of `svg` (an SVG document with its own width and height).
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, PngError> {
    let fonts = fonts();
    if fonts.is_empty() {
        return Err(PngError::NoFonts);
    }
    let opt = resvg::usvg::Options {
        fontdb: fonts.clone(),
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(|e| PngError::Svg(e.to_string()))?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or(PngError::Size(size.width(), size.height()))?;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| PngError::Encode(e.to_string()))
}

#[cfg(test)]
mod tests {
    use crate::{Axis, Figure, Series};

    /// A figure's PNG has its size and carries ink: the curve and the text.
    #[test]
    fn a_figure_renders_with_its_text() {
        let mut fig = Figure::new("ADEV", Axis::log("τ (s)"), Axis::log("σ (deg/s)"));
        fig.series.push(Series::line(
            "x",
            vec![(1.0, 1e-2), (10.0, 3e-3), (100.0, 1e-3)],
        ));
        let png = match super::svg_to_png(&fig.to_svg(640.0, 420.0)) {
            Ok(p) => p,
            Err(super::PngError::NoFonts)
                if std::env::var_os("GYROCAL_REQUIRE_FONTS").is_none() =>
            {
                eprintln!("skipped: no system fonts");
                return;
            }
            Err(e) => panic!("{e}"),
        };
        assert_eq!(&png[1..4], b"PNG");
        let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((width, height), (640, 420));
        // with text the image compresses less than the same figure without labels
        let mut bare = Figure::new("", Axis::log(""), Axis::log(""));
        bare.series.push(Series::line(
            "",
            vec![(1.0, 1e-2), (10.0, 3e-3), (100.0, 1e-3)],
        ));
        let bare = super::svg_to_png(&bare.to_svg(640.0, 420.0)).unwrap();
        assert!(
            png.len() > bare.len() + 500,
            "{} vs {}",
            png.len(),
            bare.len()
        );
    }
}
