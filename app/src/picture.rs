//! "Save picture": the drawing canvas as a PNG at device resolution, for slides and papers.
//!
//! egui hands over the painted frame through a screenshot callback
//! ([`egui::Context::request_screenshot`]) a frame or two after the request; [`PictureJob`] carries the
//! request across those frames. The image is cropped to the canvas (no side panel or toolbar), its
//! pixels are opaque, and it is encoded as an 8-bit RGB PNG ([`encode_png`]).

use std::sync::{Arc, Mutex};

use egui::{ColorImage, Rect};

/// Why no picture was saved.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PictureError {
    /// The canvas region lies outside the captured frame, or is empty.
    #[error("canvas region {region:?} px is empty or outside the {width}x{height} px frame")]
    Region {
        /// The requested region `[x0, y0, x1, y1]` in device pixels.
        region: [usize; 4],
        /// Width of the captured frame.
        width: usize,
        /// Height of the captured frame.
        height: usize,
    },
    /// The PNG encoder failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
    /// The renderer never delivered the frame.
    #[error("the renderer delivered no picture after {0} frames")]
    NoFrame(u32),
}

/// `rect` (points) in device pixels at `pixels_per_point`: `[x0, y0, x1, y1]`, each edge rounded to
/// the nearest pixel (so adjacent rectangles share their edge). Negative edges clamp to 0. O(1).
pub fn device_region(rect: Rect, pixels_per_point: f32) -> [usize; 4] {
    let px = |v: f32| (v * pixels_per_point).round().max(0.0) as usize;
    [px(rect.min.x), px(rect.min.y), px(rect.max.x), px(rect.max.y)]
}

/// The opaque RGB bytes (row-major, 3 per pixel) of `region` (device pixels, `[x0, y0, x1, y1]`) of
/// `image`, with the region's size. The region is clipped to the image; an empty result is an error.
/// Cost O(region pixels).
pub fn crop_rgb(image: &ColorImage, region: [usize; 4]) -> Result<(Vec<u8>, [usize; 2]), PictureError> {
    let [width, height] = image.size;
    let [x0, y0] = [region[0].min(width), region[1].min(height)];
    let [x1, y1] = [region[2].min(width), region[3].min(height)];
    if x1 <= x0 || y1 <= y0 {
        return Err(PictureError::Region { region, width, height });
    }
    let (w, h) = (x1 - x0, y1 - y0);
    let mut rgb = Vec::with_capacity(3 * w * h);
    for row in image.pixels.chunks_exact(width.max(1)).skip(y0).take(h) {
        for c in row.iter().skip(x0).take(w) {
            // The canvas is opaque (see web::create_webgl2_context): drop alpha.
            rgb.extend_from_slice(&[c.r(), c.g(), c.b()]);
        }
    }
    Ok((rgb, [w, h]))
}

/// An 8-bit RGB PNG of `rgb` (`3 * size[0] * size[1]` bytes, row-major). Fast deflate: a 4 MP frame
/// encodes in well under a second in the browser. Cost O(bytes).
pub fn encode_png(rgb: &[u8], size: [usize; 2]) -> Result<Vec<u8>, PictureError> {
    let enc_err = |e: png::EncodingError| PictureError::Encode(e.to_string());
    let (w, h) = (
        u32::try_from(size[0]).map_err(|e| PictureError::Encode(e.to_string()))?,
        u32::try_from(size[1]).map_err(|e| PictureError::Encode(e.to_string()))?,
    );
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(enc_err)?;
    writer.write_image_data(rgb).map_err(enc_err)?;
    writer.finish().map_err(enc_err)?;
    Ok(out)
}

/// Frames to wait for the renderer before giving up (eframe delivers after one or two).
const MAX_WAIT_FRAMES: u32 = 30;

/// Where the picture request stands.
#[derive(Debug, Default)]
pub enum PictureJob {
    /// Nothing asked.
    #[default]
    Idle,
    /// Asked this frame: the next frame paints the canvas without overlays and requests the screenshot.
    Requested,
    /// Screenshot requested; waiting for the renderer to fill `slot`.
    Capturing {
        /// Filled by the screenshot callback (which must be `Send`).
        slot: Arc<Mutex<Option<Arc<ColorImage>>>>,
        /// The canvas in device pixels, `[x0, y0, x1, y1]`.
        region: [usize; 4],
        /// Frames waited so far.
        waited: u32,
    },
}

impl PictureJob {
    /// Whether a picture is on its way (overlays such as the hint and the help stay hidden meanwhile).
    pub fn busy(&self) -> bool {
        !matches!(self, PictureJob::Idle)
    }

    /// Sends the screenshot request if one was asked for: the picture will show `canvas` (points).
    pub fn start(&mut self, ctx: &egui::Context, canvas: Rect) {
        if !matches!(self, PictureJob::Requested) {
            return;
        }
        let slot: Arc<Mutex<Option<Arc<ColorImage>>>> = Arc::default();
        let (target, repaint) = (Arc::clone(&slot), ctx.clone());
        ctx.request_screenshot(move |image| {
            if let Ok(mut s) = target.lock() {
                *s = Some(image);
            }
            repaint.request_repaint();
        });
        *self =
            PictureJob::Capturing { slot, region: device_region(canvas, ctx.pixels_per_point()), waited: 0 };
        ctx.request_repaint();
    }

    /// The finished PNG once the frame has arrived (`Some(Ok)`), an error, or `None` while waiting.
    pub fn poll(&mut self, ctx: &egui::Context) -> Option<Result<Vec<u8>, PictureError>> {
        let PictureJob::Capturing { slot, region, waited } = self else { return None };
        let image = slot.lock().ok().and_then(|mut s| s.take());
        let Some(image) = image else {
            *waited += 1;
            if *waited > MAX_WAIT_FRAMES {
                let n = *waited;
                *self = PictureJob::Idle;
                return Some(Err(PictureError::NoFrame(n)));
            }
            ctx.request_repaint();
            return None;
        };
        let region = *region;
        *self = PictureJob::Idle;
        Some(crop_rgb(&image, region).and_then(|(rgb, size)| encode_png(&rgb, size)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::{Color32, pos2};

    #[test]
    fn region_rounds_edges_and_the_crop_keeps_the_pixels_it_covers() {
        let r = Rect::from_min_max(pos2(10.2, 0.0), pos2(20.0, 5.0));
        assert_eq!(device_region(r, 2.0), [20, 0, 40, 10]);
        let mut img = ColorImage::filled([8, 4], Color32::BLACK);
        img.pixels[8 + 3] = Color32::from_rgb(200, 10, 30); // (3, 1)
        let (rgb, size) = crop_rgb(&img, [2, 1, 5, 3]).unwrap();
        assert_eq!(size, [3, 2]);
        assert_eq!(&rgb[3..6], &[200, 10, 30]);
        assert_eq!(rgb.len(), 18);
        // Clipped to the image; fully outside is an error naming the sizes.
        assert_eq!(crop_rgb(&img, [6, 2, 100, 100]).unwrap().1, [2, 2]);
        let err = crop_rgb(&img, [9, 0, 12, 4]).unwrap_err();
        assert!(err.to_string().contains("8x4"), "{err}");
    }

    #[test]
    fn encoded_png_has_the_signature_the_size_and_the_pixels() {
        let rgb: Vec<u8> = (0..3 * 5 * 2).map(|i| (i * 7) as u8).collect();
        let bytes = encode_png(&rgb, [5, 2]).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (5, 2));
        assert_eq!(&buf[..info.buffer_size()], &rgb[..]);
    }
}
