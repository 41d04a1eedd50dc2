//! Animated GIF of an episode. Frames are mapped onto one fixed global palette (the
//! drawing's exact colours first, then a 6×6×6 colour cube for anti-aliased edges)
//! through a 32×32×32 look-up table, which is far faster than NeuQuant and gives the
//! same palette for every episode. After the first frame only the rectangle that changed
//! is stored, with its unchanged pixels transparent.

use crate::color::{exact_frame_colors, Rgba};
use crate::error::{RenderError, Result};
use crate::options::{invalid, RenderOptions};
use crate::raster::FrameRenderer;
use crate::scene::Scene;
use std::path::Path;

/// GIF delays are stored in hundredths of a second.
const MS_PER_GIF_DELAY_UNIT: u32 = 10;
/// Levels per channel of the colour cube that fills the palette after the exact colours.
const CUBE_LEVELS: usize = 6;
/// Palette slot kept free for "unchanged since the last frame".
const TRANSPARENT_INDEX: u8 = 255;
/// Bits per channel of the look-up table.
const LUT_BITS: u32 = 5;

/// How the animation plays.
#[derive(Debug, Clone, PartialEq)]
pub struct GifOptions {
    /// Time each frame is shown (ms), rounded to GIF's 10 ms steps. Default 100.
    pub frame_delay_ms: u32,
    /// Time the last frame is held before the animation starts over (ms), so that the
    /// outcome can be read. Default 1000.
    pub last_frame_delay_ms: u32,
    /// Loop forever (true) or play once (false). Default true.
    pub loop_forever: bool,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions {
            frame_delay_ms: 100,
            last_frame_delay_ms: 1000,
            loop_forever: true,
        }
    }
}

impl GifOptions {
    pub fn validate(&self) -> Result<()> {
        let max_ms = u16::MAX as u32 * MS_PER_GIF_DELAY_UNIT;
        if !(MS_PER_GIF_DELAY_UNIT..=max_ms).contains(&self.frame_delay_ms) {
            return Err(invalid(
                "GifOptions",
                "frame_delay_ms",
                "10..=655350 ms",
                self.frame_delay_ms,
            ));
        }
        if !(MS_PER_GIF_DELAY_UNIT..=max_ms).contains(&self.last_frame_delay_ms) {
            return Err(invalid(
                "GifOptions",
                "last_frame_delay_ms",
                "10..=655350 ms",
                self.last_frame_delay_ms,
            ));
        }
        Ok(())
    }
}

fn delay_units(ms: u32) -> u16 {
    ((ms + MS_PER_GIF_DELAY_UNIT / 2) / MS_PER_GIF_DELAY_UNIT).clamp(1, u16::MAX as u32) as u16
}

/// The fixed 256-entry palette and its nearest-colour look-up.
#[derive(Debug, Clone)]
pub struct FixedPalette {
    colors: Vec<Rgba>,
    /// Colours that must come out exactly, as packed 0xRRGGBB, with their index.
    exact: Vec<(u32, u8)>,
    lut: Vec<u8>,
}

impl Default for FixedPalette {
    fn default() -> Self {
        Self::new()
    }
}

impl FixedPalette {
    pub fn new() -> FixedPalette {
        let mut colors = exact_frame_colors();
        let exact = colors
            .iter()
            .enumerate()
            .map(|(i, c)| (pack(c.r, c.g, c.b), i as u8))
            .collect();
        let level = |i: usize| (i * 255 / (CUBE_LEVELS - 1)) as u8;
        for r in 0..CUBE_LEVELS {
            for g in 0..CUBE_LEVELS {
                for b in 0..CUBE_LEVELS {
                    let c = Rgba::rgb(level(r), level(g), level(b));
                    if colors.len() < TRANSPARENT_INDEX as usize && !colors.contains(&c) {
                        colors.push(c);
                    }
                }
            }
        }
        let cells = 1usize << (3 * LUT_BITS);
        let shift = 8 - LUT_BITS;
        let mut lut = vec![0u8; cells];
        for (cell, entry) in lut.iter_mut().enumerate() {
            let channel = |k: u32| {
                ((((cell >> (k * LUT_BITS)) & ((1 << LUT_BITS) - 1)) << shift) | (1 << (shift - 1)))
                    as i32
            };
            let (r, g, b) = (channel(2), channel(1), channel(0));
            let mut best = (i32::MAX, 0u8);
            for (i, c) in colors.iter().enumerate() {
                let d = (c.r as i32 - r).pow(2) + (c.g as i32 - g).pow(2) + (c.b as i32 - b).pow(2);
                if d < best.0 {
                    best = (d, i as u8);
                }
            }
            *entry = best.1;
        }
        FixedPalette { colors, exact, lut }
    }

