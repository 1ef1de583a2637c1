//! The route choice as an input of hmi: the user's commands from the head gestures or the BCI
//! (`hmi/bci`), turned into the chooser's, the chooser's goal driven by planning. A faulty
//! head tracker or a silent BCI stops the chair: a user who cannot be heard must not be
//! driven.

use crate::choice::{ChoiceMode, ChoiceOutcome, ChoiceParams, RouteChooser, UserCommand};
use crate::gestures::{Gesture, HeadGestures};
use crate::naming_menu::NamingMenu;
use crate::HmiInputs;
use rolland_head::gesture::Direction;
use rolland_head::{HeadJoystick, JoystickStatus};
use rolland_messages::*;
use rolland_routegraph::directional::Command;

/// The BCI decides every 0.5 s: this long (three decisions) without one, it is taken for
/// dead, ns.
pub const BCI_SILENT_NS: u64 = 1_500_000_000;

pub enum ChoiceSource {
    Head(Box<HeadGestures>),
    Bci { last_stamp_ns: u64 },
}

pub struct ChoiceInput {
    chooser: RouteChooser,
    mode: ChoiceMode,
    source: ChoiceSource,
    last: Option<UserCommand>,
    commands: u32,
    outcome: ChoiceOutcome,
    menu: NamingMenu,
    /// A name the menu gave the chair's place, for the hmi to put on the floor plan.
    named: Option<String>,
}

impl ChoiceInput {
    /// `head` is the joystick the gestures come from, if the source is the head.
    pub fn new(p: &ChoiceParams, head: Option<HeadGestures>) -> Result<Self, String> {
        let (mode, bci) = p.check()?;
        let source = match (bci, head) {
            (true, _) => ChoiceSource::Bci { last_stamp_ns: 0 },
            (false, Some(h)) => ChoiceSource::Head(Box::new(h)),
            (false, None) => return Err("choice.source: `head` needs the head tracker".into()),
        };
        Ok(Self {
            chooser: RouteChooser::new(mode, p.clone()),
            mode,
            source,
            last: None,
            commands: 0,
            outcome: ChoiceOutcome::default(),
            menu: NamingMenu::new(p.names.clone(), p.menu_open_s),
            named: None,
        })
    }

    pub fn calibrate(&mut self) {
        if let ChoiceSource::Head(h) = &mut self.source {
            h.calibrate();
        }
    }

    /// The name the user gave the chair's place from the menu, once.
    pub fn take_named(&mut self) -> Option<String> {
        self.named.take()
    }

    /// The goal being driven to (or the last one, withdrawn), republished every cycle.
    pub fn goal(&self) -> Option<NavGoal> {
        self.outcome.goal
    }

    /// One cycle: the user's command, the chooser's step, the status; the sensor stamp of
    /// the input.
    pub fn step(&mut self, now_ns: u64, inputs: &HmiInputs, status: &mut HmiStatus) -> u64 {
        let (command, origin_ns) = self.command(now_ns, inputs, status);
        if let Some(c) = command {
            (self.last, self.commands) = (Some(c), self.commands + 1);
        }
        let still = inputs
            .odom
            .is_some_and(|o| o.v.abs() < 0.05 && o.omega.abs() < 0.1);
        let standing = still && self.outcome.chosen.is_none();
        let (command, named) = self.menu.step(now_ns, command, standing);
        self.named = named.or(self.named.take());
        status.menu = Name::new(self.menu.highlighted().unwrap_or(""));
        self.outcome = self.chooser.step(
            now_ns,
            inputs.routes,
            inputs.odom,
            inputs.trajectory,
            command,
        );
        status.input = INPUT_CHOICE;
        status.highlighted = self.outcome.highlighted.unwrap_or_default();
        status.chosen = self.outcome.chosen.unwrap_or_default();
        status.choice_note = self.outcome.note;
        status.choice_command = self.last.map_or(0, code);
        status.choice_commands = self.commands;
        origin_ns
    }

