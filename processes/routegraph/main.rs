//! `routegraph`: the local Voronoi graph of every distance grid. Declared once in
//! `rolland_routegraph` (`impl Process for RouteGraphState`): its parameters, ports and cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_routegraph::RouteGraphState>()
}
