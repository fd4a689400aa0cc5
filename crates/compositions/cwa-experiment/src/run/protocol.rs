//! Protocol files (TOML): a study's scenario, conditions, trials and
//! order, what the virtual drivers intend, what ends a trial and what is
//! measured.
//!
//! ```toml
//! name = "case1-wall"
//! description = "Section 5.5.2: perpendicular approach to a wall"
//! scenario = "../scenarios/07_wall_approach.toml"  # relative to this file
//! intent = "stop-at-line"        # follow-path | stop-at-line | pass-obstacle
//! subjects = 6                   # the default of `--subjects`
//! trials_per_condition = 5
//! order = "blocked"              # blocked | rotated | rounds
//!
//! [[conditions]]
//! name = "Ty1"
//! vision = false
//! force_feedback = false
//! # mode = "constrained"         # default: the scenario's mode
//!
//! [end]
//! max_duration_s = 60.0
//! on_collision = true            # a collision ends the trial
//! at_rest_s = 1.0                # at rest this long after moving
//! on_target = false              # reaching the target ends the trial
//!
//! [measure]
//! obstacle = "wall"              # min_distance_m: footprint to this obstacle
//! oscillation_band_m = 0.05
//!
//! [target]                       # exactly one of:
//! cross_line = "target"          # the front border must cross this line
//! # pass_line = "door"           # the chair must pass through this segment
//! # reach = { x_m = 12.0, y_m = 2.0, radius_m = 0.5 }
//!
//! [driver]                       # overrides of the population, see Population
//! reaction_time_s = { mean = 0.3, sd = 0.05, min = 0.1, max = 0.6 }
//! ```
//!
//! The scenario's `[input]` is not used (the driver drives); its `[sim]`
//! step is, and the duration is the protocol's `max_duration_s`.

use crate::driver::population::Population;
use crate::error::{encode_err, part_err, protocol_err, ExperimentError};
use cwa_control::Mode;
use cwa_scenario::Scenario;
use cwa_world::World;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What the virtual driver sets out to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Intent {
    /// Drive the path from start to end (the lab task, section 3.8).
    FollowPath,
    /// Drive towards the measured obstacle (a wall) and stop with the front
    /// across the target line, short of the wall (Case 1, 5.5.2).
    StopAtLine,
    /// Move aside round the measured obstacle, then back to the path and on
    /// to its end (Case 2, 5.5.3).
    PassObstacle,
}

/// One condition of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Its name (`Ty1`, `FM`, …): letters, digits, `-` and `_`.
    pub name: String,
    /// What the condition is, for the report.
    #[serde(default)]
    pub description: String,
    /// The subject sees the room and the GUI.
    pub vision: bool,
    /// The feedback force is on the stick.
    pub force_feedback: bool,
    /// The control mode (default: the scenario's).
    #[serde(default)]
    pub mode: Option<Mode>,
}

/// The order of a subject's trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// The conditions in the order listed, each condition's trials one
    /// after the other (as in the thesis).
    #[default]
    Blocked,
    /// Blocked, with the list rotated by one for each subject (subject 1
    /// starts with the first condition, subject 2 with the second, …): a
    /// simple counterbalancing.
    Rotated,
    /// Interleaved rounds: one trial of each condition in the order listed,
    /// then the next round (FM, CM, EM, FM, CM, EM, … for the lab task's
    /// "FM, CM and EM for 5 times", section 3.8).
    Rounds,
}

fn yes() -> bool {
    true
}

/// `[end]`: what ends a trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndRule {
    /// The longest a trial runs, s.
    pub max_duration_s: f64,
    /// A collision ends it.
    #[serde(default = "yes")]
    pub on_collision: bool,
    /// At rest (|v| below 1 mm/s) this long, s, after having moved, ends it.
    #[serde(default)]
    pub at_rest_s: Option<f64>,
    /// Reaching the target ends it.
    #[serde(default)]
    pub on_target: bool,
}

/// `[measure]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measure {
    /// The obstacle `min_distance_m` is measured to (default: the nearest
    /// obstacle at each step).
    #[serde(default)]
    pub obstacle: Option<String>,
    /// The band of the oscillation count, m (see [`crate::run::metrics`]).
    #[serde(default = "default_band")]
    pub oscillation_band_m: f64,
}

fn default_band() -> f64 {
    0.05
}

impl Default for Measure {
    fn default() -> Self {
        Self {
            obstacle: None,
            oscillation_band_m: default_band(),
        }
    }
}

/// A point to reach.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reach {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// How close the VCP must come, m.
    pub radius_m: f64,
}

