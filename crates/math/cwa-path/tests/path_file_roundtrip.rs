//! Path files lose nothing: every coordinate survives text bit for bit.

use cwa_path::{PathFile, PathFormat};
use proptest::prelude::*;

proptest! {
    #[test]
    fn any_coordinates_round_trip_exactly(points in prop::collection::vec((-1e4f64..1e4, -1e4f64..1e4), 2..40)) {
        let file = PathFile { name: Some("p".into()), control_points: points.iter().map(|&(x, y)| [x, y]).collect() };
        for f in [PathFormat::Toml, PathFormat::Json] {
            let back = PathFile::parse(&file.to_text(f).unwrap(), f).unwrap();
            for (a, b) in back.control_points.iter().zip(&file.control_points) {
                prop_assert_eq!(a[0].to_bits(), b[0].to_bits());
                prop_assert_eq!(a[1].to_bits(), b[1].to_bits());
            }
        }
    }
}
