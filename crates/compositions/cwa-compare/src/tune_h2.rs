//! `cwa tune h2`: H2-optimal EPC gains (section 4.2), their report, the
//! preset file that carries them, and the sweep of ε.

use crate::{draw_figure, CompareError, Figure};
use cwa_control::presets::CHAIR_LAMBDA0;
use cwa_control::tuning::{chair_epsilon, epc_h2, EpcH2};
use cwa_scenario::{preset_file_text, ControllerSection};
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};

/// What `cwa tune h2` was asked for (its flags, in SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct H2Request {
    /// The perturbation ε of eq. 4.3, in (0, 1e6).
    pub epsilon: f64,
    /// Pick ε from the chair's limits instead.
    pub for_chair: bool,
    /// The chair's largest speed, m/s.
    pub v_max_mps: f64,
    /// The chair's largest turn rate, rad/s.
    pub omega_max_radps: f64,
    /// The offset whose return may ask for the sharpest turn, m.
    pub l_ref_m: f64,
    /// The steady offset of a full push the written preset keeps (sets β), m.
    pub l_max_m: f64,
    /// Sweep ε from 0.1 to 0.001 instead.
    pub sweep: bool,
    /// The preset file to write, if any.
    pub write: Option<PathBuf>,
    /// The sweep's output directory.
    pub out: PathBuf,
}

fn matrix(said: &mut Vec<String>, name: &str, m: &DMatrix<f64>) {
    said.push(format!("{name} ="));
    for i in 0..m.nrows() {
        // Entries that round to zero print as 0.0000, not −0.0000.
        let row: Vec<String> = (0..m.ncols())
            .map(|j| m[(i, j)])
            .map(|v| if v.abs() < 5e-5 { 0.0 } else { v })
            .map(|v| format!("{v:>10.4}"))
            .collect();
        said.push(format!("  [{} ]", row.join("")));
    }
}

fn report(said: &mut Vec<String>, h: &EpcH2) {
    matrix(said, "P̃", &h.p_tilde);
    matrix(said, "F̃", &h.f_tilde);
    said.push(format!(
        "PD gains: P = {:.3} I, D = {:.3} I  (F̃ = (−P, −D), eq. 4.5)",
        h.p, h.d
    ));
    said.push(format!(
        "closed-loop H2 norm ‖T_zw‖₂ = {:.6} (z = l), {:.6} (z̃ of eq. 4.3)",
        h.h2_norm, h.h2_norm_extended
    ));
    said.push(format!(
        "damping ratio ζ = {:.4}; Riccati relative residual {:.1e}",
        h.damping_ratio, h.residual
    ));
}

/// Refuses options that are not finite positive numbers, naming the flag.
fn check_options(o: &H2Request) -> Result<(), CompareError> {
    for (flag, v) in [
        ("--epsilon", o.epsilon),
        ("--v-max", o.v_max_mps),
        ("--omega-max", o.omega_max_radps),
        ("--l-ref", o.l_ref_m),
        ("--l-max", o.l_max_m),
    ] {
        if !(v.is_finite() && v > 0.0 && v < 1e6) {
            return Err(CompareError::Flag {
                flag,
                message: format!("must be a finite number in (0, 1e6), got {v}"),
            });
        }
    }
    Ok(())
}

