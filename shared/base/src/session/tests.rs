use super::*;
use crate::drive::Cia402Drive;

/// The session and two emulated drives on one bus, 10 ms cycles; `wanted` gives the wheel
/// speeds at each time, `mute(k, t)` silences drive `k`'s outgoing messages.
fn run(
    session: &mut BaseSession,
    drives: &mut [Cia402Drive; 2],
    t0: u64,
    seconds: f64,
    wanted: [f64; 2],
    mute: impl Fn(usize, u64) -> bool,
) -> u64 {
    let mut now = t0;
    let (mut to_drives, mut to_pc) = (Vec::new(), Vec::new());
    for _ in 0..(seconds * 100.0) as usize {
        now += 10_000_000;
        to_drives.clear();
        session.step(now, wanted, &mut to_drives);
        for (k, d) in drives.iter_mut().enumerate() {
            let mut said = Vec::new();
            for m in &to_drives {
                d.receive(now, m, &mut said);
            }
            d.step(now, &mut said);
            if !mute(k, now) {
                to_pc.extend(said);
            }
        }
        for m in to_pc.drain(..) {
            session.receive(now, &m);
        }
    }
    now
}

fn drives() -> [Cia402Drive; 2] {
    [Cia402Drive::new(1), Cia402Drive::new(2)]
}

#[test]
fn the_drives_are_set_up_enabled_and_the_wheels_follow() {
    let mut s = BaseSession::new(BaseConfig::default());
    let mut d = drives();
    run(&mut s, &mut d, 0, 3.0, [0.5, 0.3], |_, _| false);
    assert!(s.ready(), "{:?} {:?}", s.wheels, s.fault);
    assert!((s.wheels[0].velocity - 0.5).abs() < 1e-3, "{:?}", s.wheels);
    assert!((s.wheels[1].velocity - 0.3).abs() < 1e-3, "{:?}", s.wheels);
    // The right motor is mirrored: its drive turns the other way for the same ground speed.
    assert!(d[1].velocity < 0.0 && d[0].velocity > 0.0);
    assert!(s.wheels[0].position > 0.5 && s.wheels[1].position > 0.3);
    assert_eq!((s.sdo_timeouts, s.emergencies), (0, 0));
}

#[test]
fn a_drive_that_falls_silent_stops_the_base() {
    let mut s = BaseSession::new(BaseConfig::default());
    let mut d = drives();
    let t = run(&mut s, &mut d, 0, 3.0, [0.5, 0.5], |_, _| false);
    assert!(s.ready());
    // The right drive's messages stop reaching the PC (its cable cut).
    run(&mut s, &mut d, t, 1.0, [0.5, 0.5], |k, _| k == 1);
    assert_eq!(s.fault, Some(BaseFault::Silent(1)));
    // Every drive is told to stop: the left one (still heard) is at rest.
    assert!(s.wheels[0].velocity.abs() < 1e-3, "{:?}", s.wheels);
}

#[test]
fn a_pc_that_falls_silent_is_stopped_by_the_drives_themselves() {
    let mut s = BaseSession::new(BaseConfig::default());
    let mut d = drives();
    let t = run(&mut s, &mut d, 0, 3.0, [0.6, 0.6], |_, _| false);
    assert!(d[0].velocity > 5_000.0);
    // The PC stops sending (its process hung): the drives fault on the lost heartbeat and
    // brake on their own.
    let mut now = t;
    let mut said = Vec::new();
    for _ in 0..50 {
        now += 10_000_000;
        for dr in d.iter_mut() {
            dr.step(now, &mut said);
        }
    }
    assert!(d
        .iter()
        .all(|dr| dr.state == DriveState::Fault && dr.velocity == 0.0));
    // Heard again, the PC learns of the faults and stops too.
    for m in &said {
        s.receive(now, m);
    }
    assert!(matches!(
        s.fault,
        Some(BaseFault::Emergency(_, crate::drive::EMCY_HEARTBEAT))
    ));
}

#[test]
fn negative_control_without_a_fault_the_base_keeps_driving() {
    let mut s = BaseSession::new(BaseConfig::default());
    let mut d = drives();
    let t = run(&mut s, &mut d, 0, 3.0, [0.5, 0.5], |_, _| false);
    run(&mut s, &mut d, t, 1.0, [0.5, 0.5], |_, _| false);
    assert_eq!(s.fault, None);
    assert!((s.wheels[1].velocity - 0.5).abs() < 1e-3);
}

