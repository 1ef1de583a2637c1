//! `bci`: the SSVEP brain-computer interface, `eeg/window` in, `hmi/bci` out. Declared once in
//! `rolland_bci` (`impl Process for BciState`): its parameters, ports and cycle.

fn main() -> std::process::ExitCode {
    rolland_shell::serve::<rolland_bci::BciState>()
}
