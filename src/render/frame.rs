//! One RGB frame: `height` rows of `width` pixels, top row first, 3 bytes a pixel.

/// An RGB frame.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGB bytes, `3 * width * height` of them.
    pub rgb: Vec<u8>,
}

impl Frame {
    /// A black frame of the given size.
    pub fn new(width: u32, height: u32) -> Frame {
        Frame { width, height, rgb: vec![0; 3 * width as usize * height as usize] }
    }

    /// Resizes to `width` x `height`, keeping the buffer's capacity (so a video's frames
    /// reuse one allocation).
    pub(crate) fn resize(&mut self, width: u32, height: u32) {
        self.width = width;
        self.height = height;
        self.rgb.resize(3 * width as usize * height as usize, 0);
    }

    /// The (r, g, b) of pixel (x, y), y counted from the top.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}
