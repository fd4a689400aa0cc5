//! `cwa joystick` driven by a script: the script written to a test's
//! folder, and the command that connects it with the run's token.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A joystick script (`rate_hz`, `duration_s`, `keyframes`, `at_end`)
/// written to `dir/name`: its path.
pub fn script(dir: &Path, name: &str, toml: &str) -> PathBuf {
    let f = dir.join(name);
    std::fs::write(&f, toml).unwrap();
    f
}

/// `cwa joystick --connect LINK --input script:SCRIPT` with `token` in
/// `CWA_TOKEN`; more flags may follow.
pub fn joystick(link: &str, token: &str, script: &Path) -> Command {
    let mut c = super::cwa();
    c.args(["joystick", "--connect", link, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", token);
    c
}
