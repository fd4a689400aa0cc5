//! The fixture of the thesis's numbers (`data/thesis.toml`) against the
//! thesis's own arithmetic: Table 5.4 from Table 5.3, the tables' SDs
//! against their ranges, the counts against the design, and the SD claims
//! of sections 5.5.2–5.5.3 by the F-test.

use cwa_experiment::analysis::finding_list::findings;
use cwa_experiment::analysis::findings::Comparison;
use cwa_experiment::analysis::thesis_data::{ThesisData, THESIS_TOML};
use cwa_study::stats::{ttest2, Summary, Tail, VarType};
use cwa_study::vartest::vartest2;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

fn data() -> ThesisData {
    ThesisData::load().unwrap()
}

fn tail_of(word: &str) -> Tail {
    match word {
        "both" => Tail::Both,
        "left" => Tail::Left,
        other => panic!("tail {other}"),
    }
}

/// The pooled two-sample t and its p, written out here from the summary
/// statistics: `s_p² = ((n_a − 1)s_a² + (n_b − 1)s_b²)/(n_a + n_b − 2)`,
/// `t = (m_a − m_b)/(s_p √(1/n_a + 1/n_b))`.
fn pooled_p(a: (f64, f64, f64), b: (f64, f64, f64), tail: Tail) -> f64 {
    let ((ma, sa, na), (mb, sb, nb)) = (a, b);
    let df = na + nb - 2.0;
    let sp2 = ((na - 1.0) * sa * sa + (nb - 1.0) * sb * sb) / df;
    let t = (ma - mb) / (sp2 * (1.0 / na + 1.0 / nb)).sqrt();
    let dist = StudentsT::new(0.0, 1.0, df).unwrap();
    match tail {
        Tail::Both => 2.0 * dist.cdf(-t.abs()),
        Tail::Left => dist.cdf(t),
        Tail::Right => dist.cdf(-t),
    }
}

#[test]
fn table_5_4_follows_from_table_5_3_with_mixed_tails() {
    let d = data();
    // Known values of the pooled test on Table 5.3's summaries (n = 30):
    // Ty2 = Ty3 two-tailed, Ty4 < Ty2 and Ty4 < Ty3 one-tailed.
    let known = [
        ("5.4-ty2-ty3", 0.327508),
        ("5.4-ty4-ty2", 0.035958),
        ("5.4-ty4-ty3", 0.006145),
    ];
    for (id, p_known) in known {
        let pv = d.p_value(id).unwrap();
        let (ra, rb) = (d.row("5.3", &pv.a).unwrap(), d.row("5.3", &pv.b).unwrap());
        let tail = tail_of(&pv.tail);
        let s = |r: &cwa_experiment::analysis::thesis_data::SummaryRow| (r.mean, r.sd, r.n as f64);
        let p_hand = pooled_p(s(ra), s(rb), tail);
        assert!(
            (p_hand - p_known).abs() < 5e-7,
            "{id}: {p_hand} vs {p_known}"
        );
        let sa = Summary::given(ra.mean, ra.sd, ra.n, "a").unwrap();
        let sb = Summary::given(rb.mean, rb.sd, rb.n, "b").unwrap();
        let p = ttest2(sa, sb, tail, VarType::Equal, 0.05).unwrap().p;
        assert!((p - p_hand).abs() < 1e-12, "{id}: ttest2 {p} vs {p_hand}");
        // The printed number is the p to its printed decimals (0.006145
        // is printed "p < 0.0061"); the other tail would not print so.
        let (_, printed, decimals) = pv.bound().unwrap();
        let half_unit = 0.5 * 10f64.powi(-(decimals as i32));
        assert!(
            (p - printed).abs() <= half_unit,
            "{id}: {p} vs {}",
            pv.printed
        );
        let other = if tail == Tail::Both {
            Tail::Left
        } else {
            Tail::Both
        };
        let p_other = pooled_p(s(ra), s(rb), other);
        assert!((p_other - printed).abs() > half_unit, "{id}: {p_other}");
    }
}

#[test]
fn table_sds_fit_their_mean_min_and_max() {
    for t in &data().tables {
        for r in &t.rows {
            let n = r.n as f64;
            // Bhatia–Davis: population variance ≤ (max − mean)(mean − min).
            let upper = ((r.max - r.mean) * (r.mean - r.min) * n / (n - 1.0)).sqrt();
            // min and max are among the values; the rest at the mean at best.
            let lower = (((r.mean - r.min).powi(2) + (r.max - r.mean).powi(2)) / (n - 1.0)).sqrt();
            assert!(
                lower <= r.sd && r.sd <= upper,
                "Table {} {}: SD {} outside [{lower}, {upper}]",
                t.id,
                r.condition,
                r.sd
            );
            if t.metric == "oscillations" {
                // Counts: the mean times n is a whole number.
                let total = r.mean * n;
                assert!(
                    (total - total.round()).abs() < 1e-9,
                    "Table {} {}",
                    t.id,
                    r.condition
                );
            }
        }
    }
}

