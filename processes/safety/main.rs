//! `safety`: the virtual-sensor check; the only publisher of `cmd/safe`. Declared once in
//! `rolland_safety` (`impl Process for SafetyState`): its parameters, ports and cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_safety::SafetyState>()
}
