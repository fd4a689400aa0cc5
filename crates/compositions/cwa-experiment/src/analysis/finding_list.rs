//! The list of the thesis's findings ([`crate::analysis::findings::Finding`]), each
//! with its thesis value looked up in the fixture ([`crate::analysis::thesis_data`]):
//! the lab task's (section 3.8.6), Case 1's (5.5.2) and Case 2's (5.5.3).

use crate::analysis::findings::{Comparison, Finding, ThesisValue, CASE1, CASE2, LAB_TASK};
use crate::analysis::thesis_data::ThesisData;
use crate::error::ExperimentError;

/// What a finding needs of the fixture, found or refused by name.
struct Lookup<'a>(&'a ThesisData);

impl Lookup<'_> {
    fn missing(what: String) -> ExperimentError {
        ExperimentError::Data {
            file: "crates/compositions/cwa-experiment/data/thesis.toml".into(),
            line: 0,
            message: format!("{what} is missing"),
        }
    }
    fn printed(&self, id: &str) -> Result<String, ExperimentError> {
        let p = self
            .0
            .p_value(id)
            .ok_or_else(|| Self::missing(format!("p_values {id}")))?;
        Ok(if p.printed.is_empty() {
            "no p printed".into()
        } else {
            p.printed.clone()
        })
    }
    fn mean_diff(&self, table: &str, a: &str, b: &str) -> Result<(f64, f64), ExperimentError> {
        let m = |c: &str| {
            self.0
                .row(table, c)
                .map(|r| r.mean)
                .ok_or_else(|| Self::missing(format!("table {table} row {c}")))
        };
        Ok((m(a)?, m(b)?))
    }
    fn sds(&self, table: &str, a: &str, b: &str) -> Result<ThesisValue, ExperimentError> {
        let sd = |c: &str| {
            self.0
                .row(table, c)
                .map(|r| r.sd)
                .ok_or_else(|| Self::missing(format!("table {table} row {c}")))
        };
        let (x, y) = (sd(a)?, sd(b)?);
        Ok(ThesisValue {
            statistic: Some(x / y),
            text: format!("SD {x} vs {y}"),
        })
    }
    fn counts(
        &self,
        protocol: &str,
        metric: &str,
        a: &str,
        b: &str,
    ) -> Result<ThesisValue, ExperimentError> {
        let c = |c: &str| {
            self.0
                .count(protocol, metric, c)
                .ok_or_else(|| Self::missing(format!("counts {protocol} {metric} {c}")))
        };
        let (x, y) = (c(a)?, c(b)?);
        Ok(ThesisValue {
            statistic: Some(f64::from(x.count) - f64::from(y.count)),
            text: format!("{} vs {} of {}", x.count, y.count, x.of),
        })
    }
    fn zero(&self, protocol: &str, metric: &str, a: &str) -> Result<ThesisValue, ExperimentError> {
        let x = self
            .0
            .count(protocol, metric, a)
            .ok_or_else(|| Self::missing(format!("counts {protocol} {metric} {a}")))?;
        Ok(ThesisValue {
            statistic: Some(f64::from(x.count)),
            text: format!("{} of {}", x.count, x.of),
        })
    }
    fn lab_time(&self, a: &str, b: &str, id: &str) -> Result<ThesisValue, ExperimentError> {
        let m = |c: &str| {
            self.0
                .lab_mean("travel_time_s", c)
                .ok_or_else(|| Self::missing(format!("lab_means travel_time_s {c}")))
        };
        let (x, y) = (m(a)?, m(b)?);
        Ok(ThesisValue {
            statistic: Some(x - y),
            text: format!("{x} vs {y} s, {}", self.printed(id)?),
        })
    }
    fn lab_p(&self, figure: &str, id: &str) -> Result<ThesisValue, ExperimentError> {
        Ok(ThesisValue {
            statistic: None,
            text: format!("{figure}, {}", self.printed(id)?),
        })
    }
    fn oscillations(&self, a: &str, b: &str, id: &str) -> Result<ThesisValue, ExperimentError> {
        let (x, y) = self.mean_diff("5.3", a, b)?;
        Ok(ThesisValue {
            statistic: Some(x - y),
            text: format!("{x:.1} vs {y:.1}, {}", self.printed(id)?),
        })
    }
}

