//! The one reader of the traces the project writes (`trace.csv` of
//! `cwa sim` and `cwa replay --out`, a study's `trials/*.csv`) and of the
//! poses of a recording (`session.mcap`): the studies' figures and
//! walk-through programming (`cwa path from-trace`) both read here.

use crate::SimError;
use std::path::Path;

/// The columns of a trace by the names in its header: `x_m`, `y_m`
/// (world frame, m) and, when present, `heading_rad`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TracePoses {
    /// Positions `[x, y]`, m, one per row.
    pub xy: Vec<[f64; 2]>,
    /// Headings, rad, one per row (empty when the trace has no
    /// `heading_rad` column).
    pub heading_rad: Vec<f64>,
}

fn data(file: &Path, line: usize, message: String) -> SimError {
    SimError::Data {
        file: file.display().to_string(),
        line,
        message,
    }
}

/// Reads a trace CSV: finds `x_m`, `y_m` (and `heading_rad`) by the
/// header, and reads every non-empty row. Errors name the file, the line
/// and the column: a missing column, a value that is not a finite number.
pub fn read_trace(file: &Path) -> Result<TracePoses, SimError> {
    let text = cwa_scenario::files::read_text(file)?;
    let mut lines = text.lines().enumerate();
    let Some((_, header)) = lines.next() else {
        return Err(data(file, 1, "empty file".into()));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| cols.iter().position(|c| *c == name);
    let missing = |name: &str| {
        data(
            file,
            1,
            format!("no {name} column in the header (a cwa sim trace.csv has one)"),
        )
    };
    let ix = col("x_m").ok_or_else(|| missing("x_m"))?;
    let iy = col("y_m").ok_or_else(|| missing("y_m"))?;
    let ih = col("heading_rad");
    let mut out = TracePoses::default();
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let get = |i: usize| -> Result<f64, SimError> {
            let v = f.get(i).map_or("", |s| s.trim());
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(data(
                    file,
                    n + 1,
                    format!("{} = {v:?} is not a finite number", cols[i]),
                )),
            }
        };
        out.xy.push([get(ix)?, get(iy)?]);
        if let Some(ih) = ih {
            out.heading_rad.push(get(ih)?);
        }
    }
    Ok(out)
}

/// Reads the columns `names` of a trace CSV by its header: one row of
/// values (in `names`' order) per non-empty line. Errors name the file,
/// the line and the column: a missing column, a value that is not a
/// number (NaN is read as NaN: a trace writes NaN where a value is
/// undefined, e.g. `min_clearance_m` in an empty world).
pub fn read_columns(file: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, SimError> {
    let text = cwa_scenario::files::read_text(file)?;
    let mut lines = text.lines().enumerate();
    let Some((_, header)) = lines.next() else {
        return Err(data(file, 1, "empty file".into()));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let idx = names
        .iter()
        .map(|n| {
            cols.iter()
                .position(|c| c == n)
                .ok_or_else(|| data(file, 1, format!("no {n} column in the header")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = Vec::new();
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let row = idx
            .iter()
            .map(|&i| {
                let v = f.get(i).map_or("", |s| s.trim());
                v.parse::<f64>()
                    .map_err(|_| data(file, n + 1, format!("{} = {v:?} is not a number", cols[i])))
            })
            .collect::<Result<Vec<_>, _>>()?;
        out.push(row);
    }
    Ok(out)
}

/// The trail of a trace CSV or of a recording (`.mcap`, by its
/// extension): the positions `[x, y]`, m, world frame.
pub fn read_trail(file: &Path) -> Result<Vec<[f64; 2]>, SimError> {
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    {
        return crate::recording::recorded_trail(file);
    }
    Ok(read_trace(file)?.xy)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `text` in a file `name` of a fresh folder (removed when the guard
    /// drops).
    fn write(name: &str, text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let d = tempfile::Builder::new()
            .prefix("cwa-trace-reader-")
            .tempdir()
            .unwrap();
        let f = d.path().join(name);
        std::fs::write(&f, text).unwrap();
        (d, f)
    }

    #[test]
    fn columns_are_found_by_the_header_in_any_order() {
        let (_d, f) = write(
            "a.csv",
            "t_s,y_m,heading_rad,x_m\n0,2,0.5,1\n\n0.1,4,0.25,3\n",
        );
        let t = read_trace(&f).unwrap();
        assert_eq!(t.xy, vec![[1.0, 2.0], [3.0, 4.0]]);
        assert_eq!(t.heading_rad, vec![0.5, 0.25]);
        assert_eq!(read_trail(&f).unwrap(), t.xy);
    }

    #[test]
    fn a_missing_column_or_a_bad_value_is_named_with_its_line() {
        let (_d, f) = write("b.csv", "t_s,x_m\n0,1\n");
        let e = read_trace(&f).unwrap_err().to_string();
        assert!(e.contains("b.csv:1") && e.contains("no y_m column"), "{e}");
        let (_d, f) = write("c.csv", "x_m,y_m\n0,1\n2,nan\n");
        let e = read_trace(&f).unwrap_err().to_string();
        assert!(e.contains("c.csv:3") && e.contains("y_m"), "{e}");
        let (_d, f) = write("d.csv", "");
        assert!(read_trace(&f).unwrap_err().to_string().contains("empty"));
    }
}
