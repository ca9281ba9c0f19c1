//! PNG plots of plain data: bifurcation diagrams (density-shaded, with
//! located bifurcation points marked where asked), basin and
//! regime maps, phase portraits, energy curves, equilibrium branches, sliding
//! regions and oblique views of the (x, x', t) state space.
//!
//! Every plot is drawn into an in-memory RGB buffer with plotters, encoded
//! with `png` and written whole or not at all through
//! [`crate::output::AtomicFile`]. Text uses the DejaVu Sans font embedded in
//! the binary (registered with plotters' `ab_glyph` font table), so a machine
//! without system fonts or fontconfig draws the same labels.
//!
//! The functions take plain slices and small structs, never engine types, so
//! any stage (CLI, figures, tests) can draw without running a sweep.
//!
//! See also: [`density`] (bifurcation diagrams), [`maps`] (basin, regime and
//! sliding-region rasters), [`lines`] (phase portraits, energy and
//! equilibrium curves), [`space`] (state-space view), [`atlas_fractions`] and
//! [`atlas_diagram`] (the attractor atlas: stacked basin fractions, Poincaré
//! points by attractor id).

mod annotate;
mod atlas;
pub mod density;
pub mod lines;
pub mod maps;
pub mod series;
pub mod space;

mod frame;

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::output::{AtomicFile, OutputError};

pub use annotate::BifMarker;
pub use atlas::{AtlasPoint, FractionBand, atlas_diagram, atlas_fractions};
pub use density::{BifPoint, DensityGrid, bifurcation, bifurcation_density, bifurcation_points};
pub use lines::{
    Branch, Curve, EnergyLevel, Mark, energy_curves, equilibrium_curves, phase_portrait,
};
pub use maps::{
    BasinMap, CLASS_BIN, CLASS_COLOURS, ClassColours, LayerKind, RegimeMap, SlidingRegion, basin,
    class_colours, regime, sliding_region,
};
pub use series::{BifSeries, SeriesMarker, bifurcation_series};
pub use space::{StatePoint, state_space};

/// The font drawn for every text, embedded so no system font is ever looked up.
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The family names plotters asks its font table for; all map to the
/// embedded font, so a default style anywhere in plotters still finds it.
const FONT_FAMILIES: [&str; 3] = ["sans-serif", "serif", "monospace"];

/// The family name our own text styles use.
pub(crate) const FONT: &str = "sans-serif";

/// Size and resolution of a plot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Resolution: font sizes and line widths scale with `dpi / 100`, and the
    /// PNG records it (pHYs chunk) for print sizing.
    pub dpi: f64,
}

impl Default for PlotOptions {
    /// 1200 x 800 at 100 dpi: a screen-sized figure whose text reads at 1:1.
    fn default() -> Self {
        PlotOptions {
            width: 1200,
            height: 800,
            dpi: 100.0,
        }
    }
}

impl PlotOptions {
    /// Smallest and largest image side accepted, in pixels.
    pub const SIDE_RANGE: (u32, u32) = (160, 20_000);
    /// Smallest and largest resolution accepted.
    pub const DPI_RANGE: (f64, f64) = (10.0, 1200.0);

    /// The factor that font sizes and line widths are multiplied by.
    pub fn scale(&self) -> f64 {
        self.dpi / 100.0
    }

    fn validate(&self) -> Result<(), PlotError> {
        let (lo, hi) = Self::SIDE_RANGE;
        let bad = |reason| PlotError::BadOptions {
            width: self.width,
            height: self.height,
            dpi: self.dpi,
            reason,
        };
        if !(lo..=hi).contains(&self.width) || !(lo..=hi).contains(&self.height) {
            return Err(bad("image side out of range"));
        }
        let (dlo, dhi) = Self::DPI_RANGE;
        if !(self.dpi.is_finite() && (dlo..=dhi).contains(&self.dpi)) {
            return Err(bad("dpi out of range"));
        }
        // The frame (title, tick labels, axis names) grows with dpi; below
        // this the plot area would vanish.
        let s = self.scale();
        if f64::from(self.width) < 260.0 * s || f64::from(self.height) < 200.0 * s {
            return Err(bad("image too small for its text at this dpi"));
        }
        Ok(())
    }
}

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// The colour `0xRRGGBB`, as colour maps are published.
    pub const fn hex(v: u32) -> Rgb {
        Rgb((v >> 16) as u8, (v >> 8) as u8, v as u8)
    }

    /// The colours `0xRRGGBB` of a published table, in order.
    pub const fn table<const N: usize>(hex: [u32; N]) -> [Rgb; N] {
        let mut out = [Rgb(0, 0, 0); N];
        let mut i = 0;
        while i < N {
            out[i] = Rgb::hex(hex[i]);
            i += 1;
        }
        out
    }

    /// Black: also the colour of label -1 (lost contact / diverged).
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    /// White: the background.
    pub const WHITE: Rgb = Rgb(255, 255, 255);
    /// The paper's green for stick segments and stuck samples.
    pub const STICK_GREEN: Rgb = Rgb(0, 170, 0);
    /// The grey of the stick (sliding) region in the (x, t) plane.
    pub const STICK_REGION: Rgb = Rgb(170, 170, 170);
    /// Light grey for cells with no value (NaN) in a map.
    pub const NO_VALUE: Rgb = Rgb(200, 200, 200);
    /// Mid grey for period 0 in a regime map: no period found up to p_max
    /// (chaotic or longer).
    pub const NO_PERIOD: Rgb = Rgb(128, 128, 128);
    /// Blue, the paper's colour for the potential V(x).
    pub const BLUE: Rgb = Rgb(0, 60, 220);
    /// Red.
    pub const RED: Rgb = Rgb(210, 20, 20);

    pub(crate) fn to_plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// The qualitative palette of categorical maps (Tableau 10, green moved back
