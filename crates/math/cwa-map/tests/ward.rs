//! The example ward map read from its files.

use cwa_map::{load_map, Cell};
use std::path::Path;

fn ward() -> cwa_map::LoadedMap {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/maps/ward.yaml");
    load_map(&p).unwrap()
}

#[test]
fn the_example_ward_has_its_door_where_its_yaml_says() {
    let m = ward();
    let g = &m.grid;
    assert_eq!((g.width(), g.height(), g.resolution_m()), (240, 160, 0.05));
    // The wall between corridor and room: y = 2.5…2.65 m, the door x = 5.6…6.4 m.
    let (_, j) = g.cell_containing([1.0, 2.575]).unwrap();
    let free: Vec<usize> = (0..g.width())
        .filter(|&i| g.cell(i, j) == Cell::Free)
        .collect();
    let width_m = free.len() as f64 * g.resolution_m();
    assert!((width_m - 0.8).abs() < 1e-9, "door {width_m} m");
    assert!((g.cell_centre_in_map(free[0], j)[0] - 5.625).abs() < 1e-9);
    // Bed and table occupied, the corridor and the room free.
    for (p, want) in [
        ([9.5, 5.45], Cell::Occupied),
        ([2.5, 5.9], Cell::Occupied),
        ([0.05, 4.0], Cell::Occupied),
        ([3.0, 1.2], Cell::Free),
        ([6.0, 4.0], Cell::Free),
    ] {
        let (i, j) = g.cell_containing(p).unwrap();
        assert_eq!(g.cell(i, j), want, "{p:?}");
    }
    // Walls, bed and table as a few rectangles, not thousands of cells.
    let n = g.occupied_rectangles().len();
    assert!(n < 20, "{n} rectangles");
}

#[test]
fn a_missing_image_is_named_and_a_bad_yaml_too() {
    let dir = std::env::temp_dir().join(format!("cwa-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_image_that_is_not_a_regular_file_is_refused_before_it_is_read() {
    let dir = std::env::temp_dir().join(format!("cwa-map-dev-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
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
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rectangles_stop_at_the_limit_asked() {
    let m = ward();
    let all = m.grid.occupied_rectangles();
    assert_eq!(
        m.grid.occupied_rectangles_at_most(all.len()),
        Ok(all.clone())
    );
    assert_eq!(m.grid.occupied_rectangles_at_most(3), Err(4));
}
