//! The SSVEP brain-computer interface (thesis A.8 §1.3; the BCI pilot of §3.3): four lights
//! flickering at 13–16 Hz stand for "go straight ahead", "go left", "go right" and "turn
//! around"; the user looks at one, and the EEG over the visual cortex follows its frequency.
//!
//! - [`eeg`]: a synthetic EEG after the thesis's signal model, for the simulation.
//! - [`detector`]: the Bremen BCI's minimum-energy detector, block by block.
//! - [`decoder`]: blocks into commands: a light detected in `confirm` decisions in a row is
//!   one command, sent once per look.
//! - [`BciState`]: the `bci` process: `eeg/window` in, `hmi/bci` out.
//! - [`evaluation`]: accuracy, false commands and information transfer rate at an SNR.

pub mod decoder;
pub mod detector;
pub mod eeg;
pub mod evaluation;
mod process;
mod ring;

pub use decoder::BciDecoder;
pub use detector::{Decision, DetectError, DetectorParams, SsvepDetector, LIGHTS};
pub use eeg::{EegGenerator, EegParams, STIMULATION_HZ};
pub use evaluation::{evaluate, Figures, Session};
pub use process::{BciParams, BciPorts, BciState};
pub use ring::EegRing;

use rolland_messages::{BCI_AHEAD, BCI_LEFT, BCI_RIGHT, BCI_TURN_AROUND};

/// The command each light stands for (index as in [`STIMULATION_HZ`]).
pub const LIGHT_COMMANDS: [u32; LIGHTS] = [BCI_AHEAD, BCI_LEFT, BCI_RIGHT, BCI_TURN_AROUND];

/// The light of a `BCI_*` command, if it has one.
pub fn light_of(command: u32) -> Option<usize> {
    LIGHT_COMMANDS.iter().position(|&c| c == command)
}

#[cfg(test)]
mod tests;
