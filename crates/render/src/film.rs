//! The film: per-pixel values and the layers made from them (beauty, level, normal, depth,
//! base-triangle id, wireframe overlay), written as 8-bit sRGB PNG one layer at a time, or
//! all together as f32 channels of one EXR.

use std::path::Path;

use crate::world::Rgb;

/// What one pixel holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelValues {
    /// Linear RGB, averaged over the samples.
    pub beauty: Rgb,
    /// Distance along the first sample's ray (infinite for the background).
    pub depth: f32,
    /// The shading normal at the first sample (zero for the background).
    pub normal: [f32; 3],
    /// The subdivision level of the triangle hit by the first sample.
    pub level: Option<u8>,
    /// The base triangle of that triangle.
    pub base: Option<u32>,
    /// The mesh hit.
    pub mesh: Option<u32>,
    /// Pixels from the first sample to the nearest edge of the triangle it hit.
    pub edge_distance: f32,
}

impl PixelValues {
    /// A background pixel.
    pub fn background(color: Rgb) -> Self {
        Self {
            beauty: color,
            depth: f32::INFINITY,
            normal: [0.0; 3],
            level: None,
            base: None,
            mesh: None,
            edge_distance: f32::INFINITY,
        }
    }
}

/// The film layers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layer {
    /// The shaded image.
    Beauty,
    /// A grey shade per subdivision level (lighter for coarser), with a legend.
    Level,
    /// Normals as colours, `(n + 1) / 2`.
    Normal,
    /// Distance, near white to far black.
    Depth,
    /// The base triangle id in false colour.
    Base,
    /// The beauty image with the tessellation's edges drawn over it.
    Wireframe,
}

impl Layer {
    /// Every layer.
    pub const ALL: [Layer; 6] = [
        Layer::Beauty,
        Layer::Level,
        Layer::Normal,
        Layer::Depth,
        Layer::Base,
        Layer::Wireframe,
    ];

    /// The layer's name (`beauty`, `level`, `normal`, `depth`, `base`, `wireframe`).
    pub fn name(self) -> &'static str {
        match self {
            Layer::Beauty => "beauty",
            Layer::Level => "level",
            Layer::Normal => "normal",
            Layer::Depth => "depth",
            Layer::Base => "base",
            Layer::Wireframe => "wireframe",
        }
    }

    /// The layer named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == name)
    }
}

/// A rendered frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major pixels.
    pub pixels: Vec<PixelValues>,
}

