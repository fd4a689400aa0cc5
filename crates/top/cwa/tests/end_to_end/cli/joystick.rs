//! `cwa joystick`: a missing device or terminal is named.

use crate::support::{cwa, Run};

/// The joystick's device back ends fail before connecting, with
/// a message that names what is missing: the evdev device's path, or the
/// terminal the keyboard needs (tests run without one).
#[test]
fn a_missing_joystick_or_terminal_is_named() {
    let err = cwa()
        .args([
            "joystick",
            "--connect",
            "127.0.0.1:9",
            "--input",
            "evdev:/dev/input/event-cwa-missing",
        ])
        .fails();
    assert!(err.contains("/dev/input/event-cwa-missing"), "{err}");
    let err = cwa()
        .args([
            "joystick",
            "--connect",
            "127.0.0.1:9",
            "--input",
            "keyboard",
        ])
        .stdin(std::process::Stdio::null())
        .fails();
    assert!(err.contains("not a TTY"), "{err}");
    let err = cwa().args(["joystick", "--input", "mouse"]).fails();
    assert!(err.contains("--input mouse"), "{err}");
}