/// H2-optimal EPC gains (section 4.2, eqs. 4.3–4.5) for `o`: at ε, or at
/// the ε the chair's limits ask for (`for_chair`); optionally written as a
/// controller preset file (checked to load first); or, with `sweep`, ε
/// from 0.1 to 0.001 with a PNG of gain against H2 norm in `o.out`.
/// Returns the lines to print.
pub fn tune_h2(o: &H2Request) -> Result<Vec<String>, CompareError> {
    check_options(o)?;
    if o.sweep {
        return sweep(&o.out);
    }
    let mut said = Vec::new();
    let tuning = |source| CompareError::Tuning { source };
    let (epsilon, base) = if o.for_chair {
        let eps = chair_epsilon(o.v_max_mps, o.omega_max_radps, o.l_ref_m).map_err(tuning)?;
        said.push(format!(
            "--for-chair: κ_max = ω_max/v_max = {:.3} /m; returning from l_ref = {} m may ask for at most κ_max, so p = κ_max/l_ref = {:.4} /m² and ε = 1/√(p² − 1) = {eps:.6}",
            o.omega_max_radps / o.v_max_mps,
            o.l_ref_m,
            o.omega_max_radps / o.v_max_mps / o.l_ref_m
        ));
        (eps, "chair")
    } else {
        (o.epsilon, "thesis-h2")
    };
    let h = epc_h2(epsilon).map_err(tuning)?;
    said.push(format!("H2-optimal EPC gains (section 4.2), ε = {epsilon}"));
    report(&mut said, &h);
    let (p, d) = if o.for_chair {
        // The chair runs at λ ≈ 0.5 near the path, where u = −(1 − λ)(P l + D l').
        let (p, d) = (h.p / (1.0 - CHAIR_LAMBDA0), h.d / (1.0 - CHAIR_LAMBDA0));
        said.push(format!("chair preset gains (designed at λ₀ = {CHAIR_LAMBDA0}, so (1 − λ₀)P, (1 − λ₀)D are the H2 gains): P = {p:.4} /m², D = {d:.4} /m"));
        (p, d)
    } else {
        (h.p, h.d)
    };
    if let Some(file) = &o.write {
        let mut c = ControllerSection {
            preset: base.into(),
            ..ControllerSection::default()
        };
        let mut gains = toml::Table::new();
        gains.insert("p".into(), toml::Value::Float(p));
        gains.insert("d".into(), toml::Value::Float(d));
        c.overrides
            .insert("gains".into(), toml::Value::Table(gains));
        if o.for_chair {
            let mut elastic = toml::Table::new();
            elastic.insert("beta".into(), toml::Value::Float(p * o.l_max_m / 10.0));
            c.overrides
                .insert("elastic".into(), toml::Value::Table(elastic));
        }
        // Refuse to write a preset that would not load.
        let base_params = cwa_control::preset(base)
            .map_err(|source| CompareError::Preset {
                comparison: "tune h2",
                source,
            })?
            .epc;
        let refused = |source| CompareError::Scenario {
            run: "the preset to write".into(),
            source,
        };
        cwa_scenario::controller_table::apply_overrides(
            &base_params,
            &c.overrides,
            "the preset to write",
        )
        .map_err(refused)?;
        let comment = if o.for_chair {
            format!("H2-optimal EPC gains for a chair (cwa tune h2 --for-chair): v_max = {} m/s, omega_max = {} rad/s, l_ref = {} m, eps = {epsilon}; beta keeps l_max = {} m.\nSet the same limits in the scenario's [chair] table.", o.v_max_mps, o.omega_max_radps, o.l_ref_m, o.l_max_m)
        } else {
            format!("H2-optimal EPC gains (cwa tune h2), eps = {epsilon}: P = p*I, D = d*I (section 4.2).")
        };
        let text = preset_file_text(&comment, &c).map_err(refused)?;
        cwa_scenario::files::write_atomic(file, text.as_bytes()).map_err(|source| {
            CompareError::Write {
                path: file.clone(),
                source,
            }
        })?;
        said.push(format!(
            "wrote {}; use it in a scenario with [controller] preset = \"{}\"",
            file.display(),
            file.display()
        ));
    }
    Ok(said)
}

fn sweep(out: &Path) -> Result<Vec<String>, CompareError> {
    let mut said = Vec::new();
    let n = 9;
    said.push(format!(
        "{:>10} {:>12} {:>10} {:>14} {:>14} {:>8}",
        "ε", "P", "D", "‖T_zw‖₂ (l)", "‖T_zw‖₂ (z̃)", "ζ"
    ));
    let mut pts = Vec::new();
    for i in 0..n {
        let eps = 10f64.powf(-1.0 - 2.0 * i as f64 / (n - 1) as f64);
        let h = epc_h2(eps).map_err(|source| CompareError::Tuning { source })?;
        said.push(format!(
            "{eps:>10.5} {:>12.4} {:>10.4} {:>14.6} {:>14.6} {:>8.4}",
            h.p, h.d, h.h2_norm, h.h2_norm_extended, h.damping_ratio
        ));
        pts.push((h.h2_norm, h.p));
    }
    std::fs::create_dir_all(out).map_err(|source| CompareError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let file = out.join("h2-sweep.png");
    draw_figure(
        &file,
        &Figure {
            file: "h2-sweep.png".into(),
            title: "H2 trade-off: gain P against closed-loop H2 norm, ε from 0.1 to 0.001".into(),
            x_label: "‖T_zw‖₂ (w to l)".into(),
            y_label: "P".into(),
            series: vec![("H2-optimal gains".into(), pts)],
            equal_aspect: false,
        },
    )
    .map_err(|source| CompareError::Figure {
        file: "h2-sweep.png".into(),
        source,
    })?;
    said.push(format!("figure: {}", file.display()));
    Ok(said)
}
