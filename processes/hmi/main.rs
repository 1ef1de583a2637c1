//! `hmi`: the user interfaces (for now the scenario's scripted user). Declared once in
//! `rolland_hmi` (`impl Process for HmiState`): its parameters, ports and cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_hmi::HmiState>()
}
