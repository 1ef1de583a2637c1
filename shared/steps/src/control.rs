//! The mode arbiter and velocity control. In manual mode (the only mode until autonomous
//! navigation arrives) the user's request is passed on as the desired command; a request that
//! is missing, stale or not finite becomes a stop request.

use crate::age_ns;
use rolland_messages::*;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ControlParams {
    /// `cmd/user` older than this is ignored, ms.
    pub user_timeout_ms: f64,
}

impl Default for ControlParams {
    fn default() -> Self {
        Self {
            user_timeout_ms: 150.0,
        }
    }
}

pub struct ControlState {
    user_timeout_ns: u64,
}

/// Why control asks for a stop (for tests and logs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlVerdict {
    Forwarded,
    NoUserInput,
    StaleUserInput,
    NotFinite,
}

impl ControlState {
    pub fn new(params: &ControlParams) -> Self {
        Self {
            user_timeout_ns: (params.user_timeout_ms * 1e6) as u64,
        }
    }

    /// The desired command at `now_ns` from the newest `cmd/user`.
    pub fn step(
        &mut self,
        now_ns: u64,
        user: Option<&VelocityCommand>,
    ) -> (VelocityCommand, ControlVerdict) {
        let mut out = VelocityCommand::default();
        out.header.stamp_ns = now_ns;
        out.header.origin_ns = now_ns;
        let Some(u) = user else {
            return (out, ControlVerdict::NoUserInput);
        };
        // The command carries the age of the user input it is derived from.
        out.header.origin_ns = u.header.origin_ns;
        if age_ns(now_ns, u.header.stamp_ns) > self.user_timeout_ns {
            out.header.origin_ns = now_ns;
            return (out, ControlVerdict::StaleUserInput);
        }
        if !(u.v.is_finite() && u.omega.is_finite()) {
            return (out, ControlVerdict::NotFinite);
        }
        out.v = u.v;
        out.omega = u.omega;
        (out, ControlVerdict::Forwarded)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn user(seq: u64, stamp: u64, v: f64) -> VelocityCommand {
        VelocityCommand {
            header: Header {
                seq,
                stamp_ns: stamp,
                origin_ns: stamp,
            },
            v,
            omega: 0.1,
            ..Default::default()
        }
    }

    #[test]
    fn forwards_fresh_user_commands_and_stops_on_stale_or_bad_ones() {
        let mut c = ControlState::new(&ControlParams::default());
        let (o, v) = c.step(10_000_000, Some(&user(1, 5_000_000, 0.8)));
        assert_eq!((o.v, o.omega, v), (0.8, 0.1, ControlVerdict::Forwarded));
        assert_eq!(o.header.origin_ns, 5_000_000);
        let (o, v) = c.step(500_000_000, Some(&user(1, 5_000_000, 0.8)));
        assert_eq!((o.v, v), (0.0, ControlVerdict::StaleUserInput));
        let (o, v) = c.step(600_000_000, Some(&user(2, 590_000_000, f64::NAN)));
        assert_eq!((o.v, o.omega, v), (0.0, 0.0, ControlVerdict::NotFinite));
        let (o, v) = c.step(600_000_000, None);
        assert_eq!((o.v, v), (0.0, ControlVerdict::NoUserInput));
    }
}
