//! `planning`: the CBCPP: a trajectory to the goal on the distance grid, or why there is none. Declared once in
//! `rolland_navigation::planning` (`impl Process for PlanningState`): its parameters, ports and cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_navigation::planning::PlanningState>()
}
