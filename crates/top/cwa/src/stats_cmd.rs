//! `cwa stats ttest2`: the two-sample t-test with MATLAB's `ttest2`
//! semantics (see `cwa_study::stats`).

use anyhow::{bail, Context, Result};
use cwa_study::stats::{ttest2, Summary, Tail, VarType};
use std::path::Path;

/// A sample from `--a`/`--b`: a file of one value a line if one exists at
/// that path, else a comma-separated list.
fn sample(arg: &str, flag: &str) -> Result<Vec<f64>> {
    let (text, from_file) = if Path::new(arg).is_file() {
        (cwa_scenario::files::read_text(Path::new(arg))?, true)
    } else {
        (arg.replace(',', "\n"), false)
    };
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let v = line.trim();
        if v.is_empty() {
            continue;
        }
        let x: f64 = v.parse().with_context(|| {
            if from_file {
                format!("{flag} {arg}:{}: {v:?} is not a number", i + 1)
            } else {
                format!("{flag}: {v:?} is not a number (give comma-separated values or a file of one value a line)")
            }
        })?;
        out.push(x);
    }
    Ok(out)
}

/// `MEAN,SD,N`.
fn summary(arg: &str, flag: &str, which: &'static str) -> Result<Summary> {
    let f: Vec<&str> = arg.split(',').map(str::trim).collect();
    let [m, s, n] = f.as_slice() else {
        bail!("{flag}: expected MEAN,SD,N, got {arg:?}");
    };
    let num = |v: &str, what: &str| -> Result<f64> {
        v.parse()
            .with_context(|| format!("{flag}: {what} {v:?} is not a number"))
    };
    let n: usize = n
        .parse()
        .with_context(|| format!("{flag}: N {n:?} is not a whole number"))?;
    Ok(Summary::given(num(m, "MEAN")?, num(s, "SD")?, n, which)?)
}

/// The options of `cwa stats ttest2` (its command-line flags).
#[derive(clap::Args)]
pub struct TTestOptions {
    /// Sample a: comma-separated values, or a file of one value a line.
    #[arg(long, allow_hyphen_values = true)]
    pub a: Option<String>,
    /// Sample b, as --a.
    #[arg(long, allow_hyphen_values = true)]
    pub b: Option<String>,
    /// Sample a as MEAN,SD,N (SD with n − 1).
    #[arg(long, allow_hyphen_values = true)]
    pub summary_a: Option<String>,
    /// Sample b as MEAN,SD,N.
    #[arg(long, allow_hyphen_values = true)]
    pub summary_b: Option<String>,
    /// both | left (mean a < mean b) | right (mean a > mean b).
    #[arg(long, default_value = "both")]
    pub tail: String,
    /// equal (pooled) | unequal (Welch–Satterthwaite).
    #[arg(long, default_value = "equal")]
    pub vartype: String,
    /// Significance level.
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub alpha: f64,
    /// Print {"t", "df", "p", "h"} as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn ttest(o: &TTestOptions) -> Result<()> {
    let side =
        |raw: &Option<String>, sum: &Option<String>, name: &'static str| -> Result<Summary> {
            match (raw, sum) {
                (Some(r), None) => Ok(Summary::of(&sample(r, &format!("--{name}"))?, name)?),
                (None, Some(s)) => summary(s, &format!("--summary-{name}"), name),
                (Some(_), Some(_)) => bail!("give --{name} or --summary-{name}, not both"),
                (None, None) => {
                    bail!("sample {name}: give --{name} VALUES|FILE or --summary-{name} MEAN,SD,N")
                }
            }
        };
    let a = side(&o.a, &o.summary_a, "a")?;
    let b = side(&o.b, &o.summary_b, "b")?;
    let tail = match o.tail.as_str() {
        "both" => Tail::Both,
        "left" => Tail::Left,
        "right" => Tail::Right,
        t => bail!("--tail {t}: expected both, left or right"),
    };
    let var = match o.vartype.as_str() {
        "equal" => VarType::Equal,
        "unequal" => VarType::Unequal,
        v => bail!("--vartype {v}: expected equal or unequal"),
    };
    let r = ttest2(a, b, tail, var, o.alpha)?;
    if o.json {
        say!(
            "{}",
            serde_json::json!({ "t": r.t, "df": r.df, "p": r.p, "h": r.h })
        );
    } else {
        let alt = match tail {
            Tail::Both => "mean a ≠ mean b",
            Tail::Right => "mean a > mean b",
            Tail::Left => "mean a < mean b",
        };
        say!(
            "a: mean {}, sd {}, n {}; b: mean {}, sd {}, n {}",
            a.mean,
            a.sd,
            a.n,
            b.mean,
            b.sd,
            b.n
        );
        say!("t = {}, df = {}, p = {}", r.t, r.df, r.p);
        if r.h == 1 {
            say!("h = 1: the null hypothesis (equal means) is rejected at alpha = {} in favour of {alt}", o.alpha);
        } else {
            say!("h = 0: the null hypothesis (equal means) is not rejected at alpha = {} (alternative: {alt})", o.alpha);
        }
    }
    Ok(())
}
