//! The study pipeline: the design of experiments of each strategy ([`crate::batch::design`]),
//! the batch of solves, the surrogate fit, the maps and the comparison; and the studies built
//! on a saved one: the MECO dispersion ([`dispersion`]) and adaptive infill ([`refine`]).

pub mod bench;
pub mod dispersion;
pub use crate::batch::design;
pub mod fit;
pub mod maps;
pub mod record;
pub mod refine;
pub mod run;
pub mod solve;
pub mod trajectories;

pub use design::{Sample, StudyDesign};
pub use record::SolveRecord;
pub use solve::StudySolver;
