//! The per-cycle logic of every Rolland process, as pure step functions over inputs and state.
//!
//! Each module holds one process's state and a `step` that takes that cycle's inputs (the
//! newest message of each topic, or `None`) and the time, and returns what to publish. No I/O
//! and no clock: the process shells under `processes/` feed them from iceoryx2, the lockstep
//! runner feeds them from a simulated bus on simulated time — the same code either way.

pub mod control;
pub mod hmi;
pub mod mapping;
pub mod params;
pub mod planning;
pub mod process;
pub mod safety;
pub mod scenario;
pub mod sim;

use process::{Declaration, Declared};

/// Every process of the set, in data-flow order: within one instant of the lockstep runner
/// each runs after the processes whose outputs it reads (the simulator reads `cmd/safe` of
/// the instant before: the loop through the chair is closed by its motors).
pub fn declarations<B: rolland_messages::Bus + 'static>() -> Vec<Box<dyn Declared<B>>> {
    vec![
        Box::new(Declaration::<sim::SimState>::new()),
        Box::new(Declaration::<hmi::HmiState>::new()),
        Box::new(Declaration::<mapping::MappingState>::new()),
        Box::new(Declaration::<planning::PlanningState>::new()),
        Box::new(Declaration::<control::ControlState>::new()),
        Box::new(Declaration::<safety::SafetyState>::new()),
    ]
}

/// Age of a stamped input at `now`, in ns (0 for stamps from the future).
pub fn age_ns(now_ns: u64, stamp_ns: u64) -> u64 {
    now_ns.saturating_sub(stamp_ns)
}

/// Seconds to nanoseconds.
pub fn ns(s: f64) -> u64 {
    (s * 1e9).max(0.0) as u64
}
