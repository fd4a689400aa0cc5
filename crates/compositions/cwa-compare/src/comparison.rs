//! What a comparison finds: its setting, claims, tables, figures and the
//! audit of its runs.

use serde::Deserialize;

pub use cwa_sim::plot::Figure;

/// Which presets a comparison uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Setting {
    /// The thesis's presets in its own units (`thesis-ch3`,
    /// `thesis-nonlinear`), no physical limits.
    Thesis,
    /// The `chair` presets in SI units with the chair's physical limits.
    Chair,
}

impl Setting {
    /// `thesis` or `chair`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Setting::Thesis => "thesis",
            Setting::Chair => "chair",
        }
    }
}

/// One claim of the thesis, checked on numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The claim, in words.
    pub text: String,
    /// Whether it holds at the reconstruction.
    pub holds: bool,
    /// The numbers behind the verdict.
    pub evidence: String,
}

/// A table of numbers (the grid).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Caption.
    pub caption: String,
    /// Column headers.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

/// One run's singular-region entries, for the exit-guard claim.
#[derive(Debug, Clone, PartialEq)]
pub struct RunAudit {
    /// What the run was.
    pub label: String,
    /// Whether the exit guard was on.
    pub guard: bool,
    /// Entries into the singular region (`singular_entries`).
    pub entries: u64,
    /// Steps inside it.
    pub singular_steps: u64,
    /// The most entries the guard allows: one per start, plus one per
    /// reversal of the push ([`crate::runner::push_reversals`]).
    pub allowed: u64,
}

/// Everything one comparison found.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Its name (`fig3-28`, …).
    pub name: String,
    /// Setting.
    pub setting: Setting,
    /// Heading.
    pub title: String,
    /// How the thesis's unknown parameters were reconstructed, and why.
    pub reconstruction: String,
    /// How each claim is decided: what is measured, against what
    /// independent computation, and the threshold.
    pub how: String,
    /// The claims, checked.
    pub claims: Vec<Claim>,
    /// The grid's numbers.
    pub tables: Vec<Table>,
    /// Figures.
    pub figures: Vec<Figure>,
    /// Every run's singular-region entries (the exit-guard claim).
    pub audit: Vec<RunAudit>,
}

impl Comparison {
    /// The claim whose text starts with `prefix` (for tests).
    pub fn claim(&self, prefix: &str) -> Option<&Claim> {
        self.claims.iter().find(|c| c.text.starts_with(prefix))
    }
}