/// so the first labels never look like stick green); label `k >= 0` gets
/// `PALETTE[k % 10]`. Tableau 10 is the strong half of Tableau 20
/// ([`maps::CLASS_COLOURS`]) and its grey.
pub const PALETTE: [Rgb; 10] = {
    let c = maps::CLASS_COLOURS;
    [
        c[0],
        c[1],
        c[3],
        c[4],
        c[8],
        c[5],
        c[6],
        c[7],
        c[2],
        Rgb(127, 127, 127),
    ]
};

/// Line colours for curves without their own colour: no green, which marks
/// stick segments.
pub(crate) const LINE_PALETTE: [Rgb; 6] = [
    Rgb(0, 0, 0),
    Rgb(0, 60, 220),
    Rgb(210, 20, 20),
    Rgb(140, 60, 180),
    Rgb(230, 120, 0),
    Rgb(0, 150, 170),
];

/// The colour of a categorical label: -1 (lost contact / diverged) is black,
/// other negative labels dark grey, `k >= 0` is `PALETTE[k % 10]`.
pub fn label_colour(label: i32) -> Rgb {
    match label {
        -1 => Rgb::BLACK,
        l if l < 0 => Rgb(80, 80, 80),
        l => PALETTE[l as usize % PALETTE.len()],
    }
}

/// Why a plot could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Size or resolution out of range.
    #[error(
        "plot size {width}x{height} at {dpi} dpi: {reason}; allowed: width and height 160..=20000 pixels, dpi 10..=1200, at least 260x200 pixels per 100 dpi"
    )]
    BadOptions {
        /// The requested width, pixels.
        width: u32,
        /// The requested height, pixels.
        height: u32,
        /// The requested resolution, dots per inch (it scales fonts and lines).
        dpi: f64,
        /// Which limit is broken.
        reason: &'static str,
    },
    /// A data slice does not have the length the grid or axes imply.
    #[error("{what}: {got} values; expected {expected}")]
    LengthMismatch {
        /// What the data is (an axis, a layer, a series), as the message names it.
        what: &'static str,
        /// The length the grid or axes imply.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// Nothing finite to plot (and no range to draw empty axes over).
    #[error("{what}: no finite data to plot")]
    NoData {
        /// What the data is (an axis, a layer, a series), as the message names it.
        what: &'static str,
    },
    /// An axis range that is not finite or not increasing.
    #[error("{what}: range {lo}..{hi}; allowed: finite bounds with lo < hi")]
    BadRange {
        /// What the data is (an axis, a layer, a series), as the message names it.
        what: &'static str,
        /// The lower bound given.
        lo: f64,
        /// The upper bound given.
        hi: f64,
    },
    /// Grid axis values that are not finite and strictly increasing.
    #[error("{what}: value at index {index} is not finite or not above the one before")]
    NotIncreasing {
        /// What the data is (an axis, a layer, a series), as the message names it.
        what: &'static str,
        /// The index of the first bad value.
        index: usize,
    },
    /// A grid with no cells.
    #[error("{what}: grid {nx}x{ny}; allowed: at least 1x1")]
    EmptyGrid {
        /// What the data is (an axis, a layer, a series), as the message names it.
        what: &'static str,
        /// Cells along x.
        nx: usize,
        /// Cells along y.
        ny: usize,
    },
    /// The embedded font did not parse (a broken build).
    #[error("the embedded font assets/DejaVuSans.ttf could not be loaded")]
    Font,
    /// plotters failed while drawing.
    #[error("drawing the plot: {0}")]
    Draw(String),
    /// The PNG encoder failed.
    #[error("encoding the PNG: {0}")]
    Encode(#[from] png::EncodingError),
    /// Writing the file failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}

/// Registers the embedded font with plotters (once per process); every plot
/// calls it, and it is public so callers drawing their own plotters text can
/// make sure the font table is filled.
pub fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        FONT_FAMILIES.iter().all(|family| {
            plotters::style::register_font(family, FontStyle::Normal, DEJAVU_SANS).is_ok()
        })
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// A drawing area on the in-memory bitmap.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Draws with `draw` on a white image of `opts`' size, encodes it as PNG and
/// writes it atomically to `path`.
pub(crate) fn render<F>(path: &Path, opts: &PlotOptions, draw: F) -> Result<(), PlotError>
where
    F: FnOnce(&Area<'_>, &frame::Style) -> Result<(), PlotError>,
{
    opts.validate()?;
    ensure_font()?;
    let (w, h) = (opts.width, opts.height);
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root, &frame::Style::new(opts))?;
        root.present()?;
    }
    let bytes = encode_png(&buf, w, h, opts.dpi)?;
    AtomicFile::write_all(path, &bytes)?;
    Ok(())
}

/// Encodes the RGB buffer as PNG: indexed (a palette of the colours used,
/// 8, 4, 2 or 1 bits per pixel) when it has at most 256 colours, as most
/// plots do, else 8-bit RGB; both lossless. Indexed images are a fraction of
/// the size (a figures directory of dozens of plots stays small).
fn encode_png(rgb: &[u8], w: u32, h: u32, dpi: f64) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::with_capacity(rgb.len() / 8);
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        let indexed = Indexed::of(rgb, w as usize);
        match &indexed {
            Some(ix) => {
                enc.set_color(png::ColorType::Indexed);
                enc.set_depth(ix.depth);
                enc.set_palette(ix.palette.clone());
                enc.set_filter(png::FilterType::NoFilter);
            }
            None => {
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
            }
        }
        enc.set_compression(png::Compression::Best);
        let per_metre = (dpi / 0.0254).round() as u32;
        enc.set_pixel_dims(Some(png::PixelDimensions {
            xppu: per_metre,
            yppu: per_metre,
            unit: png::Unit::Meter,
        }));
        let mut writer = enc.write_header()?;
        match &indexed {
            Some(ix) => writer.write_image_data(&ix.data)?,
            None => writer.write_image_data(rgb)?,
        }
        writer.finish()?;
    }
    Ok(out)
}