#[test]
fn counts_and_tables_have_the_design_s_30_trials() {
    let d = data();
    let per_type = d.case_study.subjects * d.case_study.trials_per_type;
    assert_eq!(per_type, d.case_study.trials_per_type_total);
    for c in &d.counts {
        assert_eq!(c.of, per_type, "{}", c.source);
    }
    for t in &d.tables {
        assert!(
            t.rows.iter().all(|r| r.n == per_type as usize),
            "Table {}",
            t.id
        );
    }
    // Case 1's Ty1: 7 collisions and 14 untouched target lines, at most 30.
    let c = |m, cond| d.count("case1-wall", m, cond).unwrap().count;
    assert!(c("collided", "Ty1") + c("target_unreached", "Ty1") <= per_type);
}

#[test]
fn the_thesis_sd_claims_by_its_own_f_test() {
    let d = data();
    let s = |table: &str, c: &str| {
        let r = d.row(table, c).unwrap();
        Summary::given(r.mean, r.sd, r.n, "s").unwrap()
    };
    // "Significantly smaller" / "much smaller": one-tailed F at 5 %.
    for (table, a, b) in [
        ("5.1", "Ty2", "Ty1"),
        ("5.1", "Ty3", "Ty4"),
        ("5.2", "Ty2", "Ty1"),
    ] {
        let p = vartest2(s(table, a), s(table, b), Tail::Left, 0.05)
            .unwrap()
            .p;
        assert!(p < 0.05, "Table {table}: {a} < {b}: p = {p}");
    }
    // "Not much different" (Ty2, Ty4): the thesis's own SDs give a
    // two-tailed p just below 5 % in both tables, computed here from the
    // F distribution directly (Table 5.1's 0.0471337 is SciPy's value).
    for (table, p_ref) in [("5.1", Some(0.04713370142340528)), ("5.2", None)] {
        let (a, b) = (s(table, "Ty2"), s(table, "Ty4"));
        let f = a.sd * a.sd / (b.sd * b.sd);
        let dist = FisherSnedecor::new(29.0, 29.0).unwrap();
        let p_hand = 2.0 * dist.cdf(f).min(dist.sf(f));
        let p = vartest2(a, b, Tail::Both, 0.05).unwrap().p;
        eprintln!("Table {table}: SD Ty2 vs Ty4, two-tailed F-test p = {p}");
        assert!((p - p_hand).abs() < 1e-12, "Table {table}: {p} vs {p_hand}");
        if let Some(r) = p_ref {
            assert!((p - r).abs() < 1e-9, "Table {table}: {p} vs SciPy {r}");
        }
        assert!(p < 0.05 && p > 0.04, "Table {table}: Ty2 vs Ty4 p = {p}");
    }
}

#[test]
fn lab_task_means_and_design_read_as_printed() {
    let d = data();
    let m = |c| d.lab_mean("travel_time_s", c).unwrap();
    assert_eq!((m("FM"), m("CM"), m("EM")), (33.7, 27.2, 27.6));
    assert!(m("CM") < m("FM") && m("EM") < m("FM"));
    let lab = &d.lab_task;
    assert_eq!((lab.subjects, lab.rounds, lab.collisions), (5, 5, 0));
    assert_eq!(lab.order, ["FM", "CM", "EM"]);
    assert_eq!((lab.age_min_years, lab.age_max_years), (24, 33));
}

#[test]
fn every_finding_carries_the_thesis_value_from_the_tables() {
    let d = data();
    let all = findings(&d).unwrap();
    let mut ids: Vec<&str> = all.iter().map(|f| f.id).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), all.len(), "ids are unique");
    for p in ["lab-task", "case1-wall", "case2-obstacle"] {
        assert!(all.iter().any(|f| f.protocol == p), "{p}");
    }
    let get = |id: &str| all.iter().find(|f| f.id == id).unwrap();
    let sd = get("case1-sd-ty2-ty1");
    assert_eq!(sd.comparison, Comparison::SdLess);
    assert_eq!(sd.thesis.statistic, Some(0.1978 / 0.4385));
    let osc = get("case2-osc-ty4-ty2");
    assert!((osc.thesis.statistic.unwrap() - (2.4 - 3.0)).abs() < 1e-12);
    assert!(osc.thesis.text.contains("p < 0.036"), "{}", osc.thesis.text);
    assert_eq!(
        get("case2-collisions-ty2-ty1").thesis.statistic,
        Some(-17.0)
    );
    assert_eq!(get("lab-no-collision").thesis.text, "0 of 75");
}

#[test]
fn an_unknown_key_in_the_fixture_is_refused_by_name() {
    let text = THESIS_TOML.replace("[lab_task]\n", "[lab_task]\nbogus = 1\n");
    let e = toml::from_str::<ThesisData>(&text).unwrap_err().to_string();
    assert!(e.contains("bogus"), "{e}");
}
