//! Every comparison's claims, asserted on its numbers, in both settings.
//! Where the reconstruction does not bear a claim out, the test pins that
//! the report says so (a change either way is then noticed).

use cwa_compare::{run, write_report, Comparison, ComparisonFile, Setting, COMPARISONS};

fn holds(c: &Comparison, prefix: &str) -> bool {
    c.claim(prefix)
        .unwrap_or_else(|| panic!("{}: no claim {prefix:?}", c.name))
        .holds
}

#[test]
fn fig3_28_old_vs_new_epc() {
    let t = run("fig3-28", Setting::Thesis).unwrap();
    assert!(holds(&t, "At ±5 the old EPC oscillates"), "{:?}", t.claims);
    assert!(
        holds(&t, "At ±10 the old EPC leaves the path for good"),
        "{:?}",
        t.claims
    );
    assert!(holds(&t, "The new EPC never leaves"), "{:?}", t.claims);
    // With the chair's limits the old EPC no longer blows up: reported as not holding.
    let c = run("fig3-28", Setting::Chair).unwrap();
    assert!(holds(&c, "The new EPC never leaves"));
    assert!(!holds(&c, "At ±10 the old EPC leaves the path for good"));
}

#[test]
fn fig3_20_angular_error_lengthens_the_route() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("fig3-20", s).unwrap();
        assert!(c.claims.iter().all(|x| x.holds), "{s:?}: {:?}", c.claims);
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
fn fig4_7_linear_levels_off_nonlinear_breaks_away() {
    let t = run("fig4-7", Setting::Thesis).unwrap();
    assert!(
        holds(&t, "The linear EPC's deviation levels off"),
        "{:?}",
        t.claims
    );
    assert!(
        holds(&t, "The linear EPC responds faster"),
        "{:?}",
        t.claims
    );
    // With D = 4 the nonlinear deviation is 33.5 after 100 of travel and
    // passes 3 l_max = 37.5 only after about 110: reported as not holding.
    assert!(!holds(&t, "The nonlinear EPC keeps moving away"));
    let c = run("fig4-7", Setting::Chair).unwrap();
    assert!(c.claims.iter().all(|x| x.holds), "{:?}", c.claims);
}

#[test]
fn fig4_6_nearest_point_reset() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("fig4-6", s).unwrap();
        assert!(c.claims.iter().all(|x| x.holds), "{s:?}: {:?}", c.claims);
    }
}

#[test]
fn samson_breaks_down_at_the_centre_of_curvature() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("samson", s).unwrap();
        assert!(c.claims.iter().all(|x| x.holds), "{s:?}: {:?}", c.claims);
    }
}

#[test]
fn report_and_figures_are_written() {
    let dir = std::env::temp_dir().join(format!("cwa-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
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
    let e = ComparisonFile::parse("comparison = \"fig9\"\n", "c.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("c.toml") && e.contains("fig9"), "{e}");
    assert!(ComparisonFile::parse("comparison = \"fig4-7\"\ncolour = 1\n", "c.toml").is_err());
    assert!(
        ComparisonFile::parse("comparison = \"fig4-7\"\nsettings = [\"sim\"]\n", "c.toml").is_err()
    );
    assert!(run("nope", Setting::Thesis).is_err());
    assert_eq!(COMPARISONS.len(), 7);
}

#[test]
fn h2_gains_reduce_the_rms_error_under_disturbance() {
    for s in [Setting::Thesis, Setting::Chair] {
        let c = run("h2-disturbance", s).unwrap();
        assert!(
            holds(&c, "The H2 gains give a smaller RMS lateral error"),
            "{s:?}: {:?}",
            c.claims
        );
    }
}
