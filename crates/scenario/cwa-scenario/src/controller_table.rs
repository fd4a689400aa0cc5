//! `[controller]` overrides, merged into a preset through serde.
//!
//! The preset's [`EpcParams`] is written out as a TOML table, the file's
//! overrides are merged into it key by key (tables recursively), and the
//! result is read back as `EpcParams`, whose `deny_unknown_fields` rejects
//! any key the controller does not have. So the parameter list lives in one
//! place, the struct, and a new parameter needs no edit here.

use crate::error::ScenarioError;
use crate::toml_error::{err, key_at};
use cwa_control::{BiasForm, DesiredPoint, EpcParams};

/// Merges `overrides` into `base`, `table` into `into`, recursively.
fn merge(into: &mut toml::Table, overrides: &toml::Table) {
    for (k, v) in overrides {
        match (into.get_mut(k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            _ => {
                into.insert(k.clone(), v.clone());
            }
        }
    }
}

/// `base` with the `[controller]` overrides of file `label` applied. A file
/// that sets `desired_point.source` but not `desired_point.bias` gets the
/// bias exact for that source (thesis note 9). Errors name the key
/// (`controller.gains.p`, `controller.colour`). The result is validated.
pub fn apply_overrides(
    base: &EpcParams,
    overrides: &toml::Table,
    label: &str,
) -> Result<EpcParams, ScenarioError> {
    let mut table = toml::Table::try_from(base)
        .map_err(|e| err(label, "controller", format!("internal: {e}")))?;
    merge(&mut table, overrides);
    let dp = overrides.get("desired_point").and_then(|v| v.as_table());
    if let Some(dp) = dp {
        if dp.contains_key("source") && !dp.contains_key("bias") {
            let source: Option<DesiredPoint> =
                dp.get("source").and_then(|s| s.clone().try_into().ok());
            if let (Some(s), Some(toml::Value::Table(t))) = (source, table.get_mut("desired_point"))
            {
                t.insert(
                    "bias".into(),
                    toml::Value::String(BiasForm::consistent_with(s).as_str().into()),
                );
            }
        }
    }
    let text =
        toml::to_string(&table).map_err(|e| err(label, "controller", format!("internal: {e}")))?;
    let params: EpcParams = toml::from_str(&text).map_err(|e| {
        let key = e
            .span()
            .map(|s| key_at(&text, s.start))
            .map(|k| strip_line(&k))
            .unwrap_or_default();
        let key = if key.is_empty() {
            "controller".to_string()
        } else {
            format!("controller.{key}")
        };
        err(label, key, e.message().to_string())
    })?;
    params
        .validate()
        .map_err(|e| err(label, e.field, e.message))?;
    Ok(params)
}

/// `key (line N)` → `key`: the line is the merged text's, not the file's.
fn strip_line(k: &str) -> String {
    match k.find(" (line ") {
        Some(i) => k[..i].to_string(),
        None if k.starts_with("line ") => String::new(),
        None => k.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn overrides_merge_into_the_preset_and_unknown_keys_are_named() {
        let base = cwa_control::preset("chair").unwrap().epc;
        let p = apply_overrides(
            &base,
            &table("gains = { p = 9.0 }\n[singular]\nguard = false\n"),
            "f",
        )
        .unwrap();
        assert_eq!(p.gains.p, 9.0);
        assert_eq!(p.gains.d, base.gains.d, "the rest of the group kept");
        assert!(!p.singular.guard);
        let p =
            apply_overrides(&base, &table("bounds = { approach_limit_deg = 0.0 }"), "f").unwrap();
        assert_eq!(p.bounds.approach_limit_rad, None, "0 switches a limit off");
        let p =
            apply_overrides(&base, &table("singular = { half_width_deg = 12.0 }"), "f").unwrap();
        assert!(
            (p.singular.half_width_rad - 12f64.to_radians()).abs() < 1e-15,
            "radians inside"
        );
        let e = apply_overrides(&base, &table("colour = 3"), "f")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("f: controller.colour") && e.contains("unknown field"),
            "{e}"
        );
        let e = apply_overrides(&base, &table("gains = { q = 3.0 }"), "f")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("controller.gains") && e.contains("unknown field"),
            "{e}"
        );
        let e = apply_overrides(&base, &table("gains = { p = -1.0 }"), "f")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f: controller.gains.p: "), "{e}");
        let e = apply_overrides(&base, &table("gains = { p = \"x\" }"), "f")
            .unwrap_err()
            .to_string();
        assert!(e.contains("controller.gains.p"), "{e}");
    }

    #[test]
    fn every_field_round_trips_through_the_table() {
        for name in cwa_control::PRESET_NAMES {
            let base = cwa_control::preset(name).unwrap().epc;
            let back = apply_overrides(&base, &toml::Table::new(), name).unwrap();
            // Degrees out and back in: equal to the last bits but rounding.
            assert_eq!(back.gains, base.gains);
            assert_eq!(back.desired_point.source, base.desired_point.source);
            assert!((back.singular.half_width_rad - base.singular.half_width_rad).abs() < 1e-15);
            assert_eq!(
                back.bounds.lateral_demand_max_per_m,
                base.bounds.lateral_demand_max_per_m
            );
        }
    }
}
