//! Backing along a curved path from an offset converges (Fig. 3.27, thesis note 7).

use crate::common::*;
use cwa_path::builder::PathBuilder;

#[test]
fn backing_along_a_curved_path_from_an_offset_converges() {
    let path = PathBuilder::new()
        .straight(3.0)
        .left_turn(6.0, 1.2)
        .right_turn(5.0, 1.0)
        .straight(6.0)
        .build()
        .unwrap();
    let l = path.length_m();
    for preset in ["chair", "thesis-ch3", "thesis-h2"] {
        // The literal thesis-h2 law (P = 100, D = 14.2) is linear only for
        // offsets below about D/P ≈ 0.14: further out it asks for
        // |l'| = (P/D)|l| > 1, i.e. to drive square to the path, and swings
        // into the singular region. Test it inside that domain.
        let scale = if preset == "thesis-h2" { 0.1 } else { 1.0 };
        for (off, dth) in [(0.6, 0.0), (-0.6, 0.2), (0.3, -0.3)] {
            let off = off * scale;
            let start = pose_on(&path, l - 0.5, off, dth);
            let r = run_const(&path, start, preset, -10.0, 0.0, 30.0);
            let rows = &r.trace.rows;
            let what = format!("{preset} off={off} dθ={dth}");
            assert!(
                rows.iter().all(|r| r.v_mps <= 0.0),
                "{what}: only backwards"
            );
            assert_eq!(r.summary.singular_steps, 0, "{what}");
            // The heading is kept: the chair never turns round.
            assert!(rows.iter().all(|r| r.delta_theta_rad.abs() < 1.2), "{what}");
            let s_drop = rows[0].s_d_m - rows.last().unwrap().s_d_m;
            assert!(
                s_drop > 12.0,
                "{what}: moved back along the path by {s_drop}"
            );
            let tail = &rows[rows.len() * 3 / 4..];
            let worst = tail
                .iter()
                .map(|r| r.lateral_error_m.abs())
                .fold(0.0, f64::max);
            assert!(
                worst < 0.01,
                "{what}: converged, last-quarter error {worst}"
            );
        }
    }
}
