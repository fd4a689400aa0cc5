//! Fig. 4.3: the nonlinear EPC's steady restoring force against distance.

use crate::comparison::{Claim, Comparison, Figure, Setting, Table};
use crate::error::CompareError;
use crate::figures::Series;
use crate::runner::{f, nonlinear_preset};
use cwa_control::epc::nonlinear_restoring;
use cwa_control::preset;
use cwa_path::Vec2;

/// Eq. (4.8) in steady state (`y' = 0`): `F = (F_m − T)(1 − e^{−δy}) + T`.
pub fn steady_restoring(y: f64, f_m: f64, t: f64, delta: f64) -> f64 {
    (f_m - t) * (1.0 - (-delta * y).exp()) + t
}

/// The samples taken on `[0, y_max]` are `N + 1`.
const N: usize = 1000;

/// The restoring law's parameters in a setting.
struct ForceLaw {
    /// The asymptote `F_m`.
    f_m: f64,
    /// The threshold `T`.
    t: f64,
    /// The decay `δ` per unit of distance.
    delta: f64,
    /// Below `ts` the vector law is linear.
    ts: f64,
    /// The largest distance shown.
    y_max: f64,
    /// The unit of distance.
    unit: &'static str,
}

impl ForceLaw {
    /// Fig. 4.3's own parameters (thesis), or the `chair-nonlinear` preset's.
    fn of(setting: Setting) -> Self {
        match setting {
            Setting::Thesis => Self {
                f_m: 10.0,
                t: 1.0,
                delta: 1.0,
                ts: preset("thesis-nonlinear").map_or(0.25, |p| p.epc.nonlinear.ts_m),
                y_max: 10.0,
                unit: "units",
            },
            Setting::Chair => {
                let p = preset(nonlinear_preset(setting)).map(|p| p.epc).ok();
                Self {
                    f_m: p.map_or(0.8, |p| p.nonlinear.f_m),
                    t: p.map_or(0.1, |p| p.nonlinear.threshold),
                    delta: p.map_or(1.0, |p| p.nonlinear.decay_per_m),
                    ts: p.map_or(0.04, |p| p.nonlinear.ts_m),
                    y_max: 10.0,
                    unit: "m",
                }
            }
        }
    }

    /// Eq. 4.8 at distance `y`.
    fn scalar(&self, y: f64) -> f64 {
        steady_restoring(y, self.f_m, self.t, self.delta)
    }

    /// The magnitude of the vector law (eqs. 4.11–4.12) at `l`.
    fn vector(&self, l: Vec2) -> f64 {
        nonlinear_restoring(l, self.f_m, self.t, self.delta, self.ts).norm()
    }
}

/// The claims on the sampled curves: `F(0) = T`, monotonic, approaching
/// `F_m`, and the vector law 0 at 0 and continuous at `ts`.
fn claims(law: &ForceLaw, scalar: &[(f64, f64)], vector: &[(f64, f64)]) -> Vec<Claim> {
    let ForceLaw {
        f_m, t, ts, y_max, ..
    } = *law;
    let unit = law.unit;
    let monotonic =
        scalar.windows(2).all(|w| w[1].1 > w[0].1) && vector.windows(2).all(|w| w[1].1 >= w[0].1);
    let at_end = scalar[N].1;
    let cont = (law.vector(Vec2::new(ts * (1.0 - 1e-9), 0.0))
        - law.vector(Vec2::new(ts * (1.0 + 1e-9), 0.0)))
    .abs();
    vec![
        Claim {
            text: "The steady restoring force starts at the threshold T (eq. 4.8)".into(),
            holds: (scalar[0].1 - t).abs() < 1e-12,
            evidence: format!("F(0) = {}, T = {t}", f(scalar[0].1, 6)),
        },
        Claim {
            text: "It increases monotonically with the distance".into(),
            holds: monotonic,
            evidence: format!(
                "{} samples on [0, {y_max}] {unit}, eq. 4.8 and eqs. 4.11–4.12",
                N + 1
            ),
        },
        Claim {
            text: "It approaches F_m asymptotically".into(),
            holds: at_end < f_m && (f_m - at_end) / f_m < 1e-3,
            evidence: format!(
                "F({y_max}) = {}, F_m = {f_m}, gap {}",
                f(at_end, 5),
                f(f_m - at_end, 5)
            ),
        },
        Claim {
            text: "The vector form (4.11–4.12) is 0 at l = 0 and continuous at ‖l‖ = ts".into(),
            holds: vector[0].1 == 0.0 && cont < 1e-6,
            evidence: format!("|F(0)| = {}, jump at ts = {ts}: {cont:.1e}", vector[0].1),
        },
    ]
}

/// Both laws at a few distances.
fn table(law: &ForceLaw) -> Table {
    let rows = [0.0, law.ts, 0.5, 1.0, 2.0, 4.0, law.y_max]
        .iter()
        .map(|&y| {
            vec![
                f(y, 2),
                f(law.scalar(y), 4),
                f(law.vector(Vec2::new(y, 0.0)), 4),
            ]
        })
        .collect();
    Table {
        caption: format!("Restoring force against distance ({})", law.unit),
        header: ["distance", "eq. 4.8", "eqs. 4.11–4.12"]
            .map(String::from)
            .to_vec(),
        rows,
    }
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let law = ForceLaw::of(setting);
    let ForceLaw {
        f_m,
        t,
        delta,
        ts,
        unit,
        ..
    } = law;
    let ys: Vec<f64> = (0..=N).map(|i| law.y_max * i as f64 / N as f64).collect();
    let scalar: Vec<(f64, f64)> = ys.iter().map(|&y| (y, law.scalar(y))).collect();
    let vector: Vec<(f64, f64)> = ys
        .iter()
        .map(|&y| (y, law.vector(Vec2::new(0.0, y))))
        .collect();
    let claims = claims(&law, &scalar, &vector);
    let series: Vec<Series> = vec![
        ("eq. 4.8".into(), scalar),
        ("eqs. 4.11-4.12".into(), vector),
    ];
    Ok(Comparison {
        name: "fig4-3".into(),
        setting,
        title: "Fig. 4.3: steady restoring force vs distance".into(),
        reconstruction: format!(
            "Fig. 4.3's parameters are given: F_m = {f_m}, T = {t}; the decay δ = {delta} per {unit} (thesis note 3). Shown are the scalar steady law of eq. 4.8 (F(0) = T) and the magnitude of the vector law of eqs. 4.11–4.12 used by the controller, which is linear below ts = {ts} {unit} so that it is continuous at 0."
        ),
        claims,
        tables: vec![table(&law)],
        figures: vec![Figure {
            file: format!("fig4-3-{}.png", setting.as_str()),
            title: format!("Steady restoring force, F_m = {f_m}, T = {t} ({})", setting.as_str()),
            x_label: format!("distance from the path ({unit})"),
            y_label: "restoring force".into(),
            series,
            equal_aspect: false,
        }],
        how: "Eq. 4.8 is evaluated on its own (a closed form) beside the controller's vector law on 1001 points of [0, 10]: F(0) = T to 1e-12, strictly increasing, within 0.1 % of F_m (below it) at the end, and the vector law's jump across ts below 1e-6.".into(),
        audit: Vec::new(),
    })
}
