//! The page reads the state by field name (`st.pose.x_m`, `st.params.beta`
//! …): every name its modules read must be a field of the server's
//! `StateView`, as its JSON schema (generated from the type) says, and the
//! fields the page needs must be there.

use cwa_web::assets::MODULES;
use serde_json::Value;

/// Every `st.a.b…` chain in `js` (an `st` not preceded by a name's
/// character, so `test.x` or `last.x` do not count).
fn state_reads(js: &str) -> Vec<Vec<String>> {
    let b = js.as_bytes();
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'$';
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(k) = js[i..].find("st.") {
        let at = i + k;
        i = at + 3;
        if at > 0 && (ident(b[at - 1]) || (b[at - 1] == b'.' && !js[..at].ends_with("app."))) {
            continue;
        }
        let mut chain = Vec::new();
        let mut j = at + 2;
        while j < b.len() && b[j] == b'.' {
            let start = j + 1;
            let mut end = start;
            while end < b.len() && ident(b[end]) {
                end += 1;
            }
            if end == start {
                break;
            }
            chain.push(js[start..end].to_string());
            j = end;
        }
        if !chain.is_empty() {
            out.push(chain);
        }
    }
    out
}

/// The schema of the object at `chain` in `schema` (following `$ref`s), or
/// why there is none.
fn resolve<'a>(root: &'a Value, chain: &[String]) -> Result<&'a Value, String> {
    let mut at = root;
    for (n, name) in chain.iter().enumerate() {
        // A field that may be `null` (an `Option` of an object): the
        // object.
        if let Some(r) = at
            .get("anyOf")
            .and_then(Value::as_array)
            .and_then(|a| a.iter().find(|v| v.get("$ref").is_some()))
        {
            at = r;
        }
        if let Some(r) = at.get("$ref").and_then(Value::as_str) {
            let def = r.trim_start_matches("#/$defs/");
            at = &root["$defs"][def];
        }
        // Methods of a JSON value the page calls on a field (`toFixed`,
        // `length`) end the chain.
        let is_object = at.get("properties").is_some();
        if !is_object {
            return if n > 0 {
                Ok(at)
            } else {
                Err(format!("{name}: not an object"))
            };
        }
        at = at["properties"]
            .get(name)
            .ok_or_else(|| format!("st.{}: no such field", chain[..=n].join(".")))?;
    }
    Ok(at)
}

#[test]
fn every_state_field_the_page_reads_is_in_the_state_schema() {
    let schema = cwa_web::state_schema();
    assert_eq!(schema["title"], "StateView", "{schema}");
    let mut read = 0;
    let mut missing = Vec::new();
    for (file, js) in MODULES {
        for chain in state_reads(js) {
            read += 1;
            if let Err(e) = resolve(&schema, &chain) {
                missing.push(format!("{file}: {e}"));
            }
        }
    }
    assert!(read > 40, "only {read} reads of the state found");
    assert!(missing.is_empty(), "{}", missing.join("\n"));
}

#[test]
fn the_page_reads_the_fields_it_draws_from() {
    let all: Vec<String> = MODULES
        .iter()
        .flat_map(|(_, js)| state_reads(js))
        .map(|c| c.join("."))
        .collect();
    for want in [
        "pose.x_m",
        "desired.x_m",
        "params.beta",
        "params.fx_max",
        "feedback.f_max",
        "sonar_m",
        "safety",
        "link_gap.ms",
        "link_gap.resumed",
        "stick.fx",
        "loop.period_p99_us",
    ] {
        assert!(
            all.iter()
                .any(|c| c == want || c.starts_with(&format!("{want}."))),
            "the page does not read st.{want}"
        );
    }
}

#[test]
fn the_scanner_finds_chains_and_skips_other_names() {
    let js = "const a = st.pose.x_m; last.x = 1; test.y; app.st.params.beta; x.st.no;";
    let got = state_reads(js);
    assert_eq!(
        got,
        vec![
            vec!["pose".to_string(), "x_m".to_string()],
            vec!["params".to_string(), "beta".to_string()],
        ]
    );
    let schema = cwa_web::state_schema();
    assert!(resolve(&schema, &["pose".into(), "x_m".into()]).is_ok());
    assert!(resolve(&schema, &["pose".into(), "z_m".into()]).is_err());
    assert!(resolve(&schema, &["nothing".into()]).is_err());
}
