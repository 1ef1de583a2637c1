//! Runs of a deployment, seen from outside: the [`recorder`] turns what the process set
//! publishes into a [`report::Report`] (JSON) and an SVG of the run; [`lockstep`] runs the
//! whole set's step code in one process on simulated time and feeds the same recorder.

pub mod declarations;
pub mod graph_stability;
pub mod latency;
pub mod lockstep;
pub mod memory_bus;
pub mod recorder;
pub mod recording;
pub mod replay;
pub mod report;
pub mod svg;
pub mod view;

pub use declarations::declarations;
pub use rolland_supervision::supervision_for;
