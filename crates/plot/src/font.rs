//! The one font every picture uses: DejaVu Sans, embedded in the binary (Bitstream Vera licence,
//! `fonts/LICENSE`), registered with plotters' ab_glyph text renderer on first use, so drawing
//! text needs no font installed on the machine.

use std::sync::OnceLock;

/// The family name under which the font is registered. It is also plotters' default family, so
/// text drawn without an explicit font (axis labels) finds it too.
pub const FAMILY: &str = "sans-serif";

/// DejaVu Sans 2.37: Latin, Greek (Ω, Φ, Ψ) and the mathematical symbols the figures use.
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the font once; true if it is available.
pub fn ensure() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, DEJAVU_SANS)
            .is_ok()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_registers() {
        assert!(ensure());
        assert!(ensure(), "registering twice is harmless");
    }
}
