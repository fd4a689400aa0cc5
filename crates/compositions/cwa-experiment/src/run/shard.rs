//! A part of a run spread over machines (`--shard K/N`): which trials of
//! the plan it holds, and `shard.json`, which names it ([`crate::run::merge`]
//! joins the parts).

use crate::error::ExperimentError;
use serde::{Deserialize, Serialize};

/// One of `n` disjoint parts of a run (`--shard k/n`): the `k`-th
/// contiguous block of the plan, `[⌊(k−1)·T/n⌋, ⌊k·T/n⌋)` of its `T`
/// trials. Every trial keeps its own seed, so the parts together are the
/// whole run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which part, from 1.
    pub k: u32,
    /// Of how many.
    pub n: u32,
}

impl Shard {
    /// The whole run.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Parses `K/N` (1 ≤ K ≤ N ≤ 10 000).
    pub fn parse(text: &str) -> Result<Self, ExperimentError> {
        let bad = || ExperimentError::Parameter {
            name: "--shard".into(),
            message: format!("must be K/N with 1 ≤ K ≤ N ≤ 10000, got {text:?}"),
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u32, u32) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if !(1..=n).contains(&k) || n > 10_000 {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// The plan indices of this part among `total` trials.
    pub fn range(self, total: usize) -> std::ops::Range<usize> {
        let part = |i: u32| (i as usize * total) / self.n.max(1) as usize;
        part(self.k.saturating_sub(1))..part(self.k.min(self.n))
    }
}

/// The file naming a part of a sharded run.
pub const SHARD_JSON: &str = "shard.json";

/// `shard.json`: which part, of how many, its trials, whether it has traces.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ShardFile {
    pub(crate) k: u32,
    pub(crate) n: u32,
    pub(crate) trials: usize,
    pub(crate) traces: bool,
}

/// The text of `shard.json` for part `shard` of `trials` trials.
pub fn shard_json(shard: Shard, trials: usize, traces: bool) -> String {
    serde_json::to_string_pretty(&ShardFile {
        k: shard.k,
        n: shard.n,
        trials,
        traces,
    })
    .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_plan_into_contiguous_disjoint_blocks() {
        for total in [0usize, 1, 7, 20, 101] {
            for n in 1..=9u32 {
                let mut next = 0;
                for k in 1..=n {
                    let r = Shard { k, n }.range(total);
                    assert_eq!(r.start, next, "{k}/{n} of {total}");
                    next = r.end;
                }
                assert_eq!(next, total, "n = {n}");
            }
        }
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", "1/10001"] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--shard"), "{bad}: {e}");
        }
    }
}