#[allow(clippy::too_many_arguments)]
fn finding(
    id: &'static str,
    statement: &'static str,
    source: &'static str,
    protocol: &'static str,
    metric: &'static str,
    a: &'static [&'static str],
    b: &'static [&'static str],
    comparison: Comparison,
    thesis: ThesisValue,
) -> Finding {
    Finding {
        id,
        statement,
        source,
        protocol,
        metric,
        a,
        b,
        comparison,
        thesis,
    }
}

const FM: &[&str] = &["FM"];
const CM: &[&str] = &["CM"];
const EM: &[&str] = &["EM"];
const MODES: &[&str] = &["FM", "CM", "EM"];
const TY1: &[&str] = &["Ty1"];
const TY2: &[&str] = &["Ty2"];
const TY3: &[&str] = &["Ty3"];
const TY4: &[&str] = &["Ty4"];

/// The lab task's findings (section 3.8.6, Figs. 3.30–3.31): travel
/// time here, then [`lab_task_moves`].
fn lab_task(l: &Lookup) -> Result<Vec<Finding>, ExperimentError> {
    use Comparison::*;
    let s = "section 3.8.6";
    let t = "travel_time_s";
    let mut out = vec![
        finding(
            "lab-time-cm-fm",
            "Travel time is shorter in CM than in FM",
            s,
            LAB_TASK,
            t,
            CM,
            FM,
            MeanLess,
            l.lab_time("CM", "FM", "3.8-time-cm-fm")?,
        ),
        finding(
            "lab-time-em-fm",
            "Travel time is shorter in EM than in FM",
            s,
            LAB_TASK,
            t,
            EM,
            FM,
            MeanLess,
            l.lab_time("EM", "FM", "3.8-time-em-fm")?,
        ),
        finding(
            "lab-time-cm-em",
            "Travel time is not different in CM and EM",
            s,
            LAB_TASK,
            t,
            CM,
            EM,
            MeanNotDifferent,
            l.lab_time("CM", "EM", "3.8-time-cm-em")?,
        ),
    ];
    out.extend(lab_task_moves(l)?);
    Ok(out)
}

/// The lab task's findings on joystick move between modes (section
/// 3.8.6, Figs. 3.30–3.31), then [`lab_task_trends`].
fn lab_task_moves(l: &Lookup) -> Result<Vec<Finding>, ExperimentError> {
    use Comparison::*;
    let (p, n) = ("parallel_move", "normal_move");
    let fig30 = "section 3.8.6, Fig. 3.30";
    let fig31 = "section 3.8.6, Fig. 3.31";
    let mut out = vec![
        finding(
            "lab-parallel-em-fm",
            "Parallel joystick move is smaller in EM than in FM",
            fig30,
            LAB_TASK,
            p,
            EM,
            FM,
            MeanLess,
            l.lab_p("Fig. 3.30", "3.8-parallel-em-fm")?,
        ),
        finding(
            "lab-parallel-cm-fm",
            "Parallel joystick move is smaller in CM than in FM",
            fig30,
            LAB_TASK,
            p,
            CM,
            FM,
            MeanLess,
            l.lab_p("Fig. 3.30", "3.8-parallel-cm-fm")?,
        ),
        finding(
            "lab-parallel-cm-em",
            "Parallel joystick move is not different in CM and EM",
            fig30,
            LAB_TASK,
            p,
            CM,
            EM,
            MeanNotDifferent,
            l.lab_p("Fig. 3.30", "3.8-parallel-cm-em")?,
        ),
        finding(
            "lab-normal-em-fm",
            "Normal joystick move is smaller in EM than in FM",
            fig31,
            LAB_TASK,
            n,
            EM,
            FM,
            MeanLess,
            l.lab_p("Fig. 3.31", "3.8-normal-em-fm")?,
        ),
        finding(
            "lab-normal-cm-fm",
            "Normal joystick move is smaller in CM than in FM",
            fig31,
            LAB_TASK,
            n,
            CM,
            FM,
            MeanLess,
            l.lab_p("Fig. 3.31", "3.8-normal-cm-fm")?,
        ),
        finding(
            "lab-normal-cm-em",
            "Normal joystick move is not different in CM and EM",
            fig31,
            LAB_TASK,
            n,
            CM,
            EM,
            MeanNotDifferent,
            l.lab_p("Fig. 3.31", "3.8-normal-cm-em")?,
        ),
    ];
    out.extend(lab_task_trends(l)?);
    Ok(out)
}

