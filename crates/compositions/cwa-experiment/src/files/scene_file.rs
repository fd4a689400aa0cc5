//! `scene.json`: what the analysis draws under the trajectories (the
//! guide path, the obstacles, the world's lines, the chair's footprint),
//! written by a run ([`crate::run::runner`]) and read by the figures
//! ([`crate::analysis::figures`]).

use crate::run::protocol::Protocol;
use serde::{Deserialize, Serialize};

/// The scene the analysis draws: the guide path (sampled every 5 cm), the
/// obstacles' outlines and the world's lines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneFile {
    /// Path points `[x, y]`, m.
    pub path: Vec<[f64; 2]>,
    /// Obstacle outlines, closed point lists, m.
    pub obstacles: Vec<Vec<[f64; 2]>>,
    /// Named lines `(name, from, to)`.
    pub lines: Vec<(String, [f64; 2], [f64; 2])>,
    /// The conditions in the protocol's order.
    pub conditions: Vec<String>,
    /// Trials per condition per subject.
    pub trials_per_condition: u32,
    /// The chair's footprint `[length_m, width_m, offset_m]` (drawn at
    /// each trial's last pose).
    #[serde(default)]
    pub footprint: Option<[f64; 3]>,
}

/// The scene of `protocol`.
pub fn scene(protocol: &Protocol) -> SceneFile {
    let sc = &protocol.scenario;
    let path = sc.path();
    let n = ((path.length_m() / 0.05).ceil() as usize).clamp(2, 20_000);
    SceneFile {
        path: (0..=n)
            .map(|i| {
                let p = path.position(path.length_m() * i as f64 / n as f64);
                [p.x, p.y]
            })
            .collect(),
        obstacles: sc.world().outlines().to_vec(),
        lines: sc
            .world()
            .lines()
            .map(|(n, a, b)| (n.to_string(), [a.x, a.y], [b.x, b.y]))
            .collect(),
        conditions: protocol
            .conditions()
            .iter()
            .map(|c| c.name.clone())
            .collect(),
        trials_per_condition: protocol.file.trials_per_condition,
        footprint: {
            let f = sc.footprint();
            Some([f.length_m, f.width_m, f.offset_m])
        },
    }
}