/// `[target]`: what counts as reaching the target (exactly one key).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSection {
    /// The footprint's front border must cross this world line.
    #[serde(default)]
    pub cross_line: Option<String>,
    /// The VCP must pass through this world line segment (a doorway).
    #[serde(default)]
    pub pass_line: Option<String>,
    /// The VCP must come within the radius of the point.
    #[serde(default)]
    pub reach: Option<Reach>,
}

/// The target, validated.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    /// See [`TargetSection::cross_line`].
    CrossLine(String),
    /// See [`TargetSection::pass_line`].
    PassLine(String),
    /// See [`TargetSection::reach`].
    Reach(Reach),
}

fn default_trials() -> u32 {
    5
}

fn default_subjects() -> u32 {
    6
}

/// A protocol file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolFile {
    /// The protocol's name (letters, digits, `-`, `_`).
    pub name: String,
    /// What it studies.
    #[serde(default)]
    pub description: String,
    /// The scenario file, relative to the protocol file.
    pub scenario: String,
    /// The drivers' intent.
    pub intent: Intent,
    /// Subjects of a run unless `--subjects` says otherwise (1–10 000;
    /// default 6, as in Cases 1 and 2 of the thesis).
    #[serde(default = "default_subjects")]
    pub subjects: u32,
    /// Trials per condition per subject (1–100).
    #[serde(default = "default_trials")]
    pub trials_per_condition: u32,
    /// The order of the trials.
    #[serde(default)]
    pub order: Order,
    /// The conditions (1–12), in order.
    pub conditions: Vec<Condition>,
    /// What ends a trial.
    pub end: EndRule,
    /// What is measured.
    #[serde(default)]
    pub measure: Measure,
    /// What the target is.
    pub target: TargetSection,
    /// Overrides of the virtual drivers' population.
    #[serde(default)]
    pub driver: Population,
}

/// A scenario's text and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSource {
    /// The TOML text.
    pub text: String,
    /// Its label in messages (the file name).
    pub label: String,
    /// The folder its relative files are resolved in.
    pub dir: Option<PathBuf>,
}

/// One trial of the plan.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlannedTrial {
    /// The condition's index in [`Protocol::conditions`].
    pub condition: usize,
    /// The subject, from 1.
    pub subject: u32,
    /// The trial's number within its condition, from 1.
    pub trial: u32,
    /// Its place in the subject's sequence, from 1.
    pub sequence: u32,
}

/// A validated protocol with its scenario loaded.
#[derive(Debug, Clone)]
pub struct Protocol {
    /// The file as written (validated).
    pub file: ProtocolFile,
    /// Where it was read from (the label of parsed text).
    pub source: PathBuf,
    /// The scenario, its duration set to `end.max_duration_s`.
    pub scenario: Scenario,
    /// The scenario's text, as read.
    pub scenario_source: ScenarioSource,
    /// The target.
    pub target: Target,
    /// Fitted subjects (`--population`, [`crate::driver::fit::PopulationFile`]):
    /// subject `k` of a run takes the `k`-th instead of a draw.
    pub fitted: Option<Vec<crate::driver::population::SubjectParams>>,
}

fn check_name(file: &str, key: &str, name: &str) -> Result<(), ExperimentError> {
    let ok = !name.is_empty()
        && name.len() <= 40
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(protocol_err(
            file,
            key,
            format!("'{name}' must be 1–40 letters, digits, '-' or '_'"),
        ))
    }
}

/// Reads the TOML of a protocol file; an error names the byte it is at.
fn parse_file(text: &str, label: &str) -> Result<ProtocolFile, ExperimentError> {
    toml::from_str(text).map_err(|e| {
        let key = e
            .span()
            .map(|s| format!("at byte {}", s.start))
            .unwrap_or_else(|| "(file)".into());
        protocol_err(label, key, e.message().to_string())
    })
}

/// 1–10 000 subjects, 1–100 trials per condition and 1–12 conditions, each named once.
fn check_trials_and_conditions(f: &str, file: &ProtocolFile) -> Result<(), ExperimentError> {
    if !(1..=10_000).contains(&file.subjects) {
        return Err(protocol_err(
            f,
            "subjects",
            format!("must be 1–10000, got {}", file.subjects),
        ));
    }
    if !(1..=100).contains(&file.trials_per_condition) {
        return Err(protocol_err(
            f,
            "trials_per_condition",
            format!("must be 1–100, got {}", file.trials_per_condition),
        ));
    }
    if file.conditions.is_empty() || file.conditions.len() > 12 {
        return Err(protocol_err(
            f,
            "conditions",
            format!("needs 1–12 conditions, got {}", file.conditions.len()),
        ));
    }
    for (i, c) in file.conditions.iter().enumerate() {
        check_name(f, &format!("conditions[{i}].name"), &c.name)?;
        if file.conditions[..i].iter().any(|o| o.name == c.name) {
            return Err(protocol_err(
                f,
                format!("conditions[{i}].name"),
                format!("'{}' is listed twice", c.name),
            ));
        }
    }
    Ok(())
}

