//! `control`: the mode arbiter and the path tracker. Declared once in
//! `rolland_navigation::control` (`impl Process for ControlState`): its parameters, ports and cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_navigation::control::ControlState>()
}
