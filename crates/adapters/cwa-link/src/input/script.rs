//! `--input script:FILE`: a scripted stick, keyframes held until the next.

use super::{InputError, Sample, StickScale, StickSource};
use serde::Deserialize;

/// What a script does when its `duration_s` is over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AtEnd {
    /// Send neutral until stopped.
    Neutral,
    /// Keep sending the last value until stopped.
    Hold,
    /// Keep the connection open and send nothing more (the server then
    /// finds the input stale) until stopped.
    Silent,
    /// Close the connection and exit.
    Disconnect,
}

pub use cwa_runtime::script::Keyframe as Key;
use cwa_runtime::script::{check_keyframes, value_at, Interpolation};

/// A scripted stick (`--input script:FILE`).
///
/// ```toml
/// rate_hz = 50
/// duration_s = 10
/// keyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 1, fx = 6, fy = 0 }]
/// at_end = "neutral"
/// ```
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Script {
    /// Frames a second, in [50, 1000].
    pub rate_hz: f64,
    /// Length of the script, s, in (0, 86 400].
    pub duration_s: f64,
    /// Keyframes in strictly increasing time, each held until the next.
    pub keyframes: Vec<Key>,
    /// What happens at `duration_s`.
    pub at_end: AtEnd,
}

impl Script {
    /// Parses and checks a script; errors name the file and the key.
    pub fn parse(text: &str, label: &str) -> Result<Self, String> {
        let s: Script = toml::from_str(text).map_err(|e| format!("{label}: {}", e.message()))?;
        if !(s.rate_hz.is_finite() && (50.0..=1000.0).contains(&s.rate_hz)) {
            return Err(format!(
                "{label}: rate_hz: must be in [50, 1000] Hz, got {}",
                s.rate_hz
            ));
        }
        if !(s.duration_s.is_finite() && s.duration_s > 0.0 && s.duration_s <= 86_400.0) {
            return Err(format!(
                "{label}: duration_s: must be in (0, 86400] s, got {}",
                s.duration_s
            ));
        }
        // Stick values up to 1e6 here; the welcome's full stick is checked
        // before the script drives (`check_scale`).
        check_keyframes(&s.keyframes, 86_400.0, 1e6).map_err(|e| format!("{label}: {e}"))?;
        Ok(s)
    }

    /// Checks every keyframe against the controller's full stick (the
    /// welcome's `fx_max`, `fy_max`): a script that would send a frame the
    /// server refuses is refused before it drives.
    pub fn check_scale(&self, scale: StickScale, label: &str) -> Result<(), String> {
        for (i, k) in self.keyframes.iter().enumerate() {
            for (name, v, max) in [("fx", k.fx, scale.fx_max), ("fy", k.fy, scale.fy_max)] {
                if v.abs() > max * (1.0 + 1e-9) {
                    return Err(format!(
                        "{label}: keyframes[{i}].{name} = {v} is beyond the controller's full \
                         stick ±{max}; nothing was sent"
                    ));
                }
            }
        }
        Ok(())
    }

    /// The stick at `t_s` (neutral before the first keyframe).
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        let v = value_at(&self.keyframes, Interpolation::Hold, t_s);
        (v.fx, v.fy)
    }
}

impl StickSource for ScriptSource {
    fn rate_hz(&self) -> f64 {
        self.script.rate_hz
    }

    fn welcome(&mut self, scale: StickScale) -> Result<(), InputError> {
        self.script
            .check_scale(scale, "the script")
            .map_err(InputError)
    }

    fn sample(&mut self, t_s: f64) -> Result<Sample, InputError> {
        if t_s < self.script.duration_s {
            self.last = self.script.at(t_s);
            return Ok(Sample::Stick(self.last.0, self.last.1));
        }
        Ok(match self.script.at_end {
            AtEnd::Neutral => Sample::Stick(0.0, 0.0),
            AtEnd::Hold => Sample::Stick(self.last.0, self.last.1),
            AtEnd::Silent => Sample::Silent,
            AtEnd::Disconnect => Sample::Disconnect,
        })
    }
}

/// A [`Script`] played as a stick source.
#[derive(Debug, Clone)]
pub struct ScriptSource {
    script: Script,
    last: (f64, f64),
}

impl ScriptSource {
    /// Plays `script` from its start.
    pub fn new(script: Script) -> Self {
        Self {
            script,
            last: (0.0, 0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_are_checked_and_held() {
        let s = Script::parse(
            "rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 1, fx = 6, fy = -2 }]\nat_end = \"hold\"\n",
            "s.toml",
        )
        .unwrap();
        assert_eq!(s.at(0.5), (0.0, 0.0));
        assert_eq!(s.at(2.0), (6.0, -2.0));
        let mut src = ScriptSource::new(s);
        assert_eq!(src.sample(2.0).unwrap(), Sample::Stick(6.0, -2.0));
        // Past duration_s, "hold" keeps the last value.
        assert_eq!(src.sample(9.0).unwrap(), Sample::Stick(6.0, -2.0));
        // Beyond the welcome's full stick: refused before driving.
        let s = Script::parse(
            "rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 1, fx = 11, fy = 0 }]\nat_end = \"hold\"\n",
            "s.toml",
        )
        .unwrap();
        let scale = StickScale {
            fx_max: 10.0,
            fy_max: 10.0,
        };
        let e = ScriptSource::new(s.clone()).welcome(scale).unwrap_err().0;
        assert!(
            e.contains("keyframes[1].fx = 11") && e.contains("±10"),
            "{e}"
        );
        assert!(s
            .check_scale(
                StickScale {
                    fx_max: 11.0,
                    fy_max: 1.0
                },
                "s"
            )
            .is_ok());
        for (bad, key) in [
            ("rate_hz = 10\nduration_s = 3\nkeyframes = []\nat_end = \"hold\"\n", "rate_hz"),
            ("rate_hz = 50\nduration_s = nan\nkeyframes = []\nat_end = \"hold\"\n", "duration_s"),
            ("rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 1, fx = 0, fy = 0 }, { t_s = 0.5, fx = 0, fy = 0 }]\nat_end = \"hold\"\n", "keyframes[1].t_s"),
            ("rate_hz = 50\nduration_s = 3\nkeyframes = []\nat_end = \"explode\"\n", "unknown variant"),
        ] {
            let e = Script::parse(bad, "s.toml").unwrap_err();
            assert!(e.contains("s.toml") && e.contains(key), "{e}");
        }
    }
}
