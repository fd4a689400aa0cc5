//! Drivers identified from recordings ([`cwa_experiment::driver::fit`]), checked
//! two ways on subjects, seeds and conditions the fitter was not written
//! against:
//! (a) virtual subjects of known parameters drive Case 2 through the live
//!     loop (the served session's loop, real time, recorded into
//!     `session.mcap` as `cwa experiment serve` records a person), and the
//!     fit recovers their parameters from the recordings within stated
//!     errors;
//! (b) a fitted subject's held-out condition is predicted: its travel time
//!     and shortest distance against the subject's own trials there.

use cwa_experiment::driver::fit::{fit_subject, RecordedTrial};
use cwa_experiment::driver::percept::Motion;
use cwa_experiment::driver::population::SubjectParams;
use cwa_experiment::driver::recordings::{load_trial, virtual_trial};
use cwa_experiment::driver::virtual_driver::VirtualDriver;
use cwa_experiment::run::protocol::PlannedTrial;
use cwa_experiment::run::runner::draw_subjects;
use cwa_experiment::run::trial::TrialBench;
use cwa_experiment::Protocol;
use cwa_runtime::live::{monotonic_ns, write_stick, LiveConfig, Shared};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn protocol(name: &str) -> Protocol {
    Protocol::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../examples/protocols")
            .join(name),
    )
    .unwrap()
}

/// A fresh folder for `name` (removed when its guard drops, so a
/// failing test leaks nothing) and the path the test uses.
fn temp(name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let d = tempfile::Builder::new()
        .prefix(&format!("cwa-fit-{name}-"))
        .tempdir()
        .unwrap();
    let p = d.path().to_path_buf();
    (d, p)
}

/// Drives condition `c` of `p` through the live loop (real time, 100 Hz)
/// with a virtual subject `s` on the stick, recorded into
/// `dir/sNNN-COND-t01/session.mcap`; returns the file. The driver reads
/// the loop's published state, as a joystick client reads its replies.
fn live_session(p: &Protocol, c: usize, subject: u32, s: SubjectParams, dir: &Path) -> PathBuf {
    let text = p.scenario_text_for(c).unwrap();
    let sc =
        cwa_scenario::Scenario::parse(&text, "served", p.scenario_source.dir.as_deref()).unwrap();
    let shared = Arc::new(Shared::default());
    let (_req_tx, req_rx) = std::sync::mpsc::channel();
    let (rec_tx, rec_rx) = cwa_runtime::live::queue(1 << 16);
    let seconds = p.file.end.max_duration_s.min(45.0);
    let lp = cwa_sim::live::sim_loop(
        &sc,
        LiveConfig {
            rate_hz: 100.0,
            stale_ms: 100.0,
            resume_window_s: 0.5,
            max_cycles: Some((seconds * 100.0) as u64),
        },
        shared.clone(),
        req_rx,
        Some(rec_tx),
    )
    .unwrap();
    let info = cwa_sim::recording::SessionInfo {
        scenario_toml: text,
        scenario_dir: p.scenario_source.dir.clone(),
        rate_hz: 100.0,
        stale_ms: 100.0,
        resume_window_s: 0.5,
        external_base: false,
    };
    let name = format!("s{subject:03}-{}-t01", p.conditions()[c].name);
    let file = dir.join(&name).join("session.mcap");
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    let rec_file = file.clone();
    let recorder = std::thread::spawn(move || cwa_sim::recording::record(&rec_file, &info, rec_rx));
    let bench = TrialBench::new(p, None).unwrap();
    let setting = bench.setting(c).unwrap();
    let errors = s.trial_errors(&mut ChaCha8Rng::seed_from_u64(77 + u64::from(subject)));
    let mut driver = VirtualDriver::new(
        s,
        errors,
        &p.conditions()[c],
        p.file.intent,
        setting.clone(),
        1,
        u64::from(subject),
    );
    let done = Arc::new(AtomicBool::new(false));
    let feeder = {
        let (shared, done) = (shared.clone(), done.clone());
        std::thread::spawn(move || {
            let start = Instant::now();
            while !done.load(Ordering::Relaxed) && start.elapsed().as_secs_f64() < seconds + 5.0 {
                let state = shared.latest();
                let t = start.elapsed().as_secs_f64();
                let (pose, motion) = state.map_or((setting.start, None), |st| {
                    (
                        st.pose,
                        Some(Motion {
                            v_mps: st.command.v_mps,
                            omega_radps: st.command.omega_radps,
                            f_fb_in_chair: st.feedback,
                        }),
                    )
                });
                let stick = driver.drive(t, pose, motion);
                write_stick(&shared.input, stick, monotonic_ns(), 1);
                std::thread::sleep(Duration::from_millis(10));
            }
        })
    };
    let _ = lp.run();
    done.store(true, Ordering::Relaxed);
    feeder.join().unwrap();
    recorder.join().unwrap().unwrap();
    file
}