/// The lab task's findings on practice and collisions (section 3.8.6,
/// Figs. 3.30–3.31).
fn lab_task_trends(l: &Lookup) -> Result<Vec<Finding>, ExperimentError> {
    use Comparison::*;
    let (p, n) = ("parallel_move", "normal_move");
    let fig30 = "section 3.8.6, Fig. 3.30";
    let fig31 = "section 3.8.6, Fig. 3.31";
    let trend = |fig: &str| ThesisValue {
        statistic: None,
        text: format!("decreasing in {fig}"),
    };
    let lab = &l.0.lab_task;
    let all = lab.subjects * lab.rounds * lab.order.len() as u32;
    Ok(vec![
        finding(
            "lab-parallel-trend",
            "Parallel joystick move decreases with the trial number (all modes)",
            fig30,
            LAB_TASK,
            p,
            MODES,
            &[],
            DecreasesWithTrial,
            trend("Fig. 3.30"),
        ),
        finding(
            "lab-normal-trend",
            "Normal joystick move decreases with the trial number (all modes)",
            fig31,
            LAB_TASK,
            n,
            MODES,
            &[],
            DecreasesWithTrial,
            trend("Fig. 3.31"),
        ),
        finding(
            "lab-no-collision",
            "No trial collides (all modes)",
            "section 3.8.6",
            LAB_TASK,
            "collided",
            MODES,
            &[],
            CountZero,
            ThesisValue {
                statistic: Some(f64::from(lab.collisions)),
                text: format!("{} of {all}", lab.collisions),
            },
        ),
    ])
}

/// Case 1's findings (section 5.5.2, Table 5.1, Figs. 5.17–5.18).
fn case1(l: &Lookup) -> Result<Vec<Finding>, ExperimentError> {
    use Comparison::*;
    let r = "section 5.5.2, Results 1";
    let sd = "section 5.5.2, Results 2; Table 5.1";
    let d = "min_distance_m";
    Ok(vec![
        finding(
            "case1-collisions-ty2-ty1",
            "Force feedback alone (Ty2) collides with the wall less often than neither (Ty1)",
            r,
            CASE1,
            "collided",
            TY2,
            TY1,
            CountLess,
            l.counts(CASE1, "collided", "Ty2", "Ty1")?,
        ),
        finding(
            "case1-no-collision-ty2",
            "No Ty2 trial collides with the wall",
            r,
            CASE1,
            "collided",
            TY2,
            &[],
            CountZero,
            l.zero(CASE1, "collided", "Ty2")?,
        ),
        finding(
            "case1-unreached-ty2-ty1",
            "Ty2 misses the target line less often than Ty1",
            r,
            CASE1,
            "target_unreached",
            TY2,
            TY1,
            CountLess,
            l.counts(CASE1, "target_unreached", "Ty2", "Ty1")?,
        ),
        finding(
            "case1-sd-ty2-ty1",
            "The SD of the shortest distance is smaller in Ty2 than in Ty1",
            sd,
            CASE1,
            d,
            TY2,
            TY1,
            SdLess,
            l.sds("5.1", "Ty2", "Ty1")?,
        ),
        finding(
            "case1-sd-ty2-ty4",
            "The SD of the shortest distance is not much different in Ty2 and Ty4",
            sd,
            CASE1,
            d,
            TY2,
            TY4,
            SdNotDifferent,
            l.sds("5.1", "Ty2", "Ty4")?,
        ),
        finding(
            "case1-sd-ty3-ty4",
            "The SD of the shortest distance is much smaller in Ty3 than in Ty4",
            sd,
            CASE1,
            d,
            TY3,
            TY4,
            SdLess,
            l.sds("5.1", "Ty3", "Ty4")?,
        ),
    ])
}

