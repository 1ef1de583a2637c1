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

/// The chair's path (x, y, θ every ms) when the PC falls silent `age_s` after the last
/// command was checked, in the cycle right after it sent its heartbeat (the longest the
/// drives wait): wheels at `(v, ω)` till the drives miss the heartbeat, then each wheel on the
/// drive's own quick-stop ramp (6085h) until at rest.
fn quick_stop_path(config: &BaseConfig, v: f64, w: f64, age_s: f64) -> Vec<(f64, f64, f64)> {
    use rolland_chair::{integrate_pose, wheel_speeds, ChairConfig};
    let axle = ChairConfig::rolland3().geometry.axle_width_m;
    let mut s = BaseSession::new(config.clone());
    let mut d = drives();
    let (l, r) = wheel_speeds(v, w, axle);
    let mut now = run(&mut s, &mut d, 0, 4.0, [l, r], |_, _| false);
    // Cycles on until one carries the PC's heartbeat: the drives then wait the longest.
    let (mut sent, mut said) = (Vec::new(), Vec::new());
    while !sent
        .iter()
        .any(|m| matches!(m, Message::Heartbeat { node: PC_NODE, .. }))
    {
        now += 10_000_000;
        sent.clear();
        s.step(now, [l, r], &mut sent);
        for dr in d.iter_mut() {
            sent.iter().for_each(|m| dr.receive(now, m, &mut said));
            dr.step(now, &mut said);
        }
    }
    let mut pose = (0.0, 0.0, 0.0);
    let mut path = vec![pose];
    for _ in 0..(age_s * 1000.0).round() as usize {
        pose = integrate_pose(pose.0, pose.1, pose.2, v, w, 0.001);
        path.push(pose);
    }
    let ground =
        |k: usize, dr: &Cia402Drive| dr.velocity / config.counts_per_m * config.direction[k];
    while path.len() < 5000 {
        now += 1_000_000;
        d.iter_mut().for_each(|dr| dr.step(now, &mut said));
        let (l, r) = (ground(0, &d[0]), ground(1, &d[1]));
        pose = integrate_pose(pose.0, pose.1, pose.2, (l + r) / 2.0, (r - l) / axle, 0.001);
        path.push(pose);
        if (l, r) == (0.0, 0.0) {
            break;
        }
    }
    path
}

/// The path the check predicts for (v, ω) from its verdict: held for the reaction time, then
/// the stop model's stop (every ms).
fn predicted_stop(v: f64, w: f64, reaction_s: f64) -> Vec<(f64, f64, f64)> {
    use rolland_chair::{integrate_pose, ChairConfig, StopModel};
    let stop = StopModel::of(&ChairConfig::rolland3().limits);
    let (mut pose, mut t, (mut cv, mut cw)) = ((0.0, 0.0, 0.0), 0.0, (v, w));
    let mut path = vec![pose];
    while t < reaction_s || (cv, cw) != (0.0, 0.0) {
        if t >= reaction_s {
            (cv, cw) = stop.brake(cv, cw, 0.001);
        }
        pose = integrate_pose(pose.0, pose.1, pose.2, cv, cw, 0.001);
        path.push(pose);
        t += 0.001;
    }
    path
}