    /// What the user said this cycle: a faulty or silent source says stop.
    fn command(
        &mut self,
        now_ns: u64,
        inputs: &HmiInputs,
        status: &mut HmiStatus,
    ) -> (Option<UserCommand>, u64) {
        match &mut self.source {
            ChoiceSource::Head(h) => {
                let (joystick, _, gesture) = h.step(now_ns, inputs.head, inputs.odom);
                crate::set_head_status(status, joystick);
                let origin = inputs.head.map_or(now_ns, |h| h.header.origin_ns);
                let c = match (joystick, gesture) {
                    (JoystickStatus::TrackerFault(_), _) => Some(UserCommand::Cancel),
                    (_, Some(g)) => Some(of_gesture(self.mode, g)),
                    _ => None,
                };
                (c, origin)
            }
            ChoiceSource::Bci { last_stamp_ns } => {
                let fresh = inputs
                    .bci
                    .filter(|b| now_ns.saturating_sub(b.header.stamp_ns) <= BCI_SILENT_NS);
                let Some(b) = fresh else {
                    status.state = HMI_INPUT_FAULT;
                    status.tracker_fault = TRACKER_SILENT;
                    return (Some(UserCommand::Cancel), now_ns);
                };
                status.bci_command = b.command;
                if b.header.stamp_ns == *last_stamp_ns {
                    return (None, b.header.origin_ns);
                }
                *last_stamp_ns = b.header.stamp_ns;
                (of_bci(self.mode, b.command), b.header.origin_ns)
            }
        }
    }
}

/// Head gestures: in the route set, facing left or right steps, ahead confirms; as
/// directions, they are the direction (the head cannot face backwards: "turn around" is the
/// BCI's, or a route of the set). Tilted back: stop.
fn of_gesture(mode: ChoiceMode, g: Gesture) -> UserCommand {
    let Gesture::Nod(d) = g else {
        return UserCommand::Cancel;
    };
    let side = match d {
        Direction::Left | Direction::FrontLeft => -1,
        Direction::Front => 0,
        Direction::FrontRight | Direction::Right => 1,
    };
    match (mode, side) {
        (ChoiceMode::Select, -1) => UserCommand::Previous,
        (ChoiceMode::Select, 1) => UserCommand::Next,
        (ChoiceMode::Select, _) => UserCommand::Confirm,
        (ChoiceMode::Directions, -1) => UserCommand::Direction(Command::Left),
        (ChoiceMode::Directions, 1) => UserCommand::Direction(Command::Right),
        (ChoiceMode::Directions, _) => UserCommand::Direction(Command::Ahead),
    }
}

/// The BCI's four commands: as directions they are the directions; in the route set, left
/// and right step, ahead confirms and turn around cancels.
fn of_bci(mode: ChoiceMode, command: u32) -> Option<UserCommand> {
    let cmd = match command {
        BCI_AHEAD => Command::Ahead,
        BCI_LEFT => Command::Left,
        BCI_RIGHT => Command::Right,
        BCI_TURN_AROUND => Command::TurnAround,
        _ => return None,
    };
    Some(match (mode, cmd) {
        (ChoiceMode::Directions, c) => UserCommand::Direction(c),
        (ChoiceMode::Select, Command::Left) => UserCommand::Previous,
        (ChoiceMode::Select, Command::Right) => UserCommand::Next,
        (ChoiceMode::Select, Command::Ahead) => UserCommand::Confirm,
        (ChoiceMode::Select, Command::TurnAround) => UserCommand::Cancel,
    })
}

fn code(c: UserCommand) -> u32 {
    match c {
        UserCommand::Previous => CHOICE_PREVIOUS,
        UserCommand::Next => CHOICE_NEXT,
        UserCommand::Confirm => CHOICE_CONFIRM,
        UserCommand::Cancel => CHOICE_CANCEL,
        UserCommand::Direction(Command::Ahead) => CHOICE_AHEAD,
        UserCommand::Direction(Command::Left) => CHOICE_LEFT,
        UserCommand::Direction(Command::Right) => CHOICE_RIGHT,
        UserCommand::Direction(Command::TurnAround) => CHOICE_TURN_AROUND,
    }
}

/// The head gestures for the route choice, from the head joystick's parameters.
pub fn head_gestures(j: HeadJoystick, p: &crate::GazeParams) -> HeadGestures {
    HeadGestures::new(j, p.nod(), p.cancel_pitch_share)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bci_and_the_head_map_onto_the_chooser() {
        use ChoiceMode::*;
        assert_eq!(of_bci(Select, BCI_AHEAD), Some(UserCommand::Confirm));
        assert_eq!(of_bci(Select, BCI_TURN_AROUND), Some(UserCommand::Cancel));
        assert_eq!(of_bci(Select, BCI_LEFT), Some(UserCommand::Previous));
        assert_eq!(
            of_bci(Directions, BCI_TURN_AROUND),
            Some(UserCommand::Direction(Command::TurnAround))
        );
        assert_eq!(of_bci(Directions, BCI_NONE), None);
        assert_eq!(
            of_gesture(Select, Gesture::Nod(Direction::FrontRight)),
            UserCommand::Next
        );
        assert_eq!(
            of_gesture(Directions, Gesture::Nod(Direction::Left)),
            UserCommand::Direction(Command::Left)
        );
        assert_eq!(
            of_gesture(Directions, Gesture::TiltBack),
            UserCommand::Cancel
        );
    }
}
