//! The help: the scenario format, every comparison and every preset.

use crate::support::{cwa, Run};

#[test]
fn help_documents_the_scenario_format() {
    let help = cwa().args(["sim", "--help"]).ok();
    for word in [
        "SCENARIO FORMAT",
        "[path]",
        "[start]",
        "[controller]",
        "keyframes",
        "thesis-ch3",
        "half_width_deg",
        "trace.csv",
    ] {
        assert!(help.contains(word), "help lacks {word}");
    }
}

/// The help lists every comparison and every preset, so that it
/// cannot drift from the code.
#[test]
fn help_lists_every_comparison_and_preset() {
    let text = cwa().args(["compare", "--help"]).ok();
    for name in cwa_compare::COMPARISONS {
        assert!(text.contains(name), "compare --help lacks {name}");
    }
    let text = cwa().args(["sim", "--help"]).ok();
    for name in cwa_control::PRESET_NAMES {
        assert!(text.contains(name), "sim --help lacks {name}");
    }
    let page = |name: &str| {
        std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../../docs")
                .join(name),
        )
        .unwrap()
    };
    let (comparisons, controller) = (page("COMPARISONS.md"), page("CONTROLLER.md"));
    for name in cwa_compare::COMPARISONS {
        assert!(
            comparisons.contains(name),
            "docs/COMPARISONS.md lacks {name}"
        );
    }
    for name in cwa_control::PRESET_NAMES {
        assert!(controller.contains(name), "docs/CONTROLLER.md lacks {name}");
    }
}
