//! The search: a hybrid A* over (x, y, heading) in the spirit of Nav2's
//! Smac planner (Dolgov et al. 2010; Macenski et al. 2024).
//!
//! States are continuous poses, deduplicated by (cell, heading bin).
//! Motion primitives, forward only: a left and a right arc of radius
//! `ρ` turning by a whole number of heading bins, and a straight of the
//! same length (at least a cell's diagonal), so that every child leaves
//! its parent's cell. Cost: arc length, arcs 3 % dearer (fewer turns), an arc
//! the other way straight after one 5 cm dearer (no wiggles for the fit
//! to overshoot).
//! Heuristic: the larger of the grid distance over the cells where the
//! chair's inscribed disc plus the margin fits ([`GridHeuristic`]) and the
//! Dubins length to the goal pose, both lower bounds of the cost to go.
//! Analytic expansion: from time to time (more often nearer the goal) the
//! Dubins curve to the goal is tried; if its footprint keeps the distance
//! every 4 cm, the search ends with it.

use crate::distance_field::DistanceField;
use crate::dubins::{step, Dubins, Seg};
use crate::grid_heuristic::GridHeuristic;
use crate::pose::{wrap, PlanPose};
use crate::probe::Probe;
use foldhash::fast::FixedState;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Extra cost of an arc over a straight, a fraction of its length.
const TURN_PENALTY: f64 = 0.03;
/// Extra cost of turning the other way straight after an arc, m.
const SWITCH_PENALTY_M: f64 = 0.05;
/// Spacing of the checks along an analytic expansion, m.
const ANALYTIC_STEP_M: f64 = 0.04;
/// Spacing of the poses handed to the fit, m.
pub(crate) const TRACE_STEP_M: f64 = 0.02;

/// What the search is asked.
pub(crate) struct Search<'a> {
    pub(crate) field: &'a DistanceField,
    pub(crate) heuristic: &'a GridHeuristic,
    pub(crate) probe: &'a Probe,
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) start: PlanPose,
    pub(crate) goal: PlanPose,
    pub(crate) radius_m: f64,
    pub(crate) heading_bins: usize,
    pub(crate) max_expansions: usize,
}

/// What it found.
pub(crate) enum Found {
    /// Poses every ≤ [`TRACE_STEP_M`] from the start to the goal (grid frame).
    Path(Vec<PlanPose>, usize),
    /// Every reachable state expanded.
    NoWay(usize),
    /// The budget ran out.
    Budget(usize),
}

#[derive(Clone, Copy)]
struct Node {
    pose: PlanPose,
    g: f64,
    parent: u32,
    prim: u8,
}

/// The search's memory. The states met, by (cell, heading bin): the best
/// cost so far and whether expanded. A map of those met, not an array of
/// every state, so that memory follows the search (≤ 4 entries an
/// expansion), not the map's size times the heading bins. (foldhash's
/// fixed-seed hasher: several times faster than the standard one on these
/// integer keys, and the same on every run.) The nodes made, and the open
/// ones by `g + h`.
struct Open {
    met: HashMap<usize, (f32, bool), FixedState>,
    nodes: Vec<Node>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
}

/// The nodes can no longer be numbered by a `u32`.
struct Full;

/// One motion primitive: kind and length in units of ρ.
#[derive(Clone, Copy)]
struct Prim {
    seg: Seg,
    len: f64,
}

