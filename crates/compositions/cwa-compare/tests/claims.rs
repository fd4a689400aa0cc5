//! Every comparison's claims, asserted on its numbers, in both settings.
//! Where the reconstruction does not bear a claim out, the test pins that
//! the report says so (a change either way is then noticed).

use cwa_compare::{
    run, write_report, CompareError, Comparison, ComparisonFile, Setting, COMPARISONS,
};

fn holds(c: &Comparison, prefix: &str) -> bool {
    c.claim(prefix)
        .unwrap_or_else(|| panic!("{}: no claim {prefix:?}", c.name))
        .holds
}

/// The exit-guard claim holds in every comparison that
/// simulates: no guarded run enters the singular region more than once per
/// start or push reversal.
fn guard_holds(c: &Comparison) {
    assert!(!c.audit.is_empty(), "{}: no run audited", c.name);
    assert!(
        holds(c, "With the exit guard no run enters"),
        "{} ({:?}): {:?}",
        c.name,
        c.setting,
        c.claim("With the exit guard")
    );
    assert!(c
        .audit
        .iter()
        .filter(|a| a.guard)
        .all(|a| a.entries <= a.allowed));
}

#[test]
fn fig3_28_old_vs_new_epc() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("fig3-28", s).unwrap();
        guard_holds(&c);
        assert!(holds(&c, "The new EPC never leaves"), "{s:?}");
        assert!(
            holds(&c, "The new EPC keeps driving"),
            "{s:?}: {:?}",
            c.claims
        );
        // Over several half-periods the thesis's two claims do not hold
        // everywhere (at h = 10 s the old EPC blows up before it can
        // oscillate; at h = 40 s it stays on; with the chair's limits it
        // never leaves): reported as not holding.
        assert!(!holds(&c, "At ±5 the old EPC oscillates"), "{s:?}");
        assert!(
            !holds(&c, "At ±10 the old EPC leaves the path for good"),
            "{s:?}"
        );
    }
    // Before the guard, the literal law chattered on the region's edge.
    let t = run("fig3-28", Setting::Thesis).unwrap();
    let literal_max = t
        .audit
        .iter()
        .filter(|a| !a.guard)
        .map(|a| a.entries)
        .max()
        .unwrap();
    assert!(literal_max > 100, "{literal_max}");
}

#[test]
fn fig3_20_angular_error_lengthens_the_route() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("fig3-20", s).unwrap();
        guard_holds(&c);
        assert!(c.claims.iter().all(|x| x.holds), "{s:?}: {:?}", c.claims);
    }
}

#[test]
fn eq3_26_steady_offset_on_arcs() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("eq3-26", s).unwrap();
        guard_holds(&c);
        assert!(
            holds(&c, "With the projected desired point and its bias"),
            "{s:?}: {:?}",
            c.claims
        );
        assert!(holds(&c, "The mismatched pairing"), "{s:?}: {:?}", c.claims);
        // The thesis's literal formulation misses eq. 3.26 on arcs by about
        // 2 % (tangential damping of the integrated point): reported.
        assert!(!holds(&c, "With the thesis's formulation"), "{s:?}");
        let ev = &c.claim("With the thesis's formulation").unwrap().evidence;
        assert!(ev.contains("worst deviation"), "{ev}");
    }
}

#[test]
fn fig4_3_restoring_force_curve() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("fig4-3", s).unwrap();
        assert_eq!(c.claims.len(), 4);
        assert!(c.claims.iter().all(|x| x.holds), "{s:?}: {:?}", c.claims);
    }
}

#[test]
fn fig4_7_linear_levels_off_nonlinear_drifts_as_predicted() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("fig4-7", s).unwrap();
        guard_holds(&c);
        assert!(c.claims.iter().all(|x| x.holds), "{s:?}: {:?}", c.claims);
    }
    // The thesis setting's drift is 0.3458 per unit (10 cos Δθ − 4 sin Δθ = 8).
    let t = run("fig4-7", Setting::Thesis).unwrap();
    assert!(t
        .claim("The nonlinear EPC keeps moving away")
        .unwrap()
        .evidence
        .contains("asymptotic prediction 0.3458"));
}