/// `[end]`: a longest duration in (0, 3600] s and an at-rest time shorter
/// than it.
fn check_end(f: &str, e: &EndRule) -> Result<(), ExperimentError> {
    if !(e.max_duration_s.is_finite() && e.max_duration_s > 0.0 && e.max_duration_s <= 3600.0) {
        return Err(protocol_err(
            f,
            "end.max_duration_s",
            format!("must be in (0, 3600] s, got {}", e.max_duration_s),
        ));
    }
    if let Some(r) = e.at_rest_s {
        if !(r.is_finite() && r > 0.0 && r < e.max_duration_s) {
            return Err(protocol_err(
                f,
                "end.at_rest_s",
                format!("must be in (0, max_duration_s), got {r}"),
            ));
        }
    }
    Ok(())
}

/// The scenario the file names, read by `scenario` and parsed, its
/// duration set to `end.max_duration_s` and not stopping at the path's end.
fn load_scenario(
    f: &str,
    file: &ProtocolFile,
    scenario: &dyn Fn(&str) -> Result<ScenarioSource, cwa_sim::SimError>,
) -> Result<(ScenarioSource, Scenario), ExperimentError> {
    let source = scenario(&file.scenario).map_err(|e| part_err(f, "scenario", e))?;
    let parsed = Scenario::parse(&source.text, &source.label, source.dir.as_deref())
        .map_err(|e| part_err(f, "scenario", e))?
        .with_duration(file.end.max_duration_s)
        .map_err(|e| part_err(f, "end.max_duration_s", e))?
        .with_stop_at_end(false);
    Ok((source, parsed))
}

/// The measured obstacle is one of the world's, and is given unless the
/// drivers only follow the path.
fn check_obstacle(f: &str, file: &ProtocolFile, world: &World) -> Result<(), ExperimentError> {
    if let Some(o) = &file.measure.obstacle {
        if !world.obstacles().iter().any(|ob| &ob.name == o) {
            return Err(protocol_err(
                f,
                "measure.obstacle",
                format!("the scenario has no obstacle named '{o}'"),
            ));
        }
    } else if file.intent != Intent::FollowPath {
        return Err(protocol_err(
            f,
            "measure.obstacle",
            "this intent needs the obstacle it is about",
        ));
    }
    Ok(())
}

/// The target of `[target]`: exactly one key, a line of the world or a
/// finite point with a positive radius.
fn target_of(f: &str, t: &TargetSection, world: &World) -> Result<Target, ExperimentError> {
    let target = match (&t.cross_line, &t.pass_line, &t.reach) {
        (Some(l), None, None) => Target::CrossLine(l.clone()),
        (None, Some(l), None) => Target::PassLine(l.clone()),
        (None, None, Some(r)) => {
            if ![r.x_m, r.y_m, r.radius_m].iter().all(|v| v.is_finite()) || r.radius_m <= 0.0 {
                return Err(protocol_err(
                    f,
                    "target.reach",
                    "needs finite x_m, y_m and radius_m > 0",
                ));
            }
            Target::Reach(*r)
        }
        _ => {
            return Err(protocol_err(
                f,
                "target",
                "needs exactly one of cross_line, pass_line, reach",
            ))
        }
    };
    if let Target::CrossLine(l) | Target::PassLine(l) = &target {
        if world.line(l).is_none() {
            return Err(protocol_err(
                f,
                "target",
                format!("the scenario has no line named '{l}'"),
            ));
        }
    }
    Ok(target)
}

