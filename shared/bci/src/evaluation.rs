//! The BCI on its own, as a BCI study measures it: a simulated user rests their eyes, looks at
//! a randomly drawn light until its command comes (or for `look_s`), and rests again, `looks`
//! times; then looks at nothing for `idle_s`. The EEG comes from [`crate::eeg`] at the SNR, the
//! commands from the `bci` process's own step. Counted: commands of the light looked at, of
//! another, and while looking at nothing (false commands); the information transfer rate
//! after Wolpaw, over the session's whole time.

use crate::{BciParams, BciState, EegGenerator, EegParams, EegRing, LIGHTS, LIGHT_COMMANDS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rolland_messages::*;

/// How a session goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Session {
    pub looks: u32,
    /// A look that brought no command is given up after this, s.
    pub look_s: f64,
    /// Rest between looks, s; the user stops looking this long after a command came.
    pub rest_s: f64,
    pub reaction_s: f64,
    /// Looking at nothing at the end, s.
    pub idle_s: f64,
}

impl Default for Session {
    fn default() -> Self {
        Self {
            looks: 40,
            look_s: 6.0,
            rest_s: 2.0,
            reaction_s: 0.4,
            idle_s: 120.0,
        }
    }
}

/// One session's figures.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Figures {
    pub snr_db: f64,
    pub looks: u32,
    pub correct: u32,
    pub wrong: u32,
    /// Looks that brought no command.
    pub missed: u32,
    /// Commands while the user looked at nothing, and per minute of that.
    pub false_commands: u32,
    pub false_per_min: f64,
    /// `correct / (correct + wrong)` (1 without commands).
    pub accuracy: f64,
    /// From a look's start to its command, mean, s.
    pub time_to_command_s: f64,
    /// Wolpaw's bits per command at `accuracy` among four, times commands per minute of the
    /// whole session.
    pub itr_bits_per_min: f64,
}

/// Wolpaw's information per selection among `n` at accuracy `p`, bits.
pub fn wolpaw_bits(n: usize, p: f64) -> f64 {
    let n = n as f64;
    if p <= 1.0 / n {
        return 0.0;
    }
    let wrong = if p < 1.0 {
        (1.0 - p) * ((1.0 - p) / (n - 1.0)).log2()
    } else {
        0.0
    };
    n.log2() + p * p.log2() + wrong
}

struct Run {
    eeg: EegGenerator,
    ring: EegRing,
    window: Box<EegWindow>,
    bci: BciState,
    t: f64,
}

impl Run {
    /// `s` seconds looking at `light`: the commands in order, with their times.
    fn look(&mut self, light: Option<usize>, s: f64, stop_at_command: bool) -> Vec<(f64, u32)> {
        self.eeg.attend(light);
        let fs = self.eeg.params().sample_rate_hz;
        let (mut out, mut stop_at) = (Vec::new(), self.t + s);
        let mut cmd = BciCommand::default();
        while self.t < stop_at {
            for _ in 0..32 {
                self.eeg.next_sample(self.ring.next_slot());
            }
            self.t += 32.0 / fs;
            let p = self.eeg.params();
            self.ring
                .fill(&mut self.window, p.sample_rate_hz, p.channels);
            let decided = self.bci.step(&self.window, &mut cmd).unwrap_or(false);
            if decided && cmd.command != BCI_NONE {
                out.push((self.t, cmd.command));
                if stop_at_command && out.len() == 1 {
                    stop_at = stop_at.min(self.t + 0.3);
                }
            }
        }
        out
    }
}

/// A session at `snr_db`, seeded.
pub fn evaluate(snr_db: f64, session: &Session, bci: &BciParams, seed: u64) -> Figures {
    let eeg = EegParams {
        snr_db,
        ..Default::default()
    };
    let mut run = Run {
        eeg: EegGenerator::new(eeg, seed),
        ring: EegRing::default(),
        window: Box::default(),
        bci: BciState::new(*bci),
        t: 0.0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x1007);
    let mut f = Figures {
        snr_db,
        looks: session.looks,
        ..Default::default()
    };
    let (mut times, mut idle_s) = (Vec::new(), 0.0);
    for _ in 0..session.looks {
        let rest = session.rest_s + session.reaction_s;
        f.false_commands += run.look(None, rest, false).len() as u32;
        idle_s += rest;
        let light = rng.gen_range(0..LIGHTS);
        let start = run.t;
        let commands = run.look(Some(light), session.look_s, true);
        match commands.first() {
            None => f.missed += 1,
            Some(&(t, c)) if c == LIGHT_COMMANDS[light] => {
                f.correct += 1;
                times.push(t - start);
            }
            Some(_) => f.wrong += 1,
        }
    }
    let selections_s = run.t;
    f.false_commands += run.look(None, session.idle_s, false).len() as u32;
    idle_s += session.idle_s;
    let commands = f.correct + f.wrong;
    f.accuracy = if commands > 0 {
        f.correct as f64 / commands as f64
    } else {
        1.0
    };
    f.false_per_min = f.false_commands as f64 / (idle_s / 60.0);
    f.time_to_command_s = times.iter().sum::<f64>() / times.len().max(1) as f64;
    let per_min = commands as f64 / (selections_s / 60.0);
    f.itr_bits_per_min = wolpaw_bits(LIGHTS, f.accuracy) * per_min;
    f
}
