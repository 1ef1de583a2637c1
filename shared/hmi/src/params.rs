//! `[processes.hmi.params]`: which input the user drives with, and the head and hand
//! joystick's parameters (angles in degrees, speeds in m/s and rad/s).

use rolland_head::gaze::DwellParams;
use rolland_head::gesture::NodParams;
use rolland_head::{deg, JoystickParams, Timing, TrackerParams, Transfer};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HmiParams {
    /// `scenario` (whatever the scenario's user uses: its script, or its simulated person's
    /// head tracker or hand joystick), `script`, `head`, `gaze`, `hand` or `choice`.
    pub input: String,
    pub head: HeadParams,
    pub gaze: GazeParams,
    pub hand: HandParams,
    /// Journeys to named places (`[[goto]]`, `rolland goto`).
    pub journey: rolland_routegraph::JourneyParams,
    /// Choosing a route of the offered set (`input = "choice"`).
    pub choice: crate::choice::ChoiceParams,
}

/// `[processes.hmi.params.gaze]`: the qualitative head joystick (the head joystick's
/// calibration and tracker parameters come from `head`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GazeParams {
    /// A target nearer than this (the footrest, the lap) is not meant, m.
    pub min_distance_m: f64,
    /// … nor one further than this: the local grid is 7.5 m across (thesis: 7 × 7 m), m.
    pub max_distance_m: f64,
    /// The gaze held this long within `dwell_radius_m` confirms the target.
    pub dwell_ms: f64,
    pub dwell_radius_m: f64,
    /// No new target this long after one.
    pub refractory_ms: f64,
    /// The target must be this far from every obstacle (half the chair's width and a margin), m.
    pub clearance_m: f64,
    /// The head tilted back beyond this share of its range stops the chair.
    pub cancel_pitch_share: f64,
    /// A directional command: a nod beyond this share of the forward range, down and back to
    /// rest within `nod_min_ms`..=`nod_max_ms`, facing the direction.
    pub nod_depth: f64,
    pub nod_min_ms: f64,
    pub nod_max_ms: f64,
}

impl Default for GazeParams {
    fn default() -> Self {
        Self {
            min_distance_m: 1.0,
            max_distance_m: 3.5,
            dwell_ms: 2000.0,
            dwell_radius_m: 0.25,
            refractory_ms: 3000.0,
            clearance_m: 0.4,
            cancel_pitch_share: 0.3,
            nod_depth: 0.5,
            nod_min_ms: 150.0,
            nod_max_ms: 800.0,
        }
    }
}

impl GazeParams {
    pub fn check(&self) -> Result<(), String> {
        for (f, v, lo, hi) in [
            ("min_distance_m", self.min_distance_m, 0.0, 3.0),
            ("max_distance_m", self.max_distance_m, 0.5, 3.75),
            ("dwell_ms", self.dwell_ms, 300.0, 10_000.0),
            ("dwell_radius_m", self.dwell_radius_m, 0.05, 1.0),
            ("refractory_ms", self.refractory_ms, 0.0, 60_000.0),
            ("clearance_m", self.clearance_m, 0.0, 2.0),
            ("cancel_pitch_share", self.cancel_pitch_share, 0.05, 1.0),
            ("nod_depth", self.nod_depth, 0.1, 1.0),
            ("nod_min_ms", self.nod_min_ms, 0.0, 1000.0),
            ("nod_max_ms", self.nod_max_ms, 100.0, 3000.0),
        ] {
            if !(lo..=hi).contains(&v) {
                return Err(format!("params.gaze.{f}: must be within {lo}..={hi}"));
            }
        }
        if self.nod_min_ms >= self.nod_max_ms {
            return Err("params.gaze.nod_min_ms: must be below nod_max_ms".into());
        }
        if self.min_distance_m >= self.max_distance_m {
            return Err("params.gaze.min_distance_m: must be below max_distance_m".into());
        }
        Ok(())
    }

