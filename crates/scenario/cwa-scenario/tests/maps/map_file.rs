//! A map read from its files (`cwa_scenario::map_file`): the same cells as
//! built from their contents, and every file that cannot be read named.

use cwa_scenario::map_file::load_map;
use std::path::Path;

#[test]
fn the_example_ward_read_from_its_files_is_the_one_built_from_their_bytes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/maps");
    let m = load_map(&dir.join("ward.yaml")).unwrap();
    let built = cwa_map::Map::from_yaml_and_image(
        include_str!("../../../../../examples/maps/ward.yaml"),
        "ward.yaml",
        include_bytes!("../../../../../examples/maps/ward.pgm"),
        "ward.pgm",
    )
    .unwrap();
    assert_eq!((m.meta, m.grid), (built.meta, built.grid));
    assert_eq!(m.image_path, dir.join("ward.pgm"));
}

#[test]
fn a_missing_image_is_named_and_a_bad_yaml_too() {
    let dir_guard = tempfile::Builder::new()
        .prefix("cwa-map-")
        .tempdir()
        .unwrap();
    let dir = dir_guard.path().to_path_buf();
    let y = dir.join("m.yaml");
    std::fs::write(
        &y,
        "image: nowhere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    let e = load_map(&y).unwrap_err().to_string();
    assert!(e.contains("nowhere.pgm"), "{e}");
    std::fs::write(&y, "image: [1, 2]\n").unwrap();
    let e = load_map(&y).unwrap_err().to_string();
    assert!(e.contains("m.yaml"), "{e}");
}

#[test]
fn an_image_that_is_not_a_regular_file_is_refused_before_it_is_read() {
    let dir_guard = tempfile::Builder::new()
        .prefix("cwa-map-dev-")
        .tempdir()
        .unwrap();
    let dir = dir_guard.path().to_path_buf();
    let y = dir.join("m.yaml");
    // A device would be read for ever, a directory cannot be.
    for image in ["/dev/zero", "."] {
        std::fs::write(
            &y,
            format!("image: {image}\nresolution: 0.05\norigin: [0, 0, 0]\n"),
        )
        .unwrap();
        let e = load_map(&y).unwrap_err().to_string();
        assert!(e.contains("is not a regular file"), "{image}: {e}");
    }
}
