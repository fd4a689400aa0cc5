//! `GET /map.png`: the scenario's occupancy map as a greyscale PNG for
//! the page to draw under everything else, encoded once when the server
//! starts. Free cells are white, occupied cells black, unknown cells grey
//! ([`shade`]); the image's rows run from the grid's last row to its first,
//! so that y points up on the page as in the map frame (the image's
//! top-left pixel is cell `(0, height − 1)`).

use crate::{error, WebState};
use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use cwa_map::{Cell, OccupancyGrid};
use serde_json::{json, Value};

/// A free cell's shade.
pub const FREE_SHADE: u8 = 255;
/// An occupied cell's shade.
pub const OCCUPIED_SHADE: u8 = 0;
/// An unknown cell's shade.
pub const UNKNOWN_SHADE: u8 = 128;

/// The shade of a cell: white free, black occupied, grey unknown.
pub fn shade(cell: Cell) -> u8 {
    match cell {
        Cell::Free => FREE_SHADE,
        Cell::Occupied => OCCUPIED_SHADE,
        Cell::Unknown => UNKNOWN_SHADE,
    }
}

/// The grid's pixels, top row first: pixel `(u, v)` is cell
/// `(u, height − 1 − v)`.
pub fn pixels(grid: &OccupancyGrid) -> Vec<u8> {
    let (w, h) = (grid.width(), grid.height());
    let mut out = Vec::with_capacity(w * h);
    for v in 0..h {
        let j = h - 1 - v;
        out.extend((0..w).map(|i| shade(grid.cell(i, j))));
    }
    out
}

/// The grid as an 8-bit greyscale PNG ([`pixels`]).
pub fn encode_png(grid: &OccupancyGrid) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    {
        let w = u32::try_from(grid.width()).unwrap_or(u32::MAX);
        let h = u32::try_from(grid.height()).unwrap_or(u32::MAX);
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&pixels(grid))?;
        writer.finish()?;
    }
    Ok(bytes)
}

/// Where the map lies, for `/scene`: cell `(0, 0)`'s lower-left corner
/// and the grid's rotation (`origin`, map frame, m and rad), the cell's
/// side (m), the size in cells, and the image's address.
pub fn map_json(grid: &OccupancyGrid) -> Value {
    let o = grid.origin();
    json!({
        "origin": { "x_m": o.x_m, "y_m": o.y_m, "yaw_rad": o.yaw_rad },
        "resolution_m": grid.resolution_m(),
        "width": grid.width(),
        "height": grid.height(),
        "image": "/map.png",
    })
}

/// `GET /map.png`: the cached image, or 409 when the scenario has no map
/// (500 if it could not be encoded, with why).
pub async fn get_map_png(State(st): State<WebState>) -> Response {
    match st.map_png.as_ref() {
        Some(Ok(bytes)) => ([(header::CONTENT_TYPE, "image/png")], bytes.clone()).into_response(),
        Some(Err(why)) => error(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the map could not be encoded as PNG: {why}"),
            None,
        ),
        None => error(StatusCode::CONFLICT, "the scenario has no map", None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cwa_map::MapOrigin;

    fn grid() -> OccupancyGrid {
        // 3 × 2: row 0 (y = 0) free, occupied, unknown; row 1 all free
        // but cell (2, 1) at 64 (still free) and (0, 1) at 65 (occupied).
        OccupancyGrid::new(
            3,
            2,
            0.1,
            MapOrigin {
                x_m: 1.0,
                y_m: 2.0,
                yaw_rad: 0.5,
            },
            vec![0, 100, -1, 65, 0, 64],
        )
        .unwrap()
    }

    #[test]
    fn rows_are_flipped_and_cells_shaded_by_what_they_hold() {
        // The top image row is the grid's last row.
        assert_eq!(pixels(&grid()), vec![0, 255, 255, 255, 0, 128]);
    }

    #[test]
    fn the_png_decodes_to_the_same_pixels() {
        let bytes = encode_png(&grid()).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (3, 2));
        assert_eq!(info.color_type, png::ColorType::Grayscale);
        assert_eq!(&buf[..info.buffer_size()], &[0, 255, 255, 255, 0, 128]);
    }

    #[test]
    fn the_scene_tells_where_the_map_lies() {
        let v = map_json(&grid());
        assert_eq!(v["origin"]["x_m"], 1.0);
        assert_eq!(v["origin"]["yaw_rad"], 0.5);
        assert_eq!(v["resolution_m"], 0.1);
        assert_eq!(
            (v["width"].as_u64(), v["height"].as_u64()),
            (Some(3), Some(2))
        );
    }
}
