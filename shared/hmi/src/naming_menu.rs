//! The head gestures' menu for naming the chair's place (thesis A.1 §8's annotation, for a
//! user who cannot type): the head tilted back twice within `open_s` while the chair stands
//! opens it; facing left or right steps through the carer's list of names, ahead gives the
//! highlighted one to the chair's place, tilted back closes it. While it is open the route
//! choice hears nothing, so the chair stays where it is being named.
//!
//! Decided where the thesis is silent: the names are a list the carer sets
//! (`[processes.hmi.params.choice] names`), as a letter-by-letter speller by nods would be
//! too slow to use; a name already given is refused (the note says so) rather than moved.

use crate::choice::UserCommand;

/// The menu's state; pure, the clock passed in.
#[derive(Debug, Clone)]
pub struct NamingMenu {
    names: Vec<String>,
    open_ns: u64,
    /// The highlighted name while open.
    open: Option<usize>,
    /// When the head was last tilted back with the chair standing.
    tilted_ns: Option<u64>,
}

impl NamingMenu {
    /// A menu of `names` (none: never opens), opened by two tilts within `open_s`.
    pub fn new(names: Vec<String>, open_s: f64) -> Self {
        Self {
            names,
            open_ns: (open_s * 1e9) as u64,
            open: None,
            tilted_ns: None,
        }
    }

    /// The highlighted name while the menu is open.
    pub fn highlighted(&self) -> Option<&str> {
        self.open.map(|i| self.names[i].as_str())
    }

    /// One command of the user: the command the route choice is to hear (none while the
    /// menu has it), and the name to give the chair's place when one was confirmed.
    pub fn step(
        &mut self,
        now_ns: u64,
        command: Option<UserCommand>,
        standing: bool,
    ) -> (Option<UserCommand>, Option<String>) {
        let Some(i) = self.open else {
            return (self.closed(now_ns, command, standing), None);
        };
        let n = self.names.len();
        match command {
            Some(UserCommand::Previous) => self.open = Some((i + n - 1) % n),
            Some(UserCommand::Next) => self.open = Some((i + 1) % n),
            Some(UserCommand::Confirm) => {
                self.open = None;
                return (None, Some(self.names[i].clone()));
            }
            Some(UserCommand::Cancel) => self.open = None,
            _ => {}
        }
        (None, None)
    }

    /// Closed: every command goes to the route choice; a second tilt back soon after the
    /// first, the chair standing, opens the menu (the first has stopped the chair already).
    fn closed(
        &mut self,
        now_ns: u64,
        command: Option<UserCommand>,
        standing: bool,
    ) -> Option<UserCommand> {
        if command != Some(UserCommand::Cancel) {
            if command.is_some() {
                self.tilted_ns = None;
            }
            return command;
        }
        let soon = self
            .tilted_ns
            .is_some_and(|t| now_ns.saturating_sub(t) <= self.open_ns);
        if soon && standing && !self.names.is_empty() {
            (self.open, self.tilted_ns) = (Some(0), None);
        } else {
            self.tilted_ns = standing.then_some(now_ns);
        }
        command
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use UserCommand::*;

    const S: u64 = 1_000_000_000;

    fn menu() -> NamingMenu {
        NamingMenu::new(vec!["bed".into(), "table".into(), "window".into()], 2.0)
    }

    #[test]
    fn two_tilts_back_open_the_menu_nods_step_and_ahead_names_the_place() {
        let mut m = menu();
        assert_eq!(m.step(0, Some(Cancel), true), (Some(Cancel), None));
        assert_eq!(m.highlighted(), None);
        assert_eq!(m.step(S, Some(Cancel), true), (Some(Cancel), None));
        assert_eq!(m.highlighted(), Some("bed"));
        // Open: the route choice hears nothing.
        assert_eq!(m.step(2 * S, Some(Previous), true), (None, None));
        assert_eq!(m.highlighted(), Some("window"));
        m.step(3 * S, Some(Next), true);
        m.step(4 * S, Some(Next), true);
        assert_eq!(m.highlighted(), Some("table"));
        assert_eq!(
            m.step(5 * S, Some(Confirm), true),
            (None, Some("table".into()))
        );
        assert_eq!(m.highlighted(), None);
        // Closed again: commands go to the route choice.
        assert_eq!(m.step(6 * S, Some(Next), true), (Some(Next), None));
    }

    #[test]
    fn the_menu_stays_closed_while_driving_or_when_the_tilts_are_far_apart() {
        // Negative controls: tilts 3 s apart, or the chair moving, or no names.
        let mut m = menu();
        m.step(0, Some(Cancel), true);
        m.step(3 * S, Some(Cancel), true);
        assert_eq!(m.highlighted(), None);
        let mut m = menu();
        m.step(0, Some(Cancel), false);
        m.step(S, Some(Cancel), false);
        assert_eq!(m.highlighted(), None);
        let mut m = menu();
        m.step(0, Some(Cancel), true);
        m.step(S / 2, Some(Next), true);
        m.step(S, Some(Cancel), true);
        assert_eq!(m.highlighted(), None, "another command between the tilts");
        let mut m = NamingMenu::new(Vec::new(), 2.0);
        m.step(0, Some(Cancel), true);
        m.step(S, Some(Cancel), true);
        assert_eq!(m.highlighted(), None);
        // Open, a tilt back closes it without naming.
        let mut m = menu();
        m.step(0, Some(Cancel), true);
        m.step(S, Some(Cancel), true);
        assert_eq!(m.step(2 * S, Some(Cancel), true), (None, None));
        assert_eq!(m.highlighted(), None);
    }
}
