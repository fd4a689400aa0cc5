//! The virtual drivers: seeded subjects that pilot a protocol in silico
//! (the condition makes the percept, one policy acts on it; a model for
//! piloting, not a claim about people), and drivers fitted to recorded
//! trials.

pub mod fit;
pub mod percept;
pub mod policy;
pub mod population;
pub mod recordings;
pub mod virtual_driver;