/// How far the chair's footprint along `actual` comes out of the footprints along
/// `predicted` (their union), m: the footprint's corners and edge midpoints, every 5 ms.
fn out_of_the_sweep(actual: &[(f64, f64, f64)], predicted: &[(f64, f64, f64)]) -> f64 {
    let fp = rolland_chair::ChairConfig::rolland3().geometry.footprint;
    let n = fp.len();
    let points: Vec<[f64; 2]> = (0..n)
        .flat_map(|i| {
            let (a, b) = (fp[i], fp[(i + 1) % n]);
            [a, [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]]
        })
        .collect();
    let place = |p: &(f64, f64, f64), [x, y]: [f64; 2]| {
        let (s, c) = p.2.sin_cos();
        [p.0 + c * x - s * y, p.1 + s * x + c * y]
    };
    // Distance from a point (in the chair frame of pose q) to the convex footprint.
    let outside = |[x, y]: [f64; 2]| {
        let mut best = f64::INFINITY;
        let mut inside = true;
        for i in 0..n {
            let (a, b) = (fp[i], fp[(i + 1) % n]);
            let (dx, dy, rx, ry) = (b[0] - a[0], b[1] - a[1], x - a[0], y - a[1]);
            if dx * ry - dy * rx < 0.0 {
                inside = false;
            }
            let t = ((rx * dx + ry * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            best = best.min((rx - t * dx).hypot(ry - t * dy));
        }
        if inside {
            0.0
        } else {
            best
        }
    };
    let mut worst = 0.0f64;
    for (i, p) in actual.iter().enumerate().step_by(5) {
        for &c in &points {
            let [wx, wy] = place(p, c);
            let from = |q: &(f64, f64, f64)| {
                let (s, co) = q.2.sin_cos();
                let (rx, ry) = (wx - q.0, wy - q.1);
                outside([co * rx + s * ry, -s * rx + co * ry])
            };
            // Outwards from the same moment: a point inside is found at once.
            let mid = i.min(predicted.len() - 1);
            let mut d = f64::INFINITY;
            for k in 0..predicted.len() {
                for j in [mid.checked_sub(k), Some(mid + k)].into_iter().flatten() {
                    if let Some(q) = predicted.get(j) {
                        d = d.min(from(q));
                    }
                }
                if d == 0.0 {
                    break;
                }
            }
            worst = worst.max(d);
        }
    }
    worst
}

/// The drives set up as the driver sets them up for the chair stop it on their own when the
/// PC falls silent (its heartbeat missed for 1016h's time, then each wheel on the quick-stop
/// ramp, 6085h) within [`rolland_chair::QUICK_STOP_OUT_M`] of the stop the check predicted
/// for the last command: random commands, checked 0–30 ms (a safety and a base period) before
/// the PC's last cycle. The negative control: the drives' former settings (a 150 ms wait, the
/// chair's braking deceleration per wheel) leave the sweep by decimetres.
#[test]
fn the_drives_own_quick_stop_stays_within_the_predicted_stop() {
    use rand::{Rng, SeedableRng};
    let chair = rolland_chair::ChairConfig::rolland3();
    let (l, reaction_s) = (&chair.limits, 0.1);
    let config = crate::BaseParams::default().session(&chair);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(32);
    let out = |config: &BaseConfig, v: f64, w: f64, age_s: f64| {
        out_of_the_sweep(
            &quick_stop_path(config, v, w, age_s),
            &predicted_stop(v, w, reaction_s),
        )
    };
    let corners = [
        (l.v_max, l.omega_max),
        (l.v_max, -l.omega_max),
        (-l.v_reverse_max, l.omega_max),
    ];
    let random = (0..150).map(|_| {
        let v = rng.gen_range(-l.v_reverse_max..l.v_max);
        (v, rng.gen_range(-l.omega_max..l.omega_max))
    });
    let mut worst = 0.0f64;
    for (v, w) in corners.into_iter().chain(random.collect::<Vec<_>>()) {
        let o = out(&config, v, w, 0.0).max(out(&config, v, w, 0.03));
        assert!(
            o <= rolland_chair::QUICK_STOP_OUT_M,
            "v {v:.2} ω {w:.2}: {o:.3} m out of the predicted sweep"
        );
        worst = worst.max(o);
    }
    eprintln!("the drives' own stop: at most {worst:.4} m out of the predicted sweep");
    assert!(
        worst > 0.0,
        "a per-wheel stop leaves the arc somewhat: the measure works"
    );
    let former = BaseConfig {
        pc_heartbeat_timeout_ms: 150,
        quick_stop_decel: l.decel_max,
        ..config
    };
    let o = out(&former, l.v_max, l.omega_max, 0.03);
    eprintln!("former settings: {o:.3} m out");
    assert!(o > 0.3, "the control must leave the sweep: {o:.3} m");
}