    pub fn nod(&self) -> NodParams {
        NodParams {
            depth: self.nod_depth,
            min_ns: ms(self.nod_min_ms),
            max_ns: ms(self.nod_max_ms),
        }
    }

    pub fn dwell(&self) -> DwellParams {
        DwellParams {
            dwell_ns: ms(self.dwell_ms),
            radius: self.dwell_radius_m,
            refractory_ns: ms(self.refractory_ms),
        }
    }
}

impl Default for HmiParams {
    fn default() -> Self {
        Self {
            input: "scenario".into(),
            head: HeadParams::default(),
            gaze: GazeParams::default(),
            hand: HandParams::default(),
            journey: rolland_routegraph::JourneyParams::default(),
            choice: crate::choice::ChoiceParams::default(),
        }
    }
}

/// `[processes.hmi.params.head]`. Defaults: the refined joystick of thesis A.6 §5
/// (quadratic ω, dynamic roll dead zone).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HeadParams {
    /// dZP, dZR (A.6 Fig. 2a shows a ±10° roll dead zone; pitch likewise, ours).
    pub dead_zone_pitch_deg: f64,
    pub dead_zone_roll_deg: f64,
    /// `linear`, `quadratic` or `cubic` (A.6 Fig. 2a).
    pub transfer_v: String,
    pub transfer_omega: String,
    /// C1 forward and backward, C3 (the thesis gives none; ours: an indoor speed).
    pub v_max: f64,
    pub v_reverse_max: f64,
    pub omega_max: f64,
    /// C2 of the dynamic roll dead zone, [0, 0.9]; 0 is the static (basic) joystick. The
    /// thesis gives no value; ours.
    pub dynamic_roll: f64,
    /// Room a calibration must leave beyond each dead zone.
    pub min_active_deg: f64,
    /// Speed requests averaged (A.5 eq. 4; n_max not given; ours: 100 ms at 50 Hz).
    pub damping_cycles: usize,
    /// The tracker (100 Hz) silent this long, or repeating one reading this long, is faulty.
    pub tracker_timeout_ms: f64,
    pub frozen_ms: f64,
    /// Per calibration posture: time to move there (ignored), then time averaged.
    pub calibration_settle_ms: f64,
    pub calibration_hold_ms: f64,
    /// The head at rest this long re-arms the joystick after a calibration or a fault.
    pub rearm_ms: f64,
}

impl Default for HeadParams {
    fn default() -> Self {
        Self {
            dead_zone_pitch_deg: 10.0,
            dead_zone_roll_deg: 10.0,
            transfer_v: "linear".into(),
            transfer_omega: "quadratic".into(),
            v_max: 1.0,
            v_reverse_max: 0.3,
            omega_max: 0.8,
            dynamic_roll: 0.5,
            min_active_deg: 5.0,
            damping_cycles: 5,
            tracker_timeout_ms: 100.0,
            frozen_ms: 500.0,
            calibration_settle_ms: 1000.0,
            calibration_hold_ms: 1000.0,
            rearm_ms: 500.0,
        }
    }
}

/// `[processes.hmi.params.hand]`: a proportional hand joystick (the comparison row).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HandParams {
    pub v_max: f64,
    pub v_reverse_max: f64,
    pub omega_max: f64,
    /// Deflection share ignored around the centre.
    pub dead_zone: f64,
    pub timeout_ms: f64,
}

impl Default for HandParams {
    fn default() -> Self {
        Self {
            v_max: 1.0,
            v_reverse_max: 0.3,
            omega_max: 0.8,
            dead_zone: 0.05,
            timeout_ms: 100.0,
        }
    }
}

fn ms(v: f64) -> u64 {
    (v * 1e6) as u64
}

