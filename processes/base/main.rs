//! `base`: the base's driver (two CiA 402 drives behind an slcan adapter; `odom`). Declared
//! once in `rolland_base` (`impl Process for BaseDriver`).

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_base::BaseDriver>()
}
