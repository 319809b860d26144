//! [`GrayImage`]: the frame type of SPEC 7.2 ("From images"), shared by the renderer
//! (`image.rs`), the edge search (`edges.rs`) and its certificate (`edge_certificate.rs`).
//! A leaf of the ttc module: it imports no other ttc file.

use crate::{Error, Result};

/// A grayscale image, row-major, `data[i * width + j]` = pixel (row i, column j).
#[derive(Debug, Clone, PartialEq)]
pub struct GrayImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Intensities (nominally in [0, 1]).
    pub data: Vec<f64>,
}

impl GrayImage {
    /// An image from its row-major data (finite values).
    pub fn new(width: usize, height: usize, data: Vec<f64>) -> Result<Self> {
        if width < 2 || height < 2 || data.len() != width * height {
            return Err(Error::Dimension {
                what: "image",
                expected: format!("width x height = {} values, at least 2 x 2", width * height),
                got: format!("{}", data.len()),
            });
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "image" });
        }
        Ok(GrayImage {
            width,
            height,
            data,
        })
    }

    /// Bilinear sample at (x, y); `None` outside [0, width-1] x [0, height-1].
    pub fn sample(&self, x: f64, y: f64) -> Option<f64> {
        let (w, h) = (self.width as f64, self.height as f64);
        if !(x >= 0.0 && y >= 0.0 && x <= w - 1.0 && y <= h - 1.0) {
            return None;
        }
        let j = (x.floor() as usize).min(self.width - 2);
        let i = (y.floor() as usize).min(self.height - 2);
        let (fx, fy) = (x - j as f64, y - i as f64);
        let at = |i: usize, j: usize| self.data[i * self.width + j];
        let top = at(i, j) * (1.0 - fx) + at(i, j + 1) * fx;
        let bot = at(i + 1, j) * (1.0 - fx) + at(i + 1, j + 1) * fx;
        Some(top * (1.0 - fy) + bot * fy)
    }
}
