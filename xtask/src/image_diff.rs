//! Differences between two 8-bit RGB images: the figures the report and the reference
//! check use, and a difference image to look at.

use serde::Serialize;

/// An 8-bit RGB image, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgb8 {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `3 · width · height` bytes.
    pub data: Vec<u8>,
}

impl Rgb8 {
    /// Reads a PNG.
    ///
    /// # Errors
    ///
    /// An unreadable or undecodable file.
    pub fn read_png(path: &std::path::Path) -> anyhow::Result<Self> {
        let img = image::open(path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?
            .to_rgb8();
        Ok(Self {
            width: img.width(),
            height: img.height(),
            data: img.into_raw(),
        })
    }

    /// Encodes as PNG.
    ///
    /// # Errors
    ///
    /// An encoder failure.
    pub fn png_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let mut out = std::io::Cursor::new(Vec::new());
        image::RgbImage::from_raw(self.width, self.height, self.data.clone())
            .ok_or_else(|| anyhow::anyhow!("image buffer of the wrong size"))?
            .write_to(&mut out, image::ImageFormat::Png)?;
        Ok(out.into_inner())
    }
}

/// How two images differ.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Difference {
    /// Mean absolute difference over all channels, on 0..1.
    pub mean: f64,
    /// Largest channel difference, on 0..1.
    pub max: f64,
    /// Share (0..1) of pixels with some channel differing by more than 1/255.
    pub share: f64,
    /// That many pixels.
    pub pixels_over: usize,
}

/// Compares `a` with `b`.
///
/// # Errors
///
/// The images have different sizes.
pub fn compare(a: &Rgb8, b: &Rgb8) -> anyhow::Result<Difference> {
    if (a.width, a.height) != (b.width, b.height) {
        anyhow::bail!(
            "the images differ in size: {}×{} against {}×{}",
            a.width,
            a.height,
            b.width,
            b.height
        );
    }
    let mut sum = 0u64;
    let mut max = 0u8;
    let mut over = 0usize;
    for (pa, pb) in a.data.chunks_exact(3).zip(b.data.chunks_exact(3)) {
        let mut pixel_max = 0u8;
        for (&x, &y) in pa.iter().zip(pb) {
            let d = x.abs_diff(y);
            sum += u64::from(d);
            pixel_max = pixel_max.max(d);
        }
        max = max.max(pixel_max);
        if pixel_max > 1 {
            over += 1;
        }
    }
    let pixels = (a.width as usize * a.height as usize).max(1);
    Ok(Difference {
        mean: sum as f64 / (3 * pixels) as f64 / 255.0,
        max: f64::from(max) / 255.0,
        share: over as f64 / pixels as f64,
        pixels_over: over,
    })
}

/// A difference image: black where equal, brighter with the largest channel difference
/// (amplified 8×), red where it exceeds 1/255.
pub fn difference_image(a: &Rgb8, b: &Rgb8) -> Rgb8 {
    let mut data = Vec::with_capacity(a.data.len());
    for (pa, pb) in a.data.chunks_exact(3).zip(b.data.chunks_exact(3)) {
        let d = pa
            .iter()
            .zip(pb)
            .map(|(&x, &y)| x.abs_diff(y))
            .max()
            .unwrap_or(0);
        let v = d.saturating_mul(8);
        if d > 1 {
            data.extend_from_slice(&[v.max(96), v / 4, v / 4]);
        } else {
            data.extend_from_slice(&[v, v, v]);
        }
    }
    Rgb8 {
        width: a.width,
        height: a.height,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(data: &[u8]) -> Rgb8 {
        Rgb8 {
            width: (data.len() / 3) as u32,
            height: 1,
            data: data.to_vec(),
        }
    }

    #[test]
    fn figures_of_a_known_difference() {
        let a = img(&[0, 0, 0, 10, 10, 10, 200, 200, 200, 5, 5, 5]);
        let b = img(&[0, 0, 0, 11, 10, 10, 200, 251, 200, 5, 5, 8]);
        let d = compare(&a, &b).unwrap();
        // Channel differences 1, 51, 3 over 12 channels.
        assert!((d.mean - 55.0 / 12.0 / 255.0).abs() < 1e-15);
        assert!((d.max - 51.0 / 255.0).abs() < 1e-15);
        // A difference of exactly 1/255 does not count; 51 and 3 do.
        assert_eq!(d.pixels_over, 2);
        assert!((d.share - 0.5).abs() < 1e-15);
        assert_eq!(compare(&a, &a).unwrap(), Difference::default());
    }

    #[test]
    fn sizes_must_match() {
        let a = img(&[0; 6]);
        let b = img(&[0; 9]);
        assert!(compare(&a, &b).unwrap_err().to_string().contains("2×1"));
    }

    #[test]
    fn the_difference_image_marks_what_counts() {
        let a = img(&[0, 0, 0, 10, 10, 10, 100, 100, 100]);
        let b = img(&[0, 0, 0, 11, 10, 10, 100, 140, 100]);
        let d = difference_image(&a, &b);
        assert_eq!(&d.data[0..3], &[0, 0, 0]);
        assert_eq!(&d.data[3..6], &[8, 8, 8]);
        assert!(d.data[6] > d.data[7]);
        let png = d.png_bytes().unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
