//! Every way into the live system, tried as an attacker would, from
//! loopback: without the token, from a foreign page, through a rebound
//! name, by flooding, by trickling, by never reading, by going silent, by
//! planting files and by crafting them. Each test asserts the refusal and
//! that the chair did not move (or stopped, within its bound).
//!
//! One file an idea: origins and rebound names (`origins`), the token
//! (`tokens`), what listens where (`loopback`), TLS (`tls`), the caps on
//! clients (`caps`), the deadlines for slow clients (`deadlines`), the seat
//! kept without driving (`seat`), planted and crafted files (`files`),
//! sizes beyond their bounds (`bounds`), the planner (`planner`) and a
//! degraded link (`degraded`).

mod bounds;
mod caps;
mod deadlines;
mod degraded;
mod files;
mod loopback;
mod origins;
mod planner;
mod seat;
mod tls;
mod tokens;

use crate::support;

/// A test's own folder, `cwa-hostile-NAME-…` (see [`support::Scratch`]).
fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("hostile", name)
}

/// `cwa serve` for 120 s with `extra` flags, in a folder of its own.
fn serve(name: &str, extra: &[&str]) -> (support::Served, support::Scratch) {
    support::serve_in("hostile", name, 120.0, extra)
}
