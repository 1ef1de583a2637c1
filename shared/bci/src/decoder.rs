//! From decisions to commands. A look at a light lasts seconds and is decided every half
//! second: the same light in `confirm` decisions in a row is one command, and the next
//! command needs another look (a decision for no light or another one between). A command
//! that repeats itself while the user keeps looking would stop a chair driving straight
//! ahead ("straight ahead" again stops).

/// Turns decisions into commands.
#[derive(Debug, Clone, Copy, Default)]
pub struct BciDecoder {
    confirm: u32,
    light: Option<usize>,
    run: u32,
    sent: bool,
}

impl BciDecoder {
    /// `confirm` ≥ 1 decisions in a row make a command.
    pub fn new(confirm: u32) -> Self {
        Self {
            confirm: confirm.max(1),
            ..Default::default()
        }
    }

    /// The next decision's light (or none): the command it completes, if any.
    pub fn step(&mut self, light: Option<usize>) -> Option<usize> {
        if light.is_none() || light != self.light {
            (self.light, self.run, self.sent) = (light, light.map_or(0, |_| 1), false);
        } else {
            self.run += 1;
        }
        let complete = self.light.is_some() && self.run >= self.confirm && !self.sent;
        self.sent |= complete;
        complete.then_some(self.light).flatten()
    }
}
