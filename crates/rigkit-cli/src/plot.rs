//! Shared by the commands that draw charts with plotters.

use plotters::style::FontStyle;

/// The largest font size up to `size` (not below 8) at which `text` in the registered
/// sans-serif font is at most `width` pixels wide: captions are measured to fit, not guessed.
pub fn fit_size(text: &str, size: u32, width: u32) -> u32 {
    use plotters::style::IntoFont;
    let mut s = size;
    while s > 8 {
        match ("sans-serif", s as f64).into_font().box_size(text) {
            Ok((w, _)) if w > width => s -= 1,
            _ => break,
        }
    }
    s
}

/// Registers a TrueType font for chart labels once per process: `RIGKIT_FONT`, or DejaVu Sans
/// where distributions put it (Debian: fonts-dejavu-core).
pub fn register_font() -> Result<(), String> {
    static FONT: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        let candidates = [
            std::env::var("RIGKIT_FONT").unwrap_or_default(),
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf".into(),
            "/usr/share/fonts/TTF/DejaVuSans.ttf".into(),
            "/usr/share/fonts/dejavu/DejaVuSans.ttf".into(),
            "/System/Library/Fonts/Supplemental/Arial.ttf".into(),
            "C:\\Windows\\Fonts\\arial.ttf".into(),
        ];
        let bytes = candidates
            .iter()
            .filter(|p| !p.is_empty())
            .find_map(|p| std::fs::read(p).ok())
            .ok_or("no TrueType font found for the chart labels (install fonts-dejavu-core or set RIGKIT_FONT)")?;
        plotters::style::register_font("sans-serif", FontStyle::Normal, Box::leak(bytes.into_boxed_slice()))
            .map_err(|_| "the font file could not be read".to_string())
    })
    .clone()
}