/// Case 2's findings (section 5.5.3, Tables 5.2–5.4, Figs. 5.21–5.22).
fn case2(l: &Lookup) -> Result<Vec<Finding>, ExperimentError> {
    use Comparison::*;
    let r = "section 5.5.3, Results 1";
    let sd = "section 5.5.3, Results 2; Table 5.2";
    let osc = "section 5.5.3; Tables 5.3, 5.4";
    let (d, o) = ("min_distance_m", "oscillations");
    Ok(vec![
        finding(
            "case2-collisions-ty2-ty1",
            "Force feedback alone (Ty2) collides with the obstacle less often than neither (Ty1)",
            r,
            CASE2,
            "collided",
            TY2,
            TY1,
            CountLess,
            l.counts(CASE2, "collided", "Ty2", "Ty1")?,
        ),
        finding(
            "case2-no-collision-ty2",
            "No Ty2 trial collides with the obstacle",
            r,
            CASE2,
            "collided",
            TY2,
            &[],
            CountZero,
            l.zero(CASE2, "collided", "Ty2")?,
        ),
        finding(
            "case2-sd-ty2-ty1",
            "The SD of the shortest distance is smaller in Ty2 than in Ty1",
            sd,
            CASE2,
            d,
            TY2,
            TY1,
            SdLess,
            l.sds("5.2", "Ty2", "Ty1")?,
        ),
        finding(
            "case2-sd-ty2-ty4",
            "The SD of the shortest distance is not clearly different in Ty2 and Ty4",
            sd,
            CASE2,
            d,
            TY2,
            TY4,
            SdNotDifferent,
            l.sds("5.2", "Ty2", "Ty4")?,
        ),
        finding(
            "case2-osc-ty2-ty3",
            "Mean oscillations are not different in Ty2 and Ty3",
            osc,
            CASE2,
            o,
            TY2,
            TY3,
            MeanNotDifferent,
            l.oscillations("Ty2", "Ty3", "5.4-ty2-ty3")?,
        ),
        finding(
            "case2-osc-ty4-ty2",
            "Mean oscillations are smaller in Ty4 than in Ty2",
            osc,
            CASE2,
            o,
            TY4,
            TY2,
            MeanLess,
            l.oscillations("Ty4", "Ty2", "5.4-ty4-ty2")?,
        ),
        finding(
            "case2-osc-ty4-ty3",
            "Mean oscillations are smaller in Ty4 than in Ty3",
            osc,
            CASE2,
            o,
            TY4,
            TY3,
            MeanLess,
            l.oscillations("Ty4", "Ty3", "5.4-ty4-ty3")?,
        ),
    ])
}

/// Every finding: the lab task's, then Case 1's, then Case 2's. Errors
/// name a fixture entry a finding needs and does not find.
pub(crate) fn all(data: &ThesisData) -> Result<Vec<Finding>, ExperimentError> {
    let l = Lookup(data);
    let mut all = lab_task(&l)?;
    all.extend(case1(&l)?);
    all.extend(case2(&l)?);
    Ok(all)
}

/// Every finding of the thesis's user studies, built from `data`: the lab
/// task's, then Case 1's, then Case 2's. Errors name a fixture entry a
/// finding needs and does not find.
pub fn findings(data: &ThesisData) -> Result<Vec<Finding>, ExperimentError> {
    all(data)
}

/// The findings of `protocol` (by its name).
pub fn findings_of(data: &ThesisData, protocol: &str) -> Result<Vec<Finding>, ExperimentError> {
    Ok(findings(data)?
        .into_iter()
        .filter(|f| f.protocol == protocol)
        .collect())
}
