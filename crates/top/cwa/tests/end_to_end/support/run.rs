//! Running a command (`cwa` mostly) to its end and checking how it
//! ended: [`Run::ok`] when it must succeed, [`Run::fails`] when it must
//! not, [`Run::exits`] for one exit code. Each prints the command and
//! what it said when it did not end as expected.

use std::process::{Command, ExitStatus};

/// How a finished command ended: its status and what it printed.
#[derive(Debug)]
pub struct Outcome {
    /// The exit status.
    pub status: ExitStatus,
    /// The standard output, as text.
    pub stdout: String,
    /// The standard error, as text.
    pub stderr: String,
}

/// A command run to its end, its ending checked.
pub trait Run {
    /// Runs it to its end: how it ended, unchecked.
    fn outcome(&mut self) -> Outcome;

    /// Runs it, which must succeed: its standard output.
    fn ok(&mut self) -> String;

    /// Runs it, which must fail (exit non-zero): its standard error.
    fn fails(&mut self) -> String;

    /// Runs it, which must exit with `code`: how it ended.
    fn exits(&mut self, code: i32) -> Outcome;
}

impl Run for Command {
    fn outcome(&mut self) -> Outcome {
        let o = self
            .output()
            .unwrap_or_else(|e| panic!("{self:?} did not start: {e}"));
        Outcome {
            status: o.status,
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        }
    }

    fn ok(&mut self) -> String {
        let o = self.outcome();
        assert!(
            o.status.success(),
            "{self:?} ended with {}:\n{}{}",
            o.status,
            o.stdout,
            o.stderr
        );
        o.stdout
    }

    fn fails(&mut self) -> String {
        let o = self.outcome();
        assert!(
            !o.status.success(),
            "{self:?} succeeded, where it must fail:\n{}{}",
            o.stdout,
            o.stderr
        );
        o.stderr
    }

    fn exits(&mut self, code: i32) -> Outcome {
        let o = self.outcome();
        assert_eq!(
            o.status.code(),
            Some(code),
            "{self:?}:\n{}{}",
            o.stdout,
            o.stderr
        );
        o
    }
}
