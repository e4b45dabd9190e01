//! PNG copies of the report's SVG figures ([`gyrocal_plot::png`] renders them).

use gyrocal_plot::png::{svg_to_png, SaveError};
use std::path::PathBuf;

/// A PNG beside each SVG file, at the SVG's size.
pub fn convert_all(svgs: &[PathBuf]) -> Result<Vec<PathBuf>, SaveError> {
    svgs.iter()
        .map(|svg| {
            let text = std::fs::read_to_string(svg).map_err(|e| SaveError::File(svg.clone(), e))?;
            let png = svg.with_extension("png");
            let bytes = svg_to_png(&text).map_err(|e| SaveError::Render(png.clone(), e))?;
            std::fs::write(&png, bytes).map_err(|e| SaveError::File(png.clone(), e))?;
            Ok(png)
        })
        .collect()
}
