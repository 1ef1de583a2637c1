//! `localisation`: where the chair is on the floor plan. Declared once in
//! `rolland_localisation` (`impl Process for LocalisationState`): its parameters, ports and
//! cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_localisation::LocalisationState>()
}
