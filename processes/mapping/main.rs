//! `mapping`: the evidence grid and, as often as it is read, the distance grid. Declared once in
//! `rolland_mapping` (`impl Process for MappingState`): its parameters, ports and cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_mapping::MappingState>()
}
