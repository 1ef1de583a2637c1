//! `display`: the chair's screen, a web page served live (not critical: the chair drives
//! without it). Declared once in `rolland_display` (`impl Process for DisplayState`).

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_display::DisplayState>()
}