impl Search<'_> {
    fn state(&self, p: &PlanPose) -> Option<usize> {
        let r = self.field.resolution_m();
        let (fi, fj) = (p.x_m / r, p.y_m / r);
        if !(fi >= 0.0 && fj >= 0.0 && fi < self.width as f64 && fj < self.height as f64) {
            return None;
        }
        let n = self.heading_bins;
        let bin = (p.yaw_rad.rem_euclid(std::f64::consts::TAU) / (std::f64::consts::TAU / n as f64))
            .round() as usize
            % n;
        Some(((fj as usize) * self.width + fi as usize) * n + bin)
    }

    fn h(&self, p: &PlanPose) -> f64 {
        let hg = self.heuristic.at([p.x_m, p.y_m]);
        if !hg.is_finite() {
            return f64::INFINITY;
        }
        hg.max(crate::dubins::dubins_length_m(p, &self.goal, self.radius_m))
    }

    fn prims(&self) -> [Prim; 3] {
        let bin = std::f64::consts::TAU / self.heading_bins as f64;
        let r = self.field.resolution_m();
        // Arcs turn m bins, m the least that leaves the cell.
        let m = ((r * std::f64::consts::SQRT_2) / (self.radius_m * bin))
            .ceil()
            .max(1.0);
        let arc = m * bin;
        [
            Prim {
                seg: Seg::S,
                len: arc,
            },
            Prim {
                seg: Seg::L,
                len: arc,
            },
            Prim {
                seg: Seg::R,
                len: arc,
            },
        ]
    }

    /// The Dubins curve from `p` to the goal, if its footprint keeps the
    /// distance.
    fn analytic(&self, p: &PlanPose) -> Option<Dubins> {
        let d = Dubins::shortest(p, &self.goal, self.radius_m)?;
        let len = d.length_m();
        let n = (len / ANALYTIC_STEP_M).ceil().max(1.0) as usize;
        (1..=n)
            .all(|k| {
                self.probe
                    .clear(self.field, &d.at(len * k as f64 / n as f64))
            })
            .then_some(d)
    }

    /// Runs the search.
    pub(crate) fn run(&self) -> Found {
        let prims = self.prims();
        let Some(mut open) = self.open_at_start() else {
            return Found::NoWay(0);
        };
        let mut expansions = 0usize;
        let mut since_try = usize::MAX / 2;
        while let Some(Reverse((_, idx))) = open.heap.pop() {
            let node = open.nodes[idx as usize];
            let Some(st) = self.state(&node.pose) else {
                continue;
            };
            let e = open.met.entry(st).or_insert((f32::INFINITY, false));
            if e.1 {
                continue;
            }
            e.1 = true;
            expansions += 1;
            if expansions > self.max_expansions {
                return Found::Budget(expansions - 1);
            }
            since_try += 1;
            let near = (node.pose.x_m - self.goal.x_m).hypot(node.pose.y_m - self.goal.y_m);
            if since_try as f64 >= near / 0.25 {
                since_try = 0;
                if let Some(d) = self.analytic(&node.pose) {
                    return Found::Path(self.trace(&open.nodes, idx, &prims, &d), expansions);
                }
            }
            for (k, pr) in prims.iter().enumerate() {
                if self.open_child(&mut open, &node, idx, k, pr).is_err() {
                    return Found::Budget(expansions);
                }
            }
        }
        Found::NoWay(expansions)
    }

    /// The search's memory with the start in it; `None` when the start is
    /// off the map or cannot reach the goal.
    fn open_at_start(&self) -> Option<Open> {
        let h0 = self.h(&self.start);
        let s0 = self.state(&self.start)?;
        if !h0.is_finite() {
            return None;
        }
        let mut open = Open {
            met: HashMap::with_capacity_and_hasher(
                4 * self.max_expansions.min(1 << 16),
                FixedState::default(),
            ),
            nodes: Vec::new(),
            heap: BinaryHeap::new(),
        };
        open.nodes.push(Node {
            pose: self.start,
            g: 0.0,
            parent: u32::MAX,
            prim: u8::MAX,
        });
        open.met.insert(s0, (0.0, false));
        open.heap.push(Reverse((h0.to_bits(), 0)));
        Some(open)
    }

    /// Opens the child of `node` (number `idx`) along primitive `k`
    /// (`pr`), unless its state is closed, already reached for less, or
    /// its footprint does not keep the distance; `Err` once the nodes can
    /// no longer be numbered.
    fn open_child(
        &self,
        open: &mut Open,
        node: &Node,
        idx: u32,
        k: usize,
        pr: &Prim,
    ) -> Result<(), Full> {
        let mid = step(&node.pose, pr.seg, 0.5 * pr.len, self.radius_m);
        let end = step(&node.pose, pr.seg, pr.len, self.radius_m);
        let end = PlanPose {
            yaw_rad: wrap(end.yaw_rad),
            ..end
        };
        let Some(cs) = self.state(&end) else {
            return Ok(());
        };
        let (best_g, closed) = open.met.get(&cs).copied().unwrap_or((f32::INFINITY, false));
        if closed {
            return Ok(());
        }
        let g = node.g + self.cost(node, pr);
        if g as f32 >= best_g {
            return Ok(());
        }
        if !(self.probe.clear(self.field, &mid) && self.probe.clear(self.field, &end)) {
            return Ok(());
        }
        let hc = self.h(&end);
        if !hc.is_finite() {
            return Ok(());
        }
        open.met.insert(cs, (g as f32, false));
        let ci = u32::try_from(open.nodes.len()).map_err(|_| Full)?;
        open.nodes.push(Node {
            pose: end,
            g,
            parent: idx,
            prim: k as u8,
        });
        open.heap.push(Reverse(((g + hc).to_bits(), ci)));
        Ok(())
    }

    /// The cost of primitive `pr` after `node`: its length, arcs
    /// [`TURN_PENALTY`] dearer, a wiggle [`SWITCH_PENALTY_M`] more.
    fn cost(&self, node: &Node, pr: &Prim) -> f64 {
        let mut cost = pr.len
            * self.radius_m
            * if pr.seg == Seg::S {
                1.0
            } else {
                1.0 + TURN_PENALTY
            };
        // A left arc straight after a right one (or back) is a wiggle.
        let flip = (pr.seg == Seg::L && node.prim == 2) || (pr.seg == Seg::R && node.prim == 1);
        if flip {
            cost += SWITCH_PENALTY_M;
        }
        cost
    }

    /// The poses from the start to node `idx`, then along `tail`.
    fn trace(&self, nodes: &[Node], idx: u32, prims: &[Prim; 3], tail: &Dubins) -> Vec<PlanPose> {
        let mut chain = Vec::new();
        let mut k = idx;
        while k != u32::MAX {
            chain.push(k);
            k = nodes[k as usize].parent;
        }
        chain.reverse();
        let mut out = vec![nodes[chain[0] as usize].pose];
        let mut push_along = |len_m: f64, at: &dyn Fn(f64) -> PlanPose| {
            let n = (len_m / TRACE_STEP_M).ceil().max(1.0) as usize;
            for m in 1..=n {
                out.push(at(len_m * m as f64 / n as f64));
            }
        };
        for w in chain.windows(2) {
            let from = nodes[w[0] as usize].pose;
            let pr = prims[nodes[w[1] as usize].prim as usize];
            let rho = self.radius_m;
            push_along(pr.len * rho, &|s| step(&from, pr.seg, s / rho, rho));
        }
        let len = tail.length_m();
        if len > 0.0 {
            push_along(len, &|s| tail.at(s));
        }
        out
    }
}