impl HeadParams {
    /// The joystick's parameters, or the first field out of range (`params.head.X: …`).
    pub fn joystick(&self) -> Result<(JoystickParams, TrackerParams, Timing), String> {
        let bad = |f: &str, m: &str| Err(format!("params.head.{f}: {m}"));
        let transfer = |f: &str, name: &str| {
            Transfer::from_name(name).ok_or_else(|| {
                format!(
                    "params.head.{f}: `{name}` is not one of {}",
                    Transfer::NAMES.join(", ")
                )
            })
        };
        for (f, v, lo, hi) in [
            ("dead_zone_pitch_deg", self.dead_zone_pitch_deg, 0.0, 45.0),
            ("dead_zone_roll_deg", self.dead_zone_roll_deg, 0.0, 45.0),
            ("v_max", self.v_max, 0.0, 3.0),
            ("v_reverse_max", self.v_reverse_max, 0.0, 3.0),
            ("omega_max", self.omega_max, 0.0, 3.0),
            ("dynamic_roll", self.dynamic_roll, 0.0, 0.9),
            ("min_active_deg", self.min_active_deg, 1.0, 45.0),
            ("tracker_timeout_ms", self.tracker_timeout_ms, 10.0, 1000.0),
            ("frozen_ms", self.frozen_ms, 50.0, 10_000.0),
            (
                "calibration_settle_ms",
                self.calibration_settle_ms,
                0.0,
                10_000.0,
            ),
            (
                "calibration_hold_ms",
                self.calibration_hold_ms,
                100.0,
                10_000.0,
            ),
            ("rearm_ms", self.rearm_ms, 0.0, 10_000.0),
        ] {
            if !(lo..=hi).contains(&v) {
                return bad(f, &format!("must be within {lo}..={hi}"));
            }
        }
        if !(1..=64).contains(&self.damping_cycles) {
            return bad("damping_cycles", "must be within 1..=64");
        }
        let joystick = JoystickParams {
            dead_zone_pitch: deg(self.dead_zone_pitch_deg),
            dead_zone_roll: deg(self.dead_zone_roll_deg),
            transfer_v: transfer("transfer_v", &self.transfer_v)?,
            transfer_omega: transfer("transfer_omega", &self.transfer_omega)?,
            v_max: self.v_max,
            v_reverse_max: self.v_reverse_max,
            omega_max: self.omega_max,
            dynamic_roll: self.dynamic_roll,
            min_active: deg(self.min_active_deg),
        };
        let tracker = TrackerParams {
            timeout_ns: ms(self.tracker_timeout_ms),
            frozen_ns: ms(self.frozen_ms),
        };
        let timing = Timing {
            settle_ns: ms(self.calibration_settle_ms),
            hold_ns: ms(self.calibration_hold_ms),
            rearm_ns: Some(ms(self.rearm_ms)),
            damping_cycles: self.damping_cycles,
        };
        Ok((joystick, tracker, timing))
    }
}

impl HandParams {
    pub fn check(&self) -> Result<(), String> {
        for (f, v, lo, hi) in [
            ("v_max", self.v_max, 0.0, 3.0),
            ("v_reverse_max", self.v_reverse_max, 0.0, 3.0),
            ("omega_max", self.omega_max, 0.0, 3.0),
            ("dead_zone", self.dead_zone, 0.0, 0.5),
            ("timeout_ms", self.timeout_ms, 10.0, 1000.0),
        ] {
            if !(lo..=hi).contains(&v) {
                return Err(format!("params.hand.{f}: must be within {lo}..={hi}"));
            }
        }
        Ok(())
    }

    /// The request for a stick deflection, or `None` if the reading is not finite or beyond
    /// the stick's travel (a faulty device).
    pub fn request(&self, forward: f64, left: f64) -> Option<(f64, f64)> {
        if !(forward.is_finite() && left.is_finite()) || forward.abs() > 1.05 || left.abs() > 1.05 {
            return None;
        }
        let share = |x: f64| {
            let a = x.abs().min(1.0);
            if a <= self.dead_zone {
                0.0
            } else {
                ((a - self.dead_zone) / (1.0 - self.dead_zone)).copysign(x)
            }
        };
        let f = share(forward);
        let v = f * if f >= 0.0 {
            self.v_max
        } else {
            self.v_reverse_max
        };
        Some((v, share(left) * self.omega_max))
    }
}