/// An image as palette indices, rows packed at `depth` bits per pixel.
struct Indexed {
    palette: Vec<u8>,
    depth: png::BitDepth,
    data: Vec<u8>,
}

impl Indexed {
    /// The indexed form of `rgb` (rows of `w` pixels), or `None` past 256
    /// colours. Colours are numbered in order of first appearance, so the
    /// bytes depend on the image alone.
    fn of(rgb: &[u8], w: usize) -> Option<Indexed> {
        let mut index = std::collections::HashMap::<[u8; 3], u8>::new();
        let mut palette = Vec::new();
        let mut idx = Vec::with_capacity(rgb.len() / 3);
        for px in rgb.chunks_exact(3) {
            let c = [px[0], px[1], px[2]];
            let i = match index.get(&c) {
                Some(i) => *i,
                None => {
                    let n = index.len();
                    if n == 256 {
                        return None;
                    }
                    index.insert(c, n as u8);
                    palette.extend_from_slice(&c);
                    n as u8
                }
            };
            idx.push(i);
        }
        let (depth, bits) = match index.len() {
            0..=2 => (png::BitDepth::One, 1),
            3..=4 => (png::BitDepth::Two, 2),
            5..=16 => (png::BitDepth::Four, 4),
            _ => (png::BitDepth::Eight, 8),
        };
        let per_byte = 8 / bits;
        let mut data = Vec::with_capacity(idx.len() / per_byte + idx.len() / w.max(1) + 1);
        for row in idx.chunks(w.max(1)) {
            for group in row.chunks(per_byte) {
                let mut b = 0u8;
                for (k, &i) in group.iter().enumerate() {
                    b |= i << (8 - bits * (k + 1));
                }
                data.push(b);
            }
        }
        Some(Indexed {
            palette,
            depth,
            data,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_colours_are_red_green_blue_from_the_high_byte() {
        assert_eq!(Rgb::hex(0x1f77b4), Rgb(31, 119, 180));
        assert_eq!(
            Rgb::table([0xff0000, 0x00ff00, 0x0000ff]),
            [Rgb(255, 0, 0), Rgb(0, 255, 0), Rgb(0, 0, 255)]
        );
        // Tableau 10 is Tableau 20's strong half, in its own order.
        assert_eq!(PALETTE[2], Rgb(214, 39, 40));
        assert_eq!(PALETTE[8], Rgb(44, 160, 44));
    }
}
