//! CiA 402, the CANopen profile of drives: the objects used in profile-velocity mode, the
//! drive's state from its statusword, and the controlword that takes it one step towards
//! "operation enabled" (the driver's side) or the state a controlword leads to (the drive's).

/// Objects (index; sub-index 0 unless said).
pub mod object {
    pub const CONSUMER_HEARTBEAT: u16 = 0x1016; // sub 1: (node << 16) | ms
    pub const PRODUCER_HEARTBEAT: u16 = 0x1017; // u16 ms
    pub const CONTROLWORD: u16 = 0x6040;
    pub const STATUSWORD: u16 = 0x6041;
    pub const MODES_OF_OPERATION: u16 = 0x6060; // i8
    pub const POSITION_ACTUAL: u16 = 0x6064; // i32, counts
    pub const VELOCITY_ACTUAL: u16 = 0x606C; // i32, counts/s
    pub const PROFILE_ACCELERATION: u16 = 0x6083; // u32, counts/s²
    pub const PROFILE_DECELERATION: u16 = 0x6084;
    pub const QUICK_STOP_DECELERATION: u16 = 0x6085;
    pub const TARGET_VELOCITY: u16 = 0x60FF; // i32, counts/s
}

/// Modes of operation: profile velocity.
pub const PROFILE_VELOCITY_MODE: i8 = 3;

/// Controlword commands.
pub mod controlword {
    pub const DISABLE_VOLTAGE: u16 = 0x0000;
    pub const QUICK_STOP: u16 = 0x0002;
    pub const SHUTDOWN: u16 = 0x0006;
    pub const SWITCH_ON: u16 = 0x0007;
    pub const ENABLE_OPERATION: u16 = 0x000F;
    pub const FAULT_RESET: u16 = 0x0080;
}

/// The drive's state (the CiA 402 state machine).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveState {
    NotReadyToSwitchOn,
    SwitchOnDisabled,
    ReadyToSwitchOn,
    SwitchedOn,
    OperationEnabled,
    QuickStopActive,
    FaultReactionActive,
    Fault,
}

impl DriveState {
    /// The state a statusword reports (its bits 0–3, 5 and 6).
    pub fn of(statusword: u16) -> Self {
        match (statusword & 0x4F, statusword & 0x6F) {
            (0x00, _) => DriveState::NotReadyToSwitchOn,
            (0x40, _) => DriveState::SwitchOnDisabled,
            (0x0F, _) => DriveState::FaultReactionActive,
            (0x08, _) => DriveState::Fault,
            (_, 0x21) => DriveState::ReadyToSwitchOn,
            (_, 0x23) => DriveState::SwitchedOn,
            (_, 0x27) => DriveState::OperationEnabled,
            (_, 0x07) => DriveState::QuickStopActive,
            _ => DriveState::NotReadyToSwitchOn,
        }
    }

    /// The statusword a drive in this state sends (voltage enabled, bit 4, where it is on).
    pub fn statusword(self) -> u16 {
        match self {
            DriveState::NotReadyToSwitchOn => 0x0000,
            DriveState::SwitchOnDisabled => 0x0040,
            DriveState::ReadyToSwitchOn => 0x0031,
            DriveState::SwitchedOn => 0x0033,
            DriveState::OperationEnabled => 0x0037,
            DriveState::QuickStopActive => 0x0017,
            DriveState::FaultReactionActive => 0x001F,
            DriveState::Fault => 0x0008,
        }
    }

    /// The controlword that takes a drive one step towards operation enabled (a fault is reset
    /// only by the driver deciding to: `reset_faults`).
    pub fn towards_operation(self, reset_faults: bool) -> u16 {
        use controlword::*;
        match self {
            DriveState::Fault if reset_faults => FAULT_RESET,
            DriveState::Fault | DriveState::FaultReactionActive => DISABLE_VOLTAGE,
            DriveState::NotReadyToSwitchOn | DriveState::QuickStopActive => DISABLE_VOLTAGE,
            DriveState::SwitchOnDisabled => SHUTDOWN,
            DriveState::ReadyToSwitchOn => SWITCH_ON,
            DriveState::SwitchedOn | DriveState::OperationEnabled => ENABLE_OPERATION,
        }
    }

    /// The state a drive goes to on `controlword` (the drive's side of the state machine).
    pub fn on_controlword(self, cw: u16) -> Self {
        let (enable_voltage, quick_stop_off, switch_on, enable) =
            (cw & 0x2 != 0, cw & 0x4 != 0, cw & 0x1 != 0, cw & 0x8 != 0);
        match self {
            DriveState::Fault if cw & 0x80 != 0 => DriveState::SwitchOnDisabled,
            DriveState::Fault
            | DriveState::FaultReactionActive
            | DriveState::NotReadyToSwitchOn => self,
            _ if !enable_voltage => DriveState::SwitchOnDisabled,
            DriveState::OperationEnabled if !quick_stop_off => DriveState::QuickStopActive,
            DriveState::QuickStopActive => self, // until voltage is disabled
            _ if !quick_stop_off => DriveState::SwitchOnDisabled,
            DriveState::SwitchOnDisabled => DriveState::ReadyToSwitchOn,
            _ if !switch_on => DriveState::ReadyToSwitchOn,
            DriveState::ReadyToSwitchOn => DriveState::SwitchedOn,
            _ if !enable => DriveState::SwitchedOn,
            _ => DriveState::OperationEnabled,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_driver_brings_a_drive_from_switch_on_disabled_to_operation_in_three_steps() {
        let mut s = DriveState::SwitchOnDisabled;
        let mut words = Vec::new();
        while s != DriveState::OperationEnabled && words.len() < 10 {
            let cw = s.towards_operation(false);
            words.push(cw);
            s = s.on_controlword(cw);
            assert_eq!(DriveState::of(s.statusword()), s);
        }
        assert_eq!(words, [0x06, 0x07, 0x0F]);
        // Quick stop, then back through switch on disabled.
        s = s.on_controlword(controlword::QUICK_STOP);
        assert_eq!(s, DriveState::QuickStopActive);
        assert_eq!(
            s.on_controlword(s.towards_operation(false)),
            DriveState::SwitchOnDisabled
        );
    }

    #[test]
    fn a_fault_stays_until_the_driver_resets_it() {
        let f = DriveState::Fault;
        assert_eq!(DriveState::of(f.statusword()), f);
        assert_eq!(f.on_controlword(f.towards_operation(false)), f);
        assert_eq!(
            f.on_controlword(f.towards_operation(true)),
            DriveState::SwitchOnDisabled
        );
        let all = [
            0x0000, 0x0040, 0x0031, 0x0033, 0x0037, 0x0017, 0x001F, 0x0008,
        ];
        for w in all {
            assert_eq!(DriveState::of(w).statusword(), w);
        }
    }
}