#[test]
fn drives_faulted_by_a_silent_pc_are_reset_by_a_new_session_and_drive_again() {
    let mut s = BaseSession::new(BaseConfig::default());
    let mut d = drives();
    let mut now = run(&mut s, &mut d, 0, 3.0, [0.5, 0.5], |_, _| false);
    let mut said = Vec::new();
    for _ in 0..50 {
        now += 10_000_000;
        d.iter_mut().for_each(|dr| dr.step(now, &mut said));
    }
    assert!(d.iter().all(|dr| dr.state == DriveState::Fault));
    // The driver restarted (or the attendant cleared the stop): a new session.
    let mut s = BaseSession::new(BaseConfig::default());
    run(&mut s, &mut d, now, 3.0, [0.5, 0.5], |_, _| false);
    assert!(s.ready(), "{:?} {:?}", s.wheels, s.fault);
    assert!((s.wheels[0].velocity - 0.5).abs() < 1e-3);
}

/// Each wheel's travel from the moment the chair's stop begins (wheels at `(v, ω)`, the
/// targets then following [`StopModel`]) until at rest: as the drives make it, and as the model
/// says.
fn braking_travel(config: &BaseConfig, v: f64, w: f64) -> ([f64; 2], [f64; 2]) {
    use rolland_chair::{wheel_speeds, ChairConfig, StopModel};
    let chair = ChairConfig::rolland3();
    let (axle, stop) = (chair.geometry.axle_width_m, StopModel::of(&chair.limits));
    let mut s = BaseSession::new(config.clone());
    let mut d = drives();
    let (l, r) = wheel_speeds(v, w, axle);
    let mut now = run(&mut s, &mut d, 0, 4.0, [l, r], |_, _| false);
    let start = [s.wheels[0].position, s.wheels[1].position];
    let (mut cv, mut cw, mut model) = (v, w, [0.0; 2]);
    while (cv, cw) != (0.0, 0.0) {
        (cv, cw) = stop.brake(cv, cw, 0.01);
        let (l, r) = wheel_speeds(cv, cw, axle);
        model[0] += l.abs() * 0.01;
        model[1] += r.abs() * 0.01;
        now = run(&mut s, &mut d, now, 0.01, [l, r], |_, _| false);
    }
    run(&mut s, &mut d, now, 1.0, [0.0, 0.0], |_, _| false);
    let drives = [0, 1].map(|k| (s.wheels[k].position - start[k]).abs());
    (drives, model)
}

/// The drives set up as the driver sets them up for the chair (their profile deceleration,
/// 6084h) stop the wheels within the chair's stop model: no wheel travels further than the
/// model says plus the two 10 ms cycles the targets take to reach the wheels (which the
/// check's reaction time holds). The negative control: drives ramped at the chair's braking
/// deceleration alone lag behind a stop that also stops a turn.
#[test]
fn the_drives_profile_ramps_stop_within_the_chairs_stop_model() {
    use rand::{Rng, SeedableRng};
    let chair = rolland_chair::ChairConfig::rolland3();
    let config = crate::BaseParams::default().session(&chair);
    let stop = rolland_chair::StopModel::of(&chair.limits);
    assert!(config.decel >= stop.wheel_decel_max(chair.geometry.axle_width_m));
    let l = &chair.limits;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(30);
    let over = |config: &BaseConfig, v: f64, w: f64| {
        let (drives, model) = braking_travel(config, v, w);
        (0..2)
            .map(|k| drives[k] - model[k] - (v.abs() + w.abs() * 0.3) * 0.02)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    for _ in 0..2000 {
        let (v, w) = (
            rng.gen_range(-l.v_reverse_max..l.v_max),
            rng.gen_range(-l.omega_max..l.omega_max),
        );
        let o = over(&config, v, w);
        assert!(
            o <= 1e-3,
            "v {v:.2} ω {w:.2}: a wheel {o:.4} m past the model"
        );
    }
    let slow = BaseConfig {
        decel: chair.limits.decel_max,
        ..config
    };
    // v and ω both at their limits till rest (0.6 s): the outer wheel slows at 2.06 m/s².
    let o = over(&slow, 0.9, 1.2);
    assert!(o > 0.005, "the control must lag: {o:.4} m");
}