#[test]
fn fig4_6_nearest_point_reset() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("fig4-6", s).unwrap();
        guard_holds(&c);
        assert!(c.claims.iter().all(|x| x.holds), "{s:?}: {:?}", c.claims);
    }
}

#[test]
fn samson_breaks_down_at_the_centre_of_curvature() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("samson", s).unwrap();
        guard_holds(&c);
        assert!(c.claims.iter().all(|x| x.holds), "{s:?}: {:?}", c.claims);
    }
}

#[test]
fn report_and_figures_are_written() {
    let dir_guard = tempfile::Builder::new()
        .prefix("cwa-compare-")
        .tempdir()
        .unwrap();
    let dir = dir_guard.path().join("out");
    let cs: Vec<Comparison> = ["fig4-3", "samson"]
        .iter()
        .map(|n| run(n, Setting::Chair).unwrap())
        .collect();
    let report = write_report(&dir, &cs).unwrap();
    let md = std::fs::read_to_string(&report).unwrap();
    assert!(md.contains("## Fig. 4.3") && md.contains("| claim | holds | numbers |"));
    for c in &cs {
        for f in &c.figures {
            let png = std::fs::read(dir.join(&f.file)).unwrap();
            assert_eq!(&png[..4], b"\x89PNG");
            assert!(md.contains(&f.file));
        }
    }
}

#[test]
fn comparison_files_and_names_are_checked() {
    let f = ComparisonFile::parse(
        "comparison = \"fig4-7\"\nsettings = [\"chair\"]\n",
        "c.toml",
    )
    .unwrap();
    assert_eq!(f.settings, vec![Setting::Chair]);
    assert_eq!(
        ComparisonFile::parse("comparison = \"all\"\n", "c.toml")
            .unwrap()
            .settings
            .len(),
        2
    );
    let e = ComparisonFile::parse("comparison = \"fig9\"\n", "c.toml").unwrap_err();
    assert!(
        matches!(&e, CompareError::File { file, key: "comparison", .. } if file == "c.toml"),
        "{e:?}"
    );
    let e = e.to_string();
    assert!(e.contains("c.toml") && e.contains("fig9"), "{e}");
    let e = ComparisonFile::parse("comparison = \"all\"\nsettings = []\n", "c.toml").unwrap_err();
    assert!(
        matches!(
            &e,
            CompareError::File {
                key: "settings",
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "c.toml: settings: give at least one of thesis, chair"
    );
    let e = ComparisonFile::parse("comparison = \"fig4-7\"\ncolour = 1\n", "c.toml").unwrap_err();
    assert!(
        matches!(&e, CompareError::FileSyntax { file, .. } if file == "c.toml"),
        "{e:?}"
    );
    assert!(e.to_string().contains("colour"), "{e}");
    assert!(matches!(
        ComparisonFile::parse("comparison = \"fig4-7\"\nsettings = [\"sim\"]\n", "c.toml"),
        Err(CompareError::FileSyntax { .. })
    ));
    let e = run("nope", Setting::Thesis).unwrap_err();
    assert!(
        matches!(&e, CompareError::UnknownComparison { name } if name == "nope"),
        "{e:?}"
    );
    assert!(e.to_string().contains("\"nope\"") && e.to_string().contains("fig3-28"));
    assert_eq!(COMPARISONS.len(), 8);
}

#[test]
fn h2_pair_is_found_best_for_its_cost_with_the_chair() {
    let c = run("h2-disturbance", Setting::Chair).unwrap();
    guard_holds(&c);
    assert!(c.claims.iter().all(|x| x.holds), "{:?}", c.claims);
    // The thesis's printed gains are H2 for l'' = u, but λ = 0.5 halves
    // the loop's gains: the scan finds a better pair. Reported.
    let t = run("h2-disturbance", Setting::Thesis).unwrap();
    guard_holds(&t);
    assert!(!holds(&t, "Over a grid of gains round the H2 pair"));
    assert!(t
        .claim("Over a grid")
        .unwrap()
        .evidence
        .contains("1 − λ = 0.5"));
}
