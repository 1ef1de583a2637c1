//! The processes of the set, as the lockstep runner and `rolland run`'s check know them.

use rolland_process::{Declaration, Declared};

/// Every process of the set, in data-flow order: within one instant of the lockstep runner
/// each runs after the processes whose outputs it reads (the simulator reads `cmd/safe` of
/// the instant before: the loop through the chair is closed by its motors).
pub fn declarations<B: rolland_messages::Bus + 'static>() -> Vec<Box<dyn Declared<B>>> {
    vec![
        Box::new(Declaration::<rolland_simulator::SimState>::new()),
        // The drivers of a real (or emulated) chair, in place of the simulator's sensors.
        Box::new(Declaration::<rolland_laser::FrontLaser>::new()),
        Box::new(Declaration::<rolland_laser::RearLaser>::new()),
        Box::new(Declaration::<rolland_imu::ImuDriver>::new()),
        // Reads cmd/safe of the instant before, as the simulator does.
        Box::new(Declaration::<rolland_base::BaseDriver>::new()),
        Box::new(Declaration::<rolland_mapping::MappingState>::new()),
        Box::new(Declaration::<rolland_routegraph::RouteGraphState>::new()),
        Box::new(Declaration::<rolland_localisation::LocalisationState>::new()),
        // Before hmi: its commands are hmi's input.
        Box::new(Declaration::<rolland_bci::BciState>::new()),
        // After mapping (the gaze target is found on the distance grid) and localisation (a
        // journey's targets are put into the odometry frame by its correction).
        Box::new(Declaration::<rolland_hmi::HmiState>::new()),
        Box::new(Declaration::<rolland_navigation::planning::PlanningState>::new()),
        Box::new(Declaration::<rolland_navigation::control::ControlState>::new()),
        Box::new(Declaration::<rolland_safety::SafetyState>::new()),
        // Last: it shows what the others made of this instant.
        Box::new(Declaration::<rolland_display::DisplayState>::new()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_messages::{topics, Census};

    /// Topics a process reads from the instant before, not from a process earlier in the
    /// order: the command the motors execute, the supervisor's order (the runner's own), the
    /// display the simulated person sees (its status and routes), a carer's request (from outside the set), the
    /// trajectory a journey watches for its target reached or blocked, the fault orders the
    /// simulator's emulated devices take (from `rolland fault`).
    const FEEDBACK: [&str; 7] = [
        topics::CMD_SAFE.name,
        topics::SUPERVISOR_STOP.name,
        topics::HMI_STATUS.name,
        topics::HMI_ROUTES.name,
        topics::HMI_REQUEST.name,
        topics::NAV_TRAJECTORY.name,
        topics::FAULT_INJECT.name,
    ];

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
