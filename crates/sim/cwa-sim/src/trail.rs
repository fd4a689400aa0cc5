//! A bounded trail of positions for plots: every point is offered, at most
//! `2 × cap` are kept, thinned evenly as the run grows.

/// Positions `(x_m, y_m)`, kept every `stride`-th; when the store reaches
/// twice its cap, every other point is dropped and the stride doubles. The
/// last position offered is always kept too.
#[derive(Debug, Clone, PartialEq)]
pub struct Trail {
    cap: usize,
    stride: u64,
    seen: u64,
    points: Vec<(f64, f64)>,
    last: Option<(f64, f64)>,
}

impl Trail {
    /// A trail that keeps between `cap` and `2 cap` points (`cap ≥ 1`).
    pub fn new(cap: usize) -> Self {
        let cap = cap.max(1);
        Self {
            cap,
            stride: 1,
            seen: 0,
            points: Vec::with_capacity(2 * cap),
            last: None,
        }
    }

    /// Offers one position.
    pub fn push(&mut self, x: f64, y: f64) {
        if self.seen % self.stride == 0 {
            if self.points.len() >= 2 * self.cap {
                let mut i = 0;
                self.points.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride *= 2;
            }
            if self.seen % self.stride == 0 {
                self.points.push((x, y));
            }
        }
        self.seen += 1;
        self.last = Some((x, y));
    }

    /// The kept points, in order, ending with the last one offered.
    pub fn points(&self) -> Vec<(f64, f64)> {
        let mut p = self.points.clone();
        if let Some(l) = self.last {
            if p.last() != Some(&l) {
                p.push(l);
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stays_bounded_and_even() {
        let mut t = Trail::new(100);
        for i in 0..1_000_000u64 {
            t.push(i as f64, 0.0);
        }
        let p = t.points();
        assert!(p.len() <= 201 && p.len() >= 100, "{}", p.len());
        assert_eq!(p[0], (0.0, 0.0));
        assert_eq!(*p.last().unwrap(), (999_999.0, 0.0));
        // Evenly spaced but for the last point.
        let gaps: Vec<f64> = p[..p.len() - 1]
            .windows(2)
            .map(|w| w[1].0 - w[0].0)
            .collect();
        assert!(gaps.iter().all(|&g| g == gaps[0]), "{:?}", &gaps[..5]);
    }
}
