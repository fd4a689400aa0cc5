//! What `cwa compare` says of each comparison, and the verdict over all of
//! them: whether every claim holds.

use crate::comparison::Comparison;
use crate::error::CompareError;

/// The lines printed for one comparison: `NAME (SETTING): K of N claims
/// hold`, then `  does not hold: TEXT (EVIDENCE)` for each claim that does
/// not.
pub fn summary_lines(c: &Comparison) -> Vec<String> {
    let held = c.claims.iter().filter(|c| c.holds).count();
    let mut lines = vec![format!(
        "{} ({}): {held} of {} claims hold",
        c.name,
        c.setting.as_str(),
        c.claims.len()
    )];
    for cl in c.claims.iter().filter(|c| !c.holds) {
        lines.push(format!("  does not hold: {} ({})", cl.text, cl.evidence));
    }
    lines
}

/// The claims that do not hold, in report order, each as
/// `NAME (SETTING): TEXT`.
pub fn failing_claims(results: &[Comparison]) -> Vec<String> {
    results
        .iter()
        .flat_map(|c| {
            c.claims
                .iter()
                .filter(|cl| !cl.holds)
                .map(move |cl| format!("{} ({}): {}", c.name, c.setting.as_str(), cl.text))
        })
        .collect()
}

/// `Ok` when every claim of `results` holds; otherwise
/// [`CompareError::ClaimsDoNotHold`], naming each claim that does not (the
/// strict verdict of `cwa compare --strict`).
pub fn all_hold(results: &[Comparison]) -> Result<(), CompareError> {
    let failing = failing_claims(results);
    if failing.is_empty() {
        Ok(())
    } else {
        Err(CompareError::ClaimsDoNotHold {
            total: results.iter().map(|c| c.claims.len()).sum(),
            failing,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comparison::{Claim, Setting};

    fn comparison(name: &str, holds: &[bool]) -> Comparison {
        Comparison {
            name: name.to_string(),
            setting: Setting::Chair,
            title: name.to_string(),
            reconstruction: String::new(),
            how: String::new(),
            claims: holds
                .iter()
                .enumerate()
                .map(|(i, &holds)| Claim {
                    text: format!("claim {i}"),
                    holds,
                    evidence: format!("numbers {i}"),
                })
                .collect(),
            tables: Vec::new(),
            figures: Vec::new(),
            audit: Vec::new(),
        }
    }

    #[test]
    fn every_claim_holding_is_ok() {
        let r = [comparison("a", &[true, true]), comparison("b", &[true])];
        assert!(all_hold(&r).is_ok());
        assert!(all_hold(&[]).is_ok());
    }

    #[test]
    fn a_claim_that_does_not_hold_is_an_error_naming_it_and_only_it() {
        let r = [
            comparison("a", &[true, false]),
            comparison("b", &[false, true]),
        ];
        let e = all_hold(&r).unwrap_err().to_string();
        assert_eq!(
            e,
            "2 of 4 claims do not hold: a (chair): claim 1; b (chair): claim 0"
        );
    }

    #[test]
    fn the_summary_counts_the_claims_and_lists_those_that_do_not_hold() {
        let lines = summary_lines(&comparison("fig", &[true, false, true]));
        assert_eq!(
            lines,
            [
                "fig (chair): 2 of 3 claims hold",
                "  does not hold: claim 1 (numbers 1)"
            ]
        );
    }
}
