//! The broad phase: a bounding-volume hierarchy over the obstacles' boxes,
//! so that a query asks only the obstacles near it (see docs/WORLD.md).
//!
//! A binary tree of axis-aligned boxes built once with [`World::new`]
//! (median split along the longer side, at most [`LEAF_SIZE`] obstacles a
//! leaf, `O(n log n)`), walked without heap memory: a fixed stack of
//! [`STACK_DEPTH`] entries, enough because the median split keeps the
//! depth at most `⌈log₂ n⌉ + 1 ≤ 33` for `n < 2³²` obstacles.
//!
//! Why a tree of our own and not parry's `Bvh`: the traced results must be
//! those of asking every obstacle in index order, ties included. parry's
//! best-first `find_best` keeps the first of equal costs *in tree order*
//! and prunes a node whose bound equals the best (so of two obstacles both
//! touching the chair, `nearest` could change). And not a uniform grid: a
//! ward holds 20 m walls beside 5 cm map cells, so no one cell size suits
//! both; the tree adapts to both.
//!
//! Every box is widened by [`MARGIN_M`] so that rounding in parry's shape
//! queries can never put a hit or a nearest point outside it: the bounds
//! below are true lower bounds of what parry computes.
//!
//! [`World::new`]: crate::World::new

use arrayvec::ArrayVec;
use cwa_path::Vec2;
use parry2d_f64::math::Pose;
use parry2d_f64::shape::Shape;

/// Obstacles in one leaf at most.
pub const LEAF_SIZE: usize = 4;
/// Entries of the traversal stack (twice the deepest possible tree).
pub const STACK_DEPTH: usize = 72;
/// Widening of every box, m (absolute, plus 1e-9 of the coordinate).
pub const MARGIN_M: f64 = 1e-6;

/// An axis-aligned box `[lo, hi]`, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb2 {
    /// Lower corner.
    pub lo: Vec2,
    /// Upper corner.
    pub hi: Vec2,
}

impl Aabb2 {
    /// The box of `shape` at `pose`, widened by [`MARGIN_M`] plus 1e-9 of
    /// the largest coordinate (rounding in parry's queries).
    pub fn of_shape(shape: &dyn Shape, pose: &Pose) -> Self {
        let b = shape.compute_aabb(pose);
        let (lo, hi) = (Vec2::new(b.mins.x, b.mins.y), Vec2::new(b.maxs.x, b.maxs.y));
        let scale = lo.abs().max().max(hi.abs().max());
        let m = MARGIN_M + 1e-9 * scale;
        Self {
            lo: lo.add_scalar(-m),
            hi: hi.add_scalar(m),
        }
    }

    /// The square of half side `half_m` about `centre`.
    pub fn around(centre: Vec2, half_m: f64) -> Self {
        Self {
            lo: centre.add_scalar(-half_m),
            hi: centre.add_scalar(half_m),
        }
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Self) -> Self {
        Self {
            lo: self.lo.inf(&other.lo),
            hi: self.hi.sup(&other.hi),
        }
    }

    /// Whether the boxes come within `reach_m` of each other along both
    /// axes (implied by a gap of at most `reach_m`; cheaper to ask).
    pub fn within(&self, other: &Self, reach_m: f64) -> bool {
        self.lo.x - reach_m <= other.hi.x
            && other.lo.x <= self.hi.x + reach_m
            && self.lo.y - reach_m <= other.hi.y
            && other.lo.y <= self.hi.y + reach_m
    }

    /// Whether the two closed boxes share a point.
    pub fn intersects(&self, other: &Self) -> bool {
        self.lo.x <= other.hi.x
            && other.lo.x <= self.hi.x
            && self.lo.y <= other.hi.y
            && other.lo.y <= self.hi.y
    }

