//! 200 seeded maps of two rooms joined by a door (0.70…1.2 m wide) in a
//! 0.15 m wall, the 0.65 m chair starting in one and ending in the other.
//!
//! Every path returned meets the bounds when checked independently every
//! 1 cm. Refusals are compared with a brute-force search over the cells
//! where a disc fits: the chair's rectangle holds the disc of its
//! half-width round its centre, so where a disc of half-width + margin
//! fits nowhere in the door, no footprint does, and a path there would be
//! wrong. The rooms are large and the door is approached head on, so the
//! door is the only narrow place and a door the disc passes with room to
//! spare (the search's slack and half a cell: the search keeps the margin
//! plus `search_slack_m`) is one the chair passes straight: there the
//! planner must not refuse with "no way found". Between the two (a door
//! within the slack of the bound) a refusal is allowed and counted.

mod independent;

use cwa_map::{Cell, MapOrigin, OccupancyGrid};
use cwa_plan::{plan, PlanError, PlanParams, PlanPose};
use cwa_world::Footprint;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

const R: f64 = 0.05;
const W: usize = 200; // 10 m
const H: usize = 90; // 4.5 m
const WALL_X: (f64, f64) = (4.9, 5.05);

fn rooms(door_lo: f64, door_hi: f64) -> OccupancyGrid {
    let mut data = vec![0i8; W * H];
    for j in 0..H {
        for i in 0..W {
            let (x, y) = ((i as f64 + 0.5) * R, (j as f64 + 0.5) * R);
            let outer = i < 2 || j < 2 || i >= W - 2 || j >= H - 2;
            let wall = x > WALL_X.0 && x < WALL_X.1 && !(y > door_lo && y < door_hi);
            if outer || wall {
                data[j * W + i] = 100;
            }
        }
    }
    let o = MapOrigin {
        x_m: 0.0,
        y_m: 0.0,
        yaw_rad: 0.0,
    };
    OccupancyGrid::new(W, H, R, o, data).unwrap()
}

/// Whether a disc of `radius` at cell centres connects `a` to `b`
/// (4-connected BFS; a centre is free when its distance to every
/// blocked cell's square is at least the radius).
fn disc_way(g: &OccupancyGrid, a: [f64; 2], b: [f64; 2], radius: f64) -> bool {
    let reach = (radius / R).ceil() as i64 + 1;
    let fits = |i: i64, j: i64| {
        let (cx, cy) = ((i as f64 + 0.5) * R, (j as f64 + 0.5) * R);
        for jj in j - reach..=j + reach {
            for ii in i - reach..=i + reach {
                let blocked = ii < 0
                    || jj < 0
                    || ii >= W as i64
                    || jj >= H as i64
                    || g.cell(ii as usize, jj as usize) != Cell::Free;
                if !blocked {
                    continue;
                }
                let (x0, y0) = (ii as f64 * R, jj as f64 * R);
                let dx = (x0 - cx).max(cx - x0 - R).max(0.0);
                let dy = (y0 - cy).max(cy - y0 - R).max(0.0);
                if dx.hypot(dy) < radius {
                    return false;
                }
            }
        }
        true
    };
    let cell = |p: [f64; 2]| ((p[0] / R) as i64, (p[1] / R) as i64);
    let (s, t) = (cell(a), cell(b));
    let mut seen = vec![false; W * H];
    let mut q = VecDeque::from([s]);
    if !fits(s.0, s.1) {
        return false;
    }
    seen[s.1 as usize * W + s.0 as usize] = true;
    while let Some((i, j)) = q.pop_front() {
        if (i, j) == t {
            return true;
        }
        for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            let (ni, nj) = (i + di, j + dj);
            if ni < 0 || nj < 0 || ni >= W as i64 || nj >= H as i64 {
                continue;
            }
            let k = nj as usize * W + ni as usize;
            if !seen[k] && fits(ni, nj) {
                seen[k] = true;
                q.push_back((ni, nj));
            }
        }
    }
    false
}

#[test]
#[allow(
    clippy::disallowed_methods,
    reason = "the test prints how long the plans took; planning itself reads no clock"
)]
fn random_rooms_paths_meet_their_bounds_and_refusals_are_right() {
    let fp = Footprint::default();
    let params = PlanParams {
        max_expansions: 2_000_000,
        ..PlanParams::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(20_240_611);
    let (mut planned, mut no_way, mut within_slack) = (0, 0, 0);
    let t = std::time::Instant::now();
    for map in 0..200 {
        let width = rng.random_range(0.70..1.2);
        let centre = rng.random_range(1.4..3.1);
        let g = rooms(centre - width / 2.0, centre + width / 2.0);
        let start = PlanPose::from_deg(
            rng.random_range(1.0..1.6),
            centre + rng.random_range(-0.5..0.5),
            rng.random_range(-30.0..30.0),
        );
        let goal = PlanPose::from_deg(
            rng.random_range(8.0..8.8),
            centre + rng.random_range(-0.5..0.5),
            rng.random_range(-30.0..30.0),
        );
        let ends = [[start.x_m, start.y_m], [goal.x_m, goal.y_m]];
        let half = 0.5 * fp.width_m + params.margin_m;
        let disc = disc_way(&g, ends[0], ends[1], half);
        let roomy = disc_way(&g, ends[0], ends[1], half + params.search_slack_m + R / 2.0);
        match plan(&g, &fp, &start, &goal, &params) {
            Ok(p) => {
                planned += 1;
                assert!(
                    disc,
                    "map {map}: a path where no disc fits (door {width:.3} m)"
                );
                let f = independent::check(&g, &p.path, fp.length_m, fp.width_m, fp.offset_m);
                assert!(
                    f.min_clearance_m >= params.margin_m - 1e-9,
                    "map {map}: {f:?}"
                );
                assert!(
                    f.max_kappa_per_m <= params.kappa_max_per_m + 0.01,
                    "map {map}: {f:?}"
                );
            }
            Err(PlanError::NoWayThrough { .. }) => {
                no_way += 1;
                assert!(!roomy, "map {map}: no way found refused a door of {width:.3} m the disc passes with room");
                if disc {
                    within_slack += 1;
                }
            }
            Err(e) => panic!("map {map} (door {width:.3} m): {e}"),
        }
    }
    eprintln!(
        "{planned} planned, {no_way} no way found ({within_slack} within the slack), {:?}",
        t.elapsed()
    );
    assert!(planned > 120, "{planned} planned");
}