/// sRGB encoding of a linear value, to 8 bits.
pub fn srgb8(linear: f32) -> u8 {
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// The grey of level `level` out of `max` (lighter for coarser, as in the paper's figure 2).
pub fn level_grey(level: u8, max: u8) -> f32 {
    0.95 - 0.8 * f32::from(level) / f32::from(max.max(1))
}

/// 3×5 bitmaps of the digits, one row per 3 bits, top row first.
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

impl Film {
    /// A film of background pixels.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![PixelValues::background([0.0; 3]); width as usize * height as usize],
        }
    }

    /// The bytes a film of `width × height` pixels holds while it is rendered and written:
    /// its pixels, and one 8-bit RGB layer at a time.
    pub fn bytes_for(width: u32, height: u32) -> u64 {
        (width as u64 * height as u64) * (size_of::<PixelValues>() as u64 + 3)
    }

    /// Sets pixel `(x, y)`.
    pub fn set(&mut self, x: u32, y: u32, v: PixelValues) {
        self.pixels[y as usize * self.width as usize + x as usize] = v;
    }

    /// Pixel `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> &PixelValues {
        &self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// The deepest level any pixel shows.
    pub fn max_level(&self) -> u8 {
        self.pixels
            .iter()
            .filter_map(|p| p.level)
            .max()
            .unwrap_or(0)
    }

    /// A layer as 8-bit sRGB pixels (row-major RGB).
    pub fn rgb8(&self, layer: Layer) -> Vec<u8> {
        let max_level = self.max_level();
        let far = self
            .pixels
            .iter()
            .map(|p| p.depth)
            .filter(|d| d.is_finite())
            .fold(0.0f32, f32::max)
            .max(1e-30);
        let mut out = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            let c: [u8; 3] = match layer {
                Layer::Beauty => p.beauty.map(srgb8),
                Layer::Level => match p.level {
                    Some(l) => [srgb8(level_grey(l, max_level)); 3],
                    None => [0, 0, 0],
                },
                Layer::Normal => p.normal.map(|n| {
                    if p.mesh.is_some() {
                        (((n + 1.0) / 2.0) * 255.0 + 0.5) as u8
                    } else {
                        0
                    }
                }),
                Layer::Depth => {
                    [if p.depth.is_finite() {
                        ((1.0 - 0.9 * p.depth / far) * 255.0 + 0.5) as u8
                    } else {
                        0
                    }; 3]
                }
                Layer::Base => match p.base {
                    Some(b) => false_colour(b),
                    None => [0, 0, 0],
                },
                Layer::Wireframe => {
                    if p.edge_distance < 0.5 {
                        [20, 20, 20]
                    } else {
                        p.beauty.map(srgb8)
                    }
                }
            };
            out.extend_from_slice(&c);
        }
        if layer == Layer::Level {
            self.draw_legend(&mut out, max_level);
        }
        out
    }

    /// A swatch per level with its number, in the bottom-left corner.
    fn draw_legend(&self, rgb: &mut [u8], max_level: u8) {
        let (w, h) = (self.width as usize, self.height as usize);
        let scale = (h / 120).clamp(1, 4);
        let cell = 6 * scale;
        let mut put = |x: usize, y: usize, c: u8| {
            if x < w && y < h {
                let i = 3 * (y * w + x);
                rgb[i..i + 3].fill(c);
            }
        };
        // A black panel behind the legend, for contrast with any image.
        let rows = (usize::from(max_level) + 1) * (cell + scale) + scale;
        let panel_w = 3 * scale + cell + 4 * scale * max_level.to_string().len();
        for y in h.saturating_sub(rows)..h {
            for x in 0..panel_w.min(w) {
                put(x, y, 0);
            }
        }
        for level in 0..=max_level {
            let y0 = h.saturating_sub(
                (usize::from(max_level) + 1 - usize::from(level)) * (cell + scale) + scale,
            );
            let grey = srgb8(level_grey(level, max_level));
            for dy in 0..cell {
                for dx in 0..cell {
                    put(scale + dx, y0 + dy, grey);
                }
            }
            // The level's number beside its swatch, white on black.
            let text: Vec<usize> = level
                .to_string()
                .bytes()
                .map(|b| usize::from(b - b'0'))
                .collect();
            for (k, &d) in text.iter().enumerate() {
                for (row, bits) in DIGITS[d].iter().enumerate() {
                    for col in 0..3 {
                        let on = bits & (4 >> col) != 0;
                        for sy in 0..scale {
                            for sx in 0..scale {
                                put(
                                    2 * scale + cell + (k * 4 + col) * scale + sx,
                                    y0 + scale * (row) + sy,
                                    if on { 255 } else { 0 },
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// Writes one layer as an 8-bit sRGB PNG.
    ///
    /// # Errors
    ///
    /// [`FilmError::Png`] with the image crate's error.
    pub fn write_png(&self, path: &Path, layer: Layer) -> Result<(), FilmError> {
        image::save_buffer_with_format(
            path,
            &self.rgb8(layer),
            self.width,
            self.height,
            image::ColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|source| FilmError::Png {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Writes every layer as f32 channels of one EXR: `R G B` (beauty, linear), `level`,
    /// `normal.X/Y/Z`, `depth`, `base`, `edge` (pixels to the nearest edge). Missing values
    /// (background) are NaN for level and base, infinite for depth.
    ///
    /// # Errors
    ///
    /// [`FilmError::Exr`] with the exr crate's error.
    pub fn write_exr(&self, path: &Path) -> Result<(), FilmError> {
        use exr::prelude::*;
        let size = (self.width as usize, self.height as usize);
        let channel = |name: &str, f: &dyn Fn(&PixelValues) -> f32| {
            AnyChannel::new(name, FlatSamples::F32(self.pixels.iter().map(f).collect()))
        };
        let channels = vec![
            channel("R", &|p| p.beauty[0]),
            channel("G", &|p| p.beauty[1]),
            channel("B", &|p| p.beauty[2]),
            channel("level", &|p| p.level.map_or(f32::NAN, f32::from)),
            channel("normal.X", &|p| p.normal[0]),
            channel("normal.Y", &|p| p.normal[1]),
            channel("normal.Z", &|p| p.normal[2]),
            channel("depth", &|p| p.depth),
            channel("base", &|p| p.base.map_or(f32::NAN, |b| b as f32)),
            channel("edge", &|p| p.edge_distance),
        ];
        let layer = exr::image::Layer::new(
            size,
            LayerAttributes::named("subtrace"),
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(channels)),
        );
        Image::from_layer(layer)
            .write()
            .to_file(path)
            .map_err(|source| FilmError::Exr {
                path: path.to_path_buf(),
                source,
            })
    }
}

/// Why a film could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FilmError {
    /// Encoding or writing a PNG failed.
    #[error("{}: {source}", path.display())]
    Png {
        /// The file.
        path: std::path::PathBuf,
        /// The image crate's error.
        source: image::ImageError,
    },
    /// Encoding or writing an EXR failed.
    #[error("{}: {source}", path.display())]
    Exr {
        /// The file.
        path: std::path::PathBuf,
        /// The exr crate's error.
        source: exr::error::Error,
    },
}

/// A deterministic, well-spread colour for an id.
pub fn false_colour(id: u32) -> [u8; 3] {
    let mut z = u64::from(id).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z ^= z >> 29;
    z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    [
        (z >> 8) as u8 | 0x30,
        (z >> 24) as u8 | 0x30,
        (z >> 40) as u8 | 0x30,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_and_greys_are_monotone_and_layers_have_names() {
        assert_eq!((srgb8(0.0), srgb8(1.0), srgb8(2.0)), (0, 255, 255));
        assert!(srgb8(0.2) > 100, "sRGB lifts the darks");
        assert!(level_grey(0, 5) > level_grey(5, 5));
        for l in Layer::ALL {
            assert_eq!(Layer::from_name(l.name()), Some(l));
        }
    }

    #[test]
    fn the_level_layer_has_a_legend() {
        let mut f = Film::new(64, 64);
        for y in 0..64 {
            for x in 0..64 {
                f.set(
                    x,
                    y,
                    PixelValues {
                        level: Some((x / 16) as u8),
                        ..PixelValues::background([0.0; 3])
                    },
                );
            }
        }
        let rgb = f.rgb8(Layer::Level);
        // Bottom-left: the swatch of level 3 (the darkest, drawn last, lowest).
        let i = 3 * (60 * 64 + 2);
        assert_eq!(rgb[i], srgb8(level_grey(3, 3)));
        assert_ne!(
            rgb,
            Film {
                pixels: f.pixels.clone(),
                ..f.clone()
            }
            .rgb8(Layer::Depth)
        );
    }
}