#[test]
fn the_fit_recovers_known_drivers_from_live_recordings() {
    let p = protocol("case2-obstacle.toml");
    let bench = TrialBench::new(&p, None).unwrap();
    // Subjects drawn with a seed the fitter was not written against, in a
    // condition it was not written on (Ty3: vision, no force on the stick,
    // so compliance is not informed and must be said so).
    let subjects = draw_subjects(&p, 2, 6161);
    let (_dir_guard, dir) = temp("live");
    let c = 2;
    let handles: Vec<_> = subjects
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (p, s, dir) = (p.clone(), *s, dir.clone());
            std::thread::spawn(move || live_session(&p, c, i as u32 + 1, s, &dir))
        })
        .collect();
    let files: Vec<PathBuf> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let prior = p.file.driver.means();
    for (i, (s, f)) in subjects.iter().zip(&files).enumerate() {
        let t = load_trial(&p, f).unwrap();
        assert_eq!((t.subject, t.condition), (i as u32 + 1, c));
        eprintln!(
            "rms with the true parameters {:.3} N",
            cwa_experiment::driver::fit::rms_residual(&p, &bench, std::slice::from_ref(&t), s)
                .unwrap()
        );
        let fit = fit_subject(&p, &bench, t.subject, &[t], &prior, &p.file.driver).unwrap();
        let e = &fit.params;
        eprintln!(
            "subject {}: reaction {:.3} (true {:.3}), speed {:.3} ({:.3}), gain {:.1} ({:.1}), compliance {:.2} ({:.2}), noise {:.3} ({:.3}); rms {:.2} N over {} rows on time; se {:?}",
            i + 1,
            e.reaction_time_s, s.reaction_time_s,
            e.preferred_speed, s.preferred_speed,
            e.lateral_gain_per_m, s.lateral_gain_per_m,
            e.compliance, s.compliance,
            e.motor_noise, s.motor_noise,
            fit.rms_residual_n, fit.rows, fit.se
        );
        // The stated errors (docs/STUDIES.md): the live link adds up to a
        // cycle or two of delay to the reaction time.
        assert!(
            (e.reaction_time_s - s.reaction_time_s).abs() <= 0.05,
            "reaction time"
        );
        assert!(
            (e.preferred_speed - s.preferred_speed).abs() <= 0.06,
            "preferred speed"
        );
        assert!(
            (e.lateral_gain_per_m - s.lateral_gain_per_m).abs() <= 0.35 * s.lateral_gain_per_m,
            "lateral gain"
        );
        assert!(
            !fit.se.contains_key("compliance") && e.compliance == p.file.driver.compliance.mean,
            "no force on the stick: compliance not informed, the prior kept"
        );
        // The residual also holds what the model cannot explain (the live
        // link's timing, the trial's unknown perception biases): the noise
        // is over-estimated, by up to 2× plus 0.01.
        assert!(e.motor_noise <= 2.0 * s.motor_noise + 0.01, "motor noise");
        assert!(e.motor_noise >= 0.5 * s.motor_noise, "motor noise");
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn a_fitted_driver_predicts_its_held_out_condition() {
    let p = protocol("case2-obstacle.toml");
    let bench = TrialBench::new(&p, None).unwrap();
    let prior = p.file.driver.means();
    let subjects = draw_subjects(&p, 2, 7373);
    let planned = |subject: u32, condition: usize, trial: u32| PlannedTrial {
        condition,
        subject,
        trial,
        sequence: trial,
    };
    let (held_out, fitted_on) = (2usize, [3usize]);
    for (i, s) in subjects.iter().enumerate() {
        let n = i as u32 + 1;
        let own: Vec<RecordedTrial> = fitted_on
            .iter()
            .flat_map(|&c| (1..=2).map(move |k| (c, k)))
            .map(|(c, k)| virtual_trial(&p, &bench, s, &planned(n, c, k), 47).unwrap())
            .collect();
        let fit = fit_subject(&p, &bench, n, &own, &prior, &p.file.driver).unwrap();
        let metrics = |params: &SubjectParams, seed: u64| {
            (1..=4)
                .map(|k| {
                    let t = planned(n, held_out, k);
                    let (r, _) =
                        cwa_experiment::run::trial::run_trial(&p, &bench, params, &t, seed, None)
                            .unwrap();
                    (r.metrics.travel_time_s, r.metrics.min_distance_m)
                })
                .collect::<Vec<_>>()
        };
        let truth = metrics(s, 47);
        let predicted = metrics(&fit.params, 5);
        let (tt, tp): (Vec<f64>, Vec<f64>) = (
            truth.iter().map(|x| x.0).collect(),
            predicted.iter().map(|x| x.0).collect(),
        );
        let (dt, dp): (Vec<f64>, Vec<f64>) = (
            truth.iter().map(|x| x.1).collect(),
            predicted.iter().map(|x| x.1).collect(),
        );
        let time_err = (mean(&tp) - mean(&tt)).abs() / mean(&tt);
        let dist_err = (mean(&dp) - mean(&dt)).abs();
        eprintln!(
            "subject {n}: held-out {} travel time {:.2} s predicted {:.2} s ({:.0} %), shortest distance {:.3} m predicted {:.3} m ({:+.3} m)",
            p.conditions()[held_out].name, mean(&tt), mean(&tp), 100.0 * time_err, mean(&dt), mean(&dp), mean(&dp) - mean(&dt)
        );
        assert!(
            time_err <= 0.15,
            "travel time off by {:.0} %",
            100.0 * time_err
        );
        assert!(dist_err <= 0.12, "shortest distance off by {dist_err:.3} m");
    }
}