    pub fn colors(&self) -> &[Rgba] {
        &self.colors
    }

    /// `[r, g, b, ...]` as the GIF global colour table wants it, padded to 256 entries
    /// (the last one is the transparent slot).
    pub fn rgb_bytes(&self) -> Vec<u8> {
        let mut bytes: Vec<u8> = self.colors.iter().flat_map(|c| [c.r, c.g, c.b]).collect();
        bytes.resize(256 * 3, 0);
        bytes
    }

    /// Palette index for a colour: exact for the drawing's colours, nearest (within the
    /// look-up table's resolution) for the rest.
    #[inline]
    pub fn index_of(&self, r: u8, g: u8, b: u8) -> u8 {
        let key = pack(r, g, b);
        if let Some(&(_, i)) = self.exact.iter().find(|(k, _)| *k == key) {
            return i;
        }
        let shift = 8 - LUT_BITS;
        let cell = ((r as usize >> shift) << (2 * LUT_BITS))
            | ((g as usize >> shift) << LUT_BITS)
            | (b as usize >> shift);
        self.lut[cell]
    }

    /// Maps RGBA bytes (alpha ignored) to palette indices in `out`.
    pub fn quantize(&self, rgba: &[u8], out: &mut Vec<u8>) {
        out.clear();
        out.reserve(rgba.len() / 4);
        // Frames are mostly long runs of one colour: remember the last look-up.
        let mut last = (u32::MAX, 0u8);
        for px in rgba.chunks_exact(4) {
            let key = pack(px[0], px[1], px[2]);
            if key != last.0 {
                last = (key, self.index_of(px[0], px[1], px[2]));
            }
            out.push(last.1);
        }
    }
}

#[inline]
fn pack(r: u8, g: u8, b: u8) -> u32 {
    (r as u32) << 16 | (g as u32) << 8 | b as u32
}

/// A rectangle of the canvas (px).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct SubRect {
    left: u16,
    top: u16,
    width: u16,
    height: u16,
}

/// Builds an animated GIF frame by frame, in memory.
pub struct GifEncoder {
    encoder: gif::Encoder<Vec<u8>>,
    renderer: FrameRenderer,
    palette: FixedPalette,
    gif: GifOptions,
    width: u16,
    height: u16,
    current: Vec<u8>,
    previous: Vec<u8>,
    /// The last frame is written one push late, so that `finish` can give it the hold delay.
    pending: Option<(SubRect, bool)>,
    pending_pixels: Vec<u8>,
    frames: usize,
}

impl GifEncoder {
    /// An encoder for frames drawn with `opts`.
    pub fn new(opts: &RenderOptions, gif_opts: &GifOptions) -> Result<GifEncoder> {
        opts.validate()?;
        gif_opts.validate()?;
        let (width, height) = (opts.width_px as u16, opts.height_px as u16);
        let palette = FixedPalette::new();
        let mut encoder = gif::Encoder::new(Vec::new(), width, height, &palette.rgb_bytes())?;
        if gif_opts.loop_forever {
            encoder.set_repeat(gif::Repeat::Infinite)?;
        }
        Ok(GifEncoder {
            encoder,
            renderer: FrameRenderer::new(opts)?,
            palette,
            gif: gif_opts.clone(),
            width,
            height,
            current: Vec::new(),
            previous: Vec::new(),
            pending: None,
            pending_pixels: Vec::new(),
            frames: 0,
        })
    }

    /// Draws `scene` and appends it as the next frame.
    pub fn push_scene(&mut self, scene: &Scene) -> Result<()> {
        let pixmap = self.renderer.render(scene)?;
        // The frame is opaque, so its premultiplied bytes are straight RGBA.
        self.palette.quantize(pixmap.data(), &mut self.current);
        self.push_indexed()
    }

    /// Appends a frame given as RGBA bytes of the encoder's size (alpha ignored).
    pub fn push_rgba(&mut self, rgba: &[u8]) -> Result<()> {
        let expected = self.width as usize * self.height as usize * 4;
        if rgba.len() != expected {
            return Err(RenderError::FrameSize {
                width: self.width as u32,
                height: self.height as u32,
                expected,
                got: rgba.len(),
            });
        }
        self.palette.quantize(rgba, &mut self.current);
        self.push_indexed()
    }

