//! A map read from its files: the YAML and the image it names, each
//! bounded in size, built into cells by [`cwa_map`] (which has no I/O).

use cwa_map::{grid_from_image, MapError, MapMeta, OccupancyGrid};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest map YAML read, bytes.
const MAX_YAML_BYTES: u64 = 64 * 1024;
/// The largest image file read, bytes.
const MAX_IMAGE_BYTES: u64 = 256 * 1024 * 1024;

/// A map read from its files.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedMap {
    /// The YAML's fields.
    pub meta: MapMeta,
    /// The cells.
    pub grid: OccupancyGrid,
    /// The YAML file.
    pub yaml_path: PathBuf,
    /// The image file (the YAML's `image`, relative to the YAML's directory).
    pub image_path: PathBuf,
}

fn read_bounded(path: &Path, max: u64) -> Result<Vec<u8>, MapError> {
    let bad = |m: String| MapError::File {
        path: path.display().to_string(),
        message: m,
    };
    // A device, a FIFO or a directory is refused before it is opened: it
    // could be read for ever or block for ever.
    let meta = std::fs::metadata(path).map_err(|e| bad(e.to_string()))?;
    if !meta.is_file() {
        return Err(bad("is not a regular file".into()));
    }
    if meta.len() > max {
        return Err(bad(format!(
            "{} bytes is more than the {max} read",
            meta.len()
        )));
    }
    // Read at most max + 1 bytes, in case the file grew meanwhile.
    let mut out = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(max + 1).read_to_end(&mut out))
        .map_err(|e| bad(e.to_string()))?;
    if out.len() as u64 > max {
        return Err(bad(format!("is more than the {max} bytes read")));
    }
    Ok(out)
}

/// Reads a `map_server` map: the YAML at `yaml_path` and the image it
/// names (PGM or PNG, relative to the YAML's directory unless absolute).
/// Every error names the file and, for the YAML, the field.
pub fn load_map(yaml_path: &Path) -> Result<LoadedMap, MapError> {
    let name = yaml_path.display().to_string();
    let bytes = read_bounded(yaml_path, MAX_YAML_BYTES)?;
    let text = String::from_utf8(bytes).map_err(|_| MapError::File {
        path: name.clone(),
        message: "is not UTF-8 text".into(),
    })?;
    let meta = MapMeta::from_yaml(&text, &name)?;
    let image_path = yaml_path
        .parent()
        .unwrap_or(Path::new("."))
        .join(&meta.image);
    let image = read_bounded(&image_path, MAX_IMAGE_BYTES)?;
    let grid = grid_from_image(&meta, &image, &image_path.display().to_string())?;
    Ok(LoadedMap {
        meta,
        grid,
        yaml_path: yaml_path.to_path_buf(),
        image_path,
    })
}