    /// The distance between the two boxes, m: `|(d_x, d_y)|` with
    /// `d = max(0, lo_b − hi_a, lo_a − hi_b)` per axis (0 when they
    /// overlap). A lower bound of the distance between anything inside them.
    pub fn gap(&self, other: &Self) -> f64 {
        let dx = (other.lo.x - self.hi.x)
            .max(self.lo.x - other.hi.x)
            .max(0.0);
        let dy = (other.lo.y - self.hi.y)
            .max(self.lo.y - other.hi.y)
            .max(0.0);
        (dx * dx + dy * dy).sqrt()
    }

    /// Where the ray `origin + t·dir` enters the box, `t ∈ [0, max_m]`
    /// (0 from inside), by the slab method; `None` if it misses within
    /// `max_m`. An axis the ray runs parallel to bounds nothing but the
    /// origin's side.
    pub fn ray_entry(&self, origin: Vec2, dir: Vec2, max_m: f64) -> Option<f64> {
        let (mut t0, mut t1) = (0.0f64, max_m);
        for a in 0..2 {
            if dir[a] == 0.0 {
                if origin[a] < self.lo[a] || origin[a] > self.hi[a] {
                    return None;
                }
            } else {
                let inv = 1.0 / dir[a];
                let (ta, tb) = (
                    (self.lo[a] - origin[a]) * inv,
                    (self.hi[a] - origin[a]) * inv,
                );
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
                if t0 > t1 {
                    return None;
                }
            }
        }
        Some(t0)
    }
}

/// A node: a leaf holds `items[first..first + count]`; an inner node
/// (`count == 0`) has its children at `first` and `first + 1`.
#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: Aabb2,
    first: u32,
    count: u32,
}

/// The tree over the obstacles' boxes (indices as in `World::obstacles`).
#[derive(Debug, Clone, Default)]
pub struct BroadPhase {
    nodes: Vec<Node>,
    items: Vec<u32>,
    boxes: Vec<Aabb2>,
}

/// A fixed stack of (node, lower bound) for the walks, on the call's
/// stack frame and never initialised ahead (a query in a small world costs
/// no more than its few entries; a zeroed array of [`STACK_DEPTH`] entries
/// was filled and copied on every query).
struct Stack {
    entries: ArrayVec<(u32, f64), STACK_DEPTH>,
}

impl Stack {
    fn new() -> Self {
        Self {
            entries: ArrayVec::new(),
        }
    }
    fn push(&mut self, node: u32, bound: f64) {
        // The depth bound above keeps the stack below STACK_DEPTH.
        let _ = self.entries.try_push((node, bound));
    }
    fn pop(&mut self) -> Option<(u32, f64)> {
        self.entries.pop()
    }
}

