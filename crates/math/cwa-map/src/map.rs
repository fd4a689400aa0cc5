//! A map built from its files' contents. The files themselves are read
//! above the maths floor (`cwa_scenario::map_file`): this crate has no I/O.

use crate::error::MapError;
use crate::grid::OccupancyGrid;
use crate::image_cells::grid_from_image;
use crate::meta::MapMeta;

/// A map: its YAML's fields and the cells its image makes.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// The YAML's fields.
    pub meta: MapMeta,
    /// The cells.
    pub grid: OccupancyGrid,
}

impl Map {
    /// Builds the map from its YAML's text (`yaml_name` in messages) and
    /// the bytes of the image that YAML names (PGM or PNG, `image_name` in
    /// messages), both read by the caller. Every error names its file and,
    /// for the YAML, the field.
    pub fn from_yaml_and_image(
        yaml: &str,
        yaml_name: &str,
        image: &[u8],
        image_name: &str,
    ) -> Result<Self, MapError> {
        let meta = MapMeta::from_yaml(yaml, yaml_name)?;
        let grid = grid_from_image(&meta, image, image_name)?;
        Ok(Self { meta, grid })
    }
}
