//! An image's pixels as cells (Nav2's map server's reading).

use crate::error::MapError;
use crate::grid::{MapOrigin, OccupancyGrid, MAX_CELLS};
use crate::meta::MapMeta;
use image::io::{Limits, Reader as ImageReader};
use image::ImageFormat;
use std::io::Cursor;

/// The widest (and tallest) image read, pixels.
pub const MAX_SIDE_PX: u32 = 8192;

/// Decodes a PGM (P2/P5) or PNG image (`bytes`, named `image_name` in
/// messages) into the grid `meta` describes: each pixel's shade is the mean
/// of its colour channels, its value [`MapMeta::occupancy_of`]; the image's
/// top row is the grid's last row (the image is drawn with y up).
pub fn grid_from_image(
    meta: &MapMeta,
    bytes: &[u8],
    image_name: &str,
) -> Result<OccupancyGrid, MapError> {
    let bad = |m: String| MapError::Image {
        path: image_name.into(),
        message: m,
    };
    let guess = || {
        ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| bad(e.to_string()))
    };
    let mut reader = guess()?;
    match reader.format() {
        Some(ImageFormat::Pnm | ImageFormat::Png) => {}
        Some(f) => return Err(bad(format!("{f:?} images are not read: use PGM or PNG"))),
        None => return Err(bad("is neither a PGM nor a PNG image".into())),
    }
    // The size from the header first, so that a too large image is named
    // as such.
    let (w_px, h_px) = guess()?.into_dimensions().map_err(|e| bad(e.to_string()))?;
    if w_px > MAX_SIDE_PX || h_px > MAX_SIDE_PX {
        return Err(bad(format!(
            "is {w_px} × {h_px} pixels, more than {MAX_SIDE_PX} a side"
        )));
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE_PX);
    limits.max_image_height = Some(MAX_SIDE_PX);
    limits.max_alloc = Some((MAX_CELLS as u64) * 8);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| bad(e.to_string()))?;
    let rgba = img.to_rgba8();
    let (w, h) = (rgba.width() as usize, rgba.height() as usize);
    let mut data = vec![-1i8; w * h];
    for (x, y, p) in rgba.enumerate_pixels() {
        let [r, g, b, a] = p.0;
        let shade = ((u16::from(r) + u16::from(g) + u16::from(b)) / 3) as u8;
        let j = h - 1 - y as usize;
        data[j * w + x as usize] = meta.occupancy_of(shade, a);
    }
    let origin = MapOrigin {
        x_m: meta.origin[0],
        y_m: meta.origin[1],
        yaw_rad: meta.origin[2],
    };
    OccupancyGrid::new(w, h, meta.resolution, origin, data).map_err(|e| bad(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Cell;

    fn pgm(w: usize, h: usize, px: &[u8]) -> Vec<u8> {
        let mut b = format!("P5\n{w} {h}\n255\n").into_bytes();
        b.extend_from_slice(px);
        b
    }

    #[test]
    fn a_pgm_is_read_bottom_row_first() {
        let meta = MapMeta::new("m.pgm", 0.05, [0.0, 0.0, 0.0]);
        // Top row: black, white; bottom row: grey, white.
        let g = grid_from_image(&meta, &pgm(2, 2, &[0, 254, 205, 254]), "m.pgm").unwrap();
        assert_eq!(g.cell(0, 1), Cell::Occupied);
        assert_eq!(g.cell(1, 1), Cell::Free);
        assert_eq!(g.cell(0, 0), Cell::Unknown);
        assert_eq!(g.data(), &[-1, 0, 100, 0]);
    }

    #[test]
    fn an_ascii_pgm_is_read_too() {
        let meta = MapMeta::new("m.pgm", 0.05, [0.0, 0.0, 0.0]);
        let g = grid_from_image(&meta, b"P2\n3 1\n255\n0 255 0\n", "m.pgm").unwrap();
        assert_eq!(g.data(), &[100, 0, 100]);
    }

    #[test]
    fn what_is_not_a_map_image_is_refused_by_name() {
        let meta = MapMeta::new("m.pgm", 0.05, [0.0, 0.0, 0.0]);
        for (bytes, says) in [
            (b"hello".to_vec(), "neither"),
            (pgm(4, 4, &[0; 3]), "m.pgm"),
            (
                format!("P5\n{} 1\n255\n", MAX_SIDE_PX + 1).into_bytes(),
                "m.pgm",
            ),
            (b"GIF89a".to_vec(), "Gif"),
        ] {
            let e = grid_from_image(&meta, &bytes, "m.pgm")
                .unwrap_err()
                .to_string();
            assert!(e.contains(says), "{says}: {e}");
        }
    }
}