impl BroadPhase {
    /// Builds the tree over `boxes` (obstacle `i` has box `boxes[i]`).
    pub fn new(boxes: Vec<Aabb2>) -> Self {
        let mut bp = Self {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 2),
            items: (0..boxes.len() as u32).collect(),
            boxes,
        };
        if !bp.boxes.is_empty() {
            bp.nodes.push(Node {
                bounds: bp.boxes[0],
                first: 0,
                count: 0,
            });
            bp.split(0, 0, bp.items.len());
        }
        bp
    }

    /// Makes node `node` hold `items[start..end]`, splitting at the median
    /// of the box centres along the longer side of their bounds.
    fn split(&mut self, node: usize, start: usize, end: usize) {
        let bounds = self.items[start..end]
            .iter()
            .map(|&i| self.boxes[i as usize])
            .reduce(|a, b| a.union(&b))
            .unwrap_or(self.boxes[self.items[start] as usize]);
        if end - start <= LEAF_SIZE {
            self.nodes[node] = Node {
                bounds,
                first: start as u32,
                count: (end - start) as u32,
            };
            return;
        }
        let axis = usize::from(bounds.hi.y - bounds.lo.y > bounds.hi.x - bounds.lo.x);
        let mid = start + (end - start) / 2;
        let boxes = &self.boxes;
        let centre = |i: &u32| boxes[*i as usize].lo[axis] + boxes[*i as usize].hi[axis];
        self.items[start..end]
            .select_nth_unstable_by(mid - start, |a, b| centre(a).total_cmp(&centre(b)));
        let first = self.nodes.len();
        let placeholder = self.nodes[node];
        self.nodes.push(placeholder);
        self.nodes.push(placeholder);
        self.nodes[node] = Node {
            bounds,
            first: first as u32,
            count: 0,
        };
        self.split(first, start, mid);
        self.split(first + 1, mid, end);
    }

    /// Obstacle `i`'s widened box.
    pub fn bounds_of(&self, i: usize) -> Option<&Aabb2> {
        self.boxes.get(i)
    }

    /// The first hit along the ray `origin + t·dir`, `t ≤ max_m`: the
    /// least `hit(i)` over the obstacles whose box the ray enters before
    /// the best so far (nearer boxes first). `hit` must return a time no
    /// earlier than where the ray enters obstacle `i`'s box.
    pub fn ray(
        &self,
        origin: Vec2,
        dir: Vec2,
        max_m: f64,
        mut hit: impl FnMut(usize) -> Option<f64>,
    ) -> Option<f64> {
        let mut best: Option<f64> = None;
        let root = self
            .nodes
            .first()
            .map(|n| n.bounds.ray_entry(origin, dir, max_m));
        let Some(Some(t_root)) = root else {
            return None;
        };
        let mut stack = Stack::new();
        stack.push(0, t_root);
        while let Some((n, t_in)) = stack.pop() {
            let reach = best.unwrap_or(max_m);
            if t_in > reach {
                continue;
            }
            let node = self.nodes[n as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for &i in &self.items[first..first + node.count as usize] {
                    let reach = best.unwrap_or(max_m);
                    if self.boxes[i as usize]
                        .ray_entry(origin, dir, reach)
                        .is_some()
                    {
                        if let Some(t) = hit(i as usize) {
                            best = Some(best.map_or(t, |b| b.min(t)));
                        }
                    }
                }
                continue;
            }
            let (a, b) = (node.first, node.first + 1);
            let ta = self.nodes[a as usize].bounds.ray_entry(origin, dir, reach);
            let tb = self.nodes[b as usize].bounds.ray_entry(origin, dir, reach);
            // Push the farther first so the nearer is walked first.
            match (ta, tb) {
                (Some(x), Some(y)) if x <= y => {
                    stack.push(b, y);
                    stack.push(a, x);
                }
                (Some(x), Some(y)) => {
                    stack.push(a, x);
                    stack.push(b, y);
                }
                (Some(x), None) => stack.push(a, x),
                (None, Some(y)) => stack.push(b, y),
                (None, None) => {}
            }
        }
        best
    }

    /// The least `distance(i, best)` over all obstacles and the least
    /// index reaching it (as a scan in index order keeping the first strict
    /// minimum), `(+∞, None)` for none. Nodes and obstacles whose box lies
    /// farther from `query` than the best so far are skipped (equal is
    /// still asked, for the index). `distance(i, best)` must be at least
    /// the gap between `query` and obstacle `i`'s box, and may answer +∞
    /// for an obstacle it can tell lies farther than `best`.
    pub fn nearest(
        &self,
        query: &Aabb2,
        mut distance: impl FnMut(usize, f64) -> f64,
    ) -> (f64, Option<usize>) {
        let (mut best, mut best_i) = (f64::INFINITY, None::<usize>);
        let Some(root) = self.nodes.first() else {
            return (best, best_i);
        };
        let mut stack = Stack::new();
        stack.push(0, root.bounds.gap(query));
        while let Some((n, lb)) = stack.pop() {
            if lb > best {
                continue;
            }
            let node = self.nodes[n as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for &i in &self.items[first..first + node.count as usize] {
                    let i = i as usize;
                    if self.boxes[i].gap(query) > best {
                        continue;
                    }
                    let d = distance(i, best);
                    if d < best || (d == best && best_i.is_some_and(|b| i < b)) {
                        (best, best_i) = (d, Some(i));
                    }
                }
                continue;
            }
            let (a, b) = (node.first, node.first + 1);
            let ga = self.nodes[a as usize].bounds.gap(query);
            let gb = self.nodes[b as usize].bounds.gap(query);
            if ga <= gb {
                stack.push(b, gb);
                stack.push(a, ga);
            } else {
                stack.push(a, ga);
                stack.push(b, gb);
            }
        }
        (best, best_i)
    }

    /// Whether `within(i)` holds for some obstacle whose box comes within
    /// `reach_m` of `query` along both axes (the others, farther than
    /// `reach_m`, are not asked).
    pub fn any_near(
        &self,
        query: &Aabb2,
        reach_m: f64,
        mut within: impl FnMut(usize) -> bool,
    ) -> bool {
        let mut stack = Stack::new();
        match self.nodes.first() {
            Some(root) if root.bounds.within(query, reach_m) => stack.push(0, 0.0),
            _ => return false,
        }
        while let Some((n, _)) = stack.pop() {
            let node = self.nodes[n as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for &i in &self.items[first..first + node.count as usize] {
                    let i = i as usize;
                    if self.boxes[i].within(query, reach_m) && within(i) {
                        return true;
                    }
                }
                continue;
            }
            for c in [node.first + 1, node.first] {
                if self.nodes[c as usize].bounds.within(query, reach_m) {
                    stack.push(c, 0.0);
                }
            }
        }
        false
    }

    /// Replaces `out` with the obstacles whose box meets `query`, in
    /// ascending index order (allocates only if `out` must grow).
    pub fn overlapping(&self, query: &Aabb2, out: &mut Vec<u32>) {
        out.clear();
        let mut stack = Stack::new();
        if !self.nodes.is_empty() {
            stack.push(0, 0.0);
        }
        while let Some((n, _)) = stack.pop() {
            let node = self.nodes[n as usize];
            if !node.bounds.intersects(query) {
                continue;
            }
            if node.count > 0 {
                let first = node.first as usize;
                out.extend(
                    self.items[first..first + node.count as usize]
                        .iter()
                        .filter(|&&i| self.boxes[i as usize].intersects(query)),
                );
            } else {
                stack.push(node.first + 1, 0.0);
                stack.push(node.first, 0.0);
            }
        }
        out.sort_unstable();
    }

    /// An upper bound of how many obstacle boxes any one square of half
    /// side `radius_m` (so any disc of that radius) can meet: the boxes
    /// counted on a grid of cells of side `radius_m` (the square meets at
    /// most a 3 × 3 block of them), the fullest block's count, plus every
    /// box spanning more than 64 cells counted everywhere. Allocates (for
    /// validation, not for the hot path).
    pub fn most_within(&self, radius_m: f64) -> usize {
        let side = radius_m.max(1e-3);
        let cell = |x: f64| (x / side).floor() as i64;
        let mut everywhere = 0usize;
        let mut counts: std::collections::HashMap<(i64, i64), usize> = Default::default();
        for b in &self.boxes {
            let (x0, x1, y0, y1) = (cell(b.lo.x), cell(b.hi.x), cell(b.lo.y), cell(b.hi.y));
            if (x1 - x0 + 1).saturating_mul(y1 - y0 + 1) > 64 {
                everywhere += 1;
                continue;
            }
            for x in x0..=x1 {
                for y in y0..=y1 {
                    *counts.entry((x, y)).or_default() += 1;
                }
            }
        }
        let at = |x: i64, y: i64| counts.get(&(x, y)).copied().unwrap_or(0);
        let block = |x: i64, y: i64| -> usize {
            (0..3)
                .flat_map(|a| (0..3).map(move |b| (a, b)))
                .map(|(a, b)| at(x + a, y + b))
                .sum()
        };
        // Every block holding an occupied cell, by its lower corner.
        let fullest = counts
            .keys()
            .flat_map(|&(x, y)| (0..3).flat_map(move |a| (0..3).map(move |b| (x - a, y - b))))
            .map(|(x, y)| block(x, y))
            .max()
            .unwrap_or(0);
        (everywhere + fullest).min(self.boxes.len())
    }
}
