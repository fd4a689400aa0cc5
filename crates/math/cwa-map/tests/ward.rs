//! The example ward map built from its files' contents (compiled in: the
//! maths floor reads no file; `cwa_scenario::map_file` reads them).

use cwa_map::{Cell, Map};

fn ward() -> Map {
    Map::from_yaml_and_image(
        include_str!("../../../../examples/maps/ward.yaml"),
        "ward.yaml",
        include_bytes!("../../../../examples/maps/ward.pgm"),
        "ward.pgm",
    )
    .unwrap()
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
fn rectangles_stop_at_the_limit_asked() {
    let m = ward();
    let all = m.grid.occupied_rectangles();
    assert_eq!(
        m.grid.occupied_rectangles_at_most(all.len()),
        Ok(all.clone())
    );
    assert_eq!(m.grid.occupied_rectangles_at_most(3), Err(4));
}
