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

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_messages::{topics, Census};

    /// Topics a process reads from the instant before, not from a process earlier in the
    /// order: the command the motors execute, and the supervisor's order (the runner's own).
    const FEEDBACK: [&str; 2] = [topics::CMD_SAFE.name, topics::SUPERVISOR_STOP.name];

    #[test]
    fn the_declarations_are_in_data_flow_order_and_every_read_topic_has_a_writer() {
        let declared = declarations::<Census>();
        let census: Vec<Census> = declared.iter().map(|d| d.census()).collect();
        for (i, c) in census.iter().enumerate() {
            for t in &c.reads {
                let writer = census.iter().position(|w| w.writes.contains(t));
                match (writer, FEEDBACK.contains(t)) {
                    (_, true) => {}
                    (Some(w), false) => {
                        assert!(w < i, "{t}: {} before its writer", declared[i].binary())
                    }
                    (None, false) => panic!("{t}, read by {}, has no writer", declared[i].binary()),
                }
            }
        }
        let writers_of = |t: &str| census.iter().filter(|c| c.writes.contains(&t)).count();
        assert_eq!(
            writers_of(topics::CMD_SAFE.name),
            1,
            "only safety writes cmd/safe"
        );
        let safety = declared.iter().position(|d| d.binary() == "rolland-safety");
        assert!(census[safety.unwrap()]
            .writes
            .contains(&topics::CMD_SAFE.name));
    }

    #[test]
    fn negative_control_a_reader_before_its_writer_is_seen() {
        let declared = declarations::<Census>();
        let census: Vec<Census> = declared.iter().rev().map(|d| d.census()).collect();
        let misordered = census.iter().enumerate().any(|(i, c)| {
            c.reads.iter().any(|t| {
                !FEEDBACK.contains(t)
                    && census
                        .iter()
                        .position(|w| w.writes.contains(t))
                        .is_some_and(|w| w > i)
            })
        });
        assert!(misordered, "the reversed order must break the data flow");
    }
}