impl Protocol {
    /// Reads and validates a protocol file and the scenario it names.
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let label = path.display().to_string();
        let text = cwa_scenario::files::read_text(path)?;
        let mut p = Self::parse(&text, &label, path.parent().unwrap_or(Path::new(".")))?;
        p.source = path.to_path_buf();
        Ok(p)
    }

    /// Parses protocol text; `label` names it in errors, `base_dir`
    /// resolves the scenario.
    pub fn parse(text: &str, label: &str, base_dir: &Path) -> Result<Self, ExperimentError> {
        Self::parse_with(text, label, &|name: &str| {
            let file = base_dir.join(name);
            let text = cwa_scenario::files::read_text(&file)?;
            Ok(ScenarioSource {
                text,
                label: file.display().to_string(),
                dir: file.parent().map(Path::to_path_buf),
            })
        })
    }

    /// Parses protocol text with `scenario` giving the text of the scenario
    /// the file names (a built-in protocol brings its own).
    pub fn parse_with(
        text: &str,
        label: &str,
        scenario: &dyn Fn(&str) -> Result<ScenarioSource, cwa_sim::SimError>,
    ) -> Result<Self, ExperimentError> {
        let file = parse_file(text, label)?;
        let f = label;
        check_name(f, "name", &file.name)?;
        check_trials_and_conditions(f, &file)?;
        check_end(f, &file.end)?;
        let band = file.measure.oscillation_band_m;
        if !(band.is_finite() && band > 0.0 && band <= 2.0) {
            return Err(protocol_err(
                f,
                "measure.oscillation_band_m",
                format!("must be in (0, 2] m, got {band}"),
            ));
        }
        file.driver.validate(f)?;
        let (source, scenario) = load_scenario(f, &file, scenario)?;
        check_obstacle(f, &file, scenario.world())?;
        let target = target_of(f, &file.target, scenario.world())?;
        Ok(Self {
            source: PathBuf::from(label),
            file,
            scenario,
            scenario_source: source,
            target,
            fitted: None,
        })
    }

    /// The conditions, in order.
    pub fn conditions(&self) -> &[Condition] {
        &self.file.conditions
    }

    /// The trials of one subject in the order they are driven.
    pub fn plan_for(&self, subject: u32) -> Vec<PlannedTrial> {
        let n = self.file.conditions.len();
        let shift = match self.file.order {
            Order::Blocked | Order::Rounds => 0,
            Order::Rotated => (subject.saturating_sub(1) as usize) % n,
        };
        let trials = self.file.trials_per_condition;
        let pairs: Vec<(usize, u32)> = if self.file.order == Order::Rounds {
            (1..=trials)
                .flat_map(|trial| (0..n).map(move |k| (k, trial)))
                .collect()
        } else {
            (0..n)
                .flat_map(|k| (1..=trials).map(move |trial| ((k + shift) % n, trial)))
                .collect()
        };
        pairs
            .into_iter()
            .zip(1..)
            .map(|((condition, trial), sequence)| PlannedTrial {
                condition,
                subject,
                trial,
                sequence,
            })
            .collect()
    }

    /// The scenario's TOML text for one condition: the file's text with
    /// `[controller] mode` set to the condition's mode, if it names one
    /// (comments are not kept). What a live session of the condition
    /// serves and records.
    pub fn scenario_text_for(&self, condition: usize) -> Result<String, ExperimentError> {
        let src = &self.scenario_source;
        let Some(mode) = self.file.conditions.get(condition).and_then(|c| c.mode) else {
            return Ok(src.text.clone());
        };
        let bad = |m: String| protocol_err(&src.label, "controller.mode", m);
        let mut t: toml::Table = src
            .text
            .parse()
            .map_err(|e: toml::de::Error| part_err(&src.label, "(file)", e))?;
        let c = t
            .entry("controller")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let Some(c) = c.as_table_mut() else {
            return Err(bad("[controller] is not a table".into()));
        };
        c.insert("mode".into(), toml::Value::String(mode.as_str().into()));
        toml::to_string(&t).map_err(encode_err("the scenario with its condition's mode"))
    }

    /// The scenario for one condition: its mode (if it names one).
    pub fn scenario_for(&self, condition: usize) -> Scenario {
        match self.file.conditions.get(condition).and_then(|c| c.mode) {
            Some(m) => self.scenario.clone().with_mode(m),
            None => self.scenario.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn protocols_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/protocols")
    }

    const GOOD: &str = r#"
name = "t"
scenario = "../scenarios/07_wall_approach.toml"
intent = "stop-at-line"
trials_per_condition = 2
[[conditions]]
name = "A"
vision = true
force_feedback = false
[[conditions]]
name = "B"
vision = false
force_feedback = true
mode = "elastic"
[end]
max_duration_s = 30.0
[measure]
obstacle = "wall"
[target]
cross_line = "target"
"#;

    fn parse(text: &str) -> Result<Protocol, ExperimentError> {
        Protocol::parse(text, "test.toml", &protocols_dir())
    }

    fn key_of(e: ExperimentError) -> String {
        match e {
            ExperimentError::Protocol { key, .. } | ExperimentError::Part { key, .. } => key,
            other => panic!("not a protocol error: {other}"),
        }
    }

    #[test]
    fn the_example_protocols_load() {
        for (f, n) in [
            ("lab-task.toml", 3),
            ("case1-wall.toml", 4),
            ("case2-obstacle.toml", 4),
        ] {
            let p = Protocol::load(&protocols_dir().join(f)).unwrap();
            assert_eq!(p.conditions().len(), n, "{f}");
            assert_eq!(
                p.file.trials_per_condition, 5,
                "{f}: 5 trials, as in the thesis"
            );
            assert_eq!(p.plan_for(1).len(), 5 * n);
        }
    }

    #[test]
    fn bad_protocols_are_refused_naming_the_key() {
        let cases = [
            (GOOD.replace("trials_per_condition = 2", "trials_per_condition = 0"), "trials_per_condition"),
            (GOOD.replace("trials_per_condition = 2", "trials_per_condition = 2\nsubjects = 0"), "subjects"),
            (GOOD.replace("name = \"B\"", "name = \"A\""), "conditions[1].name"),
            (GOOD.replace("name = \"B\"", "name = \"B C\""), "conditions[1].name"),
            (GOOD.replace("max_duration_s = 30.0", "max_duration_s = -1.0"), "end.max_duration_s"),
            (GOOD.replace("obstacle = \"wall\"", "obstacle = \"sofa\""), "measure.obstacle"),
            (GOOD.replace("cross_line = \"target\"", "cross_line = \"nowhere\""), "target"),
            (
                GOOD.replace("cross_line = \"target\"", "cross_line = \"target\"\npass_line = \"target\""),
                "target",
            ),
            (GOOD.replace("07_wall_approach", "no_such_file"), "scenario"),
            (
                format!("{GOOD}\n[driver]\nreaction_time_s = {{ mean = 0.3, sd = 0.1, min = 0.5, max = 0.2 }}\n"),
                "driver.reaction_time_s",
            ),
        ];
        for (text, key) in cases {
            assert_eq!(key_of(parse(&text).unwrap_err()), key);
        }
        // An unknown key is a parse error naming where it is.
        let e = parse(&GOOD.replace("intent =", "intnet =")).unwrap_err();
        assert!(e.to_string().contains("intnet"), "{e}");
    }

    #[test]
    fn plans_are_blocked_rotated_or_in_rounds() {
        let p = parse(GOOD).unwrap();
        let order = |s: u32, p: &Protocol| -> Vec<(usize, u32)> {
            p.plan_for(s)
                .iter()
                .map(|t| (t.condition, t.trial))
                .collect()
        };
        assert_eq!(order(2, &p), [(0, 1), (0, 2), (1, 1), (1, 2)]);
        let r = parse(&GOOD.replace(
            "trials_per_condition = 2",
            "trials_per_condition = 2\norder = \"rotated\"",
        ))
        .unwrap();
        assert_eq!(order(1, &r), [(0, 1), (0, 2), (1, 1), (1, 2)]);
        assert_eq!(order(2, &r), [(1, 1), (1, 2), (0, 1), (0, 2)]);
        let seq: Vec<u32> = r.plan_for(2).iter().map(|t| t.sequence).collect();
        assert_eq!(seq, [1, 2, 3, 4]);
        let rounds = parse(&GOOD.replace(
            "trials_per_condition = 2",
            "trials_per_condition = 2\norder = \"rounds\"",
        ))
        .unwrap();
        // Round 1 of every condition, then round 2, for every subject.
        assert_eq!(order(1, &rounds), [(0, 1), (1, 1), (0, 2), (1, 2)]);
        assert_eq!(order(3, &rounds), [(0, 1), (1, 1), (0, 2), (1, 2)]);
    }

    #[test]
    fn a_conditions_mode_reaches_its_scenario_and_its_served_text() {
        let p = parse(GOOD).unwrap();
        assert_eq!(
            p.scenario_for(0).mode(),
            Mode::Constrained,
            "the scenario's own"
        );
        assert_eq!(p.scenario_for(1).mode(), Mode::Elastic);
        let text = p.scenario_text_for(1).unwrap();
        let back = Scenario::parse(&text, "served", p.scenario_source.dir.as_deref()).unwrap();
        assert_eq!(back.mode(), Mode::Elastic);
        assert_eq!(
            back.world().obstacles().len(),
            p.scenario.world().obstacles().len()
        );
        assert_eq!(p.scenario_text_for(0).unwrap(), p.scenario_source.text);
        assert!(
            (p.scenario.sim().duration_s - 30.0).abs() < 1e-12,
            "max_duration_s"
        );
    }
}