    /// Frames appended so far.
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    fn push_indexed(&mut self) -> Result<()> {
        self.flush_pending(self.gif.frame_delay_ms)?;
        let rect = if self.frames == 0 {
            SubRect {
                left: 0,
                top: 0,
                width: self.width,
                height: self.height,
            }
        } else {
            // An unchanged frame still needs a (1 × 1) image to keep its time slot.
            changed_rect(&self.previous, &self.current, self.width, self.height).unwrap_or(
                SubRect {
                    left: 0,
                    top: 0,
                    width: 1,
                    height: 1,
                },
            )
        };
        self.pending_pixels.clear();
        let w = self.width as usize;
        let first = self.frames == 0;
        for row in rect.top as usize..(rect.top + rect.height) as usize {
            let start = row * w + rect.left as usize;
            let (now, before) = (
                &self.current[start..start + rect.width as usize],
                &self.previous.get(start..start + rect.width as usize),
            );
            match before {
                // Pixels that did not change become transparent: long runs of one index,
                // which LZW packs small and fast.
                Some(before) if !first => {
                    self.pending_pixels
                        .extend(now.iter().zip(before.iter()).map(|(&n, &b)| {
                            if n == b {
                                TRANSPARENT_INDEX
                            } else {
                                n
                            }
                        }))
                }
                _ => self.pending_pixels.extend_from_slice(now),
            }
        }
        self.pending = Some((rect, !first));
        std::mem::swap(&mut self.previous, &mut self.current);
        self.frames += 1;
        Ok(())
    }

    fn flush_pending(&mut self, delay_ms: u32) -> Result<()> {
        if let Some((rect, uses_transparency)) = self.pending.take() {
            let frame = gif::Frame {
                transparent: uses_transparency.then_some(TRANSPARENT_INDEX),
                delay: delay_units(delay_ms),
                dispose: gif::DisposalMethod::Keep,
                left: rect.left,
                top: rect.top,
                width: rect.width,
                height: rect.height,
                buffer: std::borrow::Cow::Borrowed(&self.pending_pixels),
                ..gif::Frame::default()
            };
            self.encoder.write_frame(&frame)?;
        }
        Ok(())
    }

    /// Ends the animation and returns the GIF bytes.
    pub fn finish(mut self) -> Result<Vec<u8>> {
        self.flush_pending(self.gif.last_frame_delay_ms)?;
        Ok(self.encoder.into_inner()?)
    }

    /// Ends the animation and writes it to `path` (atomically).
    pub fn finish_to_file(self, path: &Path) -> Result<()> {
        let bytes = self.finish()?;
        crate::atomic_write::write_atomic(path, &bytes)
    }
}

/// Bounding rectangle of the pixels that differ, or `None` when none does.
fn changed_rect(previous: &[u8], current: &[u8], width: u16, height: u16) -> Option<SubRect> {
    let w = width as usize;
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    for row in 0..height as usize {
        let (a, b) = (
            &previous[row * w..(row + 1) * w],
            &current[row * w..(row + 1) * w],
        );
        if a == b {
            continue;
        }
        let first = a.iter().zip(b).position(|(p, q)| p != q).unwrap_or(0);
        let last = w
            - 1
            - a.iter()
                .rev()
                .zip(b.iter().rev())
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(row);
        y1 = row;
    }
    (x0 != usize::MAX).then(|| SubRect {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
    })
}

/// Renders a whole episode to GIF bytes.
pub fn render_gif(
    scenes: &[Scene],
    opts: &RenderOptions,
    gif_opts: &GifOptions,
) -> Result<Vec<u8>> {
    let mut encoder = GifEncoder::new(opts, gif_opts)?;
    for scene in scenes {
        encoder.push_scene(scene)?;
    }
    encoder.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_is_full_and_exact_on_drawing_colours() {
        let p = FixedPalette::new();
        assert!(p.colors().len() <= TRANSPARENT_INDEX as usize);
        for (i, c) in exact_frame_colors().iter().enumerate() {
            assert_eq!(p.index_of(c.r, c.g, c.b) as usize, i);
        }
        // An in-between colour maps to something close.
        let c = p.colors()[p.index_of(120, 30, 200) as usize];
        let d = (c.r as i32 - 120).abs() + (c.g as i32 - 30).abs() + (c.b as i32 - 200).abs();
        assert!(d < 100, "{c:?}");
    }

    #[test]
    fn changed_rect_bounds_the_differences() {
        let a = vec![0u8; 12];
        let mut b = a.clone();
        assert_eq!(changed_rect(&a, &b, 4, 3), None);
        b[4 + 1] = 1;
        b[2 * 4 + 3] = 1;
        assert_eq!(
            changed_rect(&a, &b, 4, 3),
            Some(SubRect {
                left: 1,
                top: 1,
                width: 3,
                height: 2
            })
        );
    }

    #[test]
    fn delays_round_to_hundredths() {
        assert_eq!(delay_units(100), 10);
        assert_eq!(delay_units(66), 7);
        assert_eq!(delay_units(10), 1);
    }

    #[test]
    fn bad_gif_options_are_named() {
        let err = GifOptions {
            frame_delay_ms: 0,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(err.to_string().contains("frame_delay_ms"));
    }
}
