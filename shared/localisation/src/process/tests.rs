use super::*;
use rolland_chair::ChairConfig;
use rolland_simulator::SimState;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;

const MS: u64 = 1_000_000;

fn scenario(extra: &str) -> Scenario {
    Scenario::parse(
        &format!("duration_s = 60\nseed = 3\n[world]\nbuiltin = \"office\"\n[start]\npose = [1.5, 6.0, 0.0]\n{extra}"),
        std::path::Path::new("t.toml"),
    )
    .unwrap()
}

/// The simulated chair driven by `command(t_s)`, the localiser fed at 10 ms steps as the
/// process set feeds it; per correction, the error of the chair's pose on the map (m, rad),
/// the status and the beam fit. `blind` replaces every scan by one without echoes.
fn run(
    seconds: f64,
    command: impl Fn(f64) -> (f64, f64),
    blind: bool,
) -> Vec<(f64, f64, f64, u32, f64)> {
    run_among(seconds, command, blind, "")
}

/// As [`run`], with `[[walker]]`s (people walking) added to the scenario.
fn run_among(
    seconds: f64,
    command: impl Fn(f64) -> (f64, f64),
    blind: bool,
    walkers: &str,
) -> Vec<(f64, f64, f64, u32, f64)> {
    let chair = ChairConfig::rolland3();
    let s = scenario(walkers);
    let world = s
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .unwrap();
    let mut sim = SimState::new(world.clone(), &chair, &s, 0);
    let mounts = [chair.scanners.front.pose, chair.scanners.rear.pose];
    let mut loc = LocalisationState::new(LocalisationParams::default(), &world, mounts, 9);
    loc.init(Some(s.start));
    let (mut front, mut rear) = (LaserScan::boxed(), LaserScan::boxed());
    let stop = SupervisorStop::default();
    let mut out = Vec::new();
    for k in 0..(seconds * 100.0) as u64 {
        let now = k * 10 * MS;
        let (v, omega) = command(k as f64 * 0.01);
        let cmd = VelocityCommand {
            header: Header {
                seq: k + 1,
                stamp_ns: now,
                origin_ns: now,
            },
            v,
            omega,
            ..Default::default()
        };
        let stop = SupervisorStop {
            header: Header {
                stamp_ns: now,
                ..stop.header
            },
            ..stop
        };
        let tick = sim.step(now, Some(&cmd), Some(&stop));
        for (which, scan) in [(0, &mut front), (1, &mut rear)] {
            if tick.scans_due[which] {
                sim.render_scan(which, now, scan);
                scan.header.seq = k + 1; // the bus numbers a publisher's samples
                if blind {
                    scan.ranges.fill(scan.range_max);
                }
            }
        }
        let inputs = LocalisationInputs {
            odom: Some(&tick.odom),
            front: Some(&front),
            rear: Some(&rear),
        };
        if let Some(c) = loc.step(now, &inputs) {
            let on_map = odom_to_map(
                &c.correction,
                [tick.odom.pose.x, tick.odom.pose.y, tick.odom.pose.theta],
            );
            let t = tick.truth.pose;
            let e = (on_map[0] - t.x).hypot(on_map[1] - t.y);
            out.push((
                now as f64 * 1e-9,
                e,
                angle_diff(on_map[2], t.theta).abs(),
                c.status,
                c.fit,
            ));
        }
    }
    out
}

/// Along the corridor and back in a long bend: 0.6 m/s, turning gently.
fn weave(t: f64) -> (f64, f64) {
    (0.6, 0.12 * (t * 0.4).sin())
}

#[test]
fn the_correction_puts_the_odometry_on_the_true_pose_while_driving() {
    let errors = run(20.0, weave, false);
    let late: Vec<_> = errors.iter().filter(|e| e.0 > 2.0).collect();
    assert!(
        late.len() > 150,
        "a correction per front scan: {}",
        late.len()
    );
    let mean = late.iter().map(|e| e.1).sum::<f64>() / late.len() as f64;
    let mean_th = late.iter().map(|e| e.2).sum::<f64>() / late.len() as f64;
    assert!(mean <= 0.05, "mean position error {mean:.3} m");
    assert!(
        mean_th <= 2f64.to_radians(),
        "mean heading error {:.2}°",
        mean_th.to_degrees()
    );
    assert!(
        late.iter().all(|e| e.3 == LOC_TRACKING),
        "tracking throughout"
    );
}

#[test]
fn negative_control_without_echoes_the_chair_is_lost_and_the_odometry_drifts() {
    let errors = run(20.0, weave, true);
    let last = errors.last().expect("corrections");
    assert_eq!(last.3, LOC_LOST, "no scan fits the map: lost");
    // With nothing to correct it, the correction cannot follow the odometry's drift.
    let tracked = run(20.0, weave, false);
    assert!(last.1 > tracked.last().unwrap().1, "{last:?}");
}

/// A person walks up to the chair standing in the corridor, waits in front of it (hiding
/// much of the front scan), turns away and comes back: the fit drops, random particles are
/// drawn — and the chair stays tracked, within 5 cm. (With the spread taken over all
/// particles, the random ones included, 50 of these 3 000 corrections said lost.)
#[test]
fn a_person_hiding_part_of_the_scans_does_not_make_the_chair_lost() {
    let person = "[[walker]]\npath = [[7.0, 6.0], [2.6, 6.0]]\nspeed = 1.0\n";
    let drive = |t: f64| if t < 3.0 { (0.3, 0.0) } else { (0.0, 0.0) };
    let among = run_among(30.0, drive, false, person);
    let late: Vec<_> = among.iter().filter(|e| e.0 > 2.0).collect();
    let mean = late.iter().map(|e| e.1).sum::<f64>() / late.len() as f64;
    assert!(mean <= 0.05, "mean position error {mean:.3} m");
    let lost: Vec<_> = late.iter().filter(|e| e.3 != LOC_TRACKING).collect();
    assert!(
        lost.is_empty(),
        "{} not tracking, first {:?}",
        lost.len(),
        lost.first()
    );
    // Negative control: the person did hide part of the scans — the fit is worse than on
    // the same drive through the empty corridor.
    let fit = |r: &[(f64, f64, f64, u32, f64)]| r.iter().map(|e| e.4).sum::<f64>() / r.len() as f64;
    let alone = run(30.0, drive, false);
    assert!(
        fit(&among) < fit(&alone) - 0.01,
        "{} vs {}",
        fit(&among),
        fit(&alone)
    );
}

#[test]
fn stale_or_missing_odometry_gives_no_correction() {
    let chair = ChairConfig::rolland3();
    let world = rolland_world::builtin_world("office").unwrap();
    let mounts = [chair.scanners.front.pose, chair.scanners.rear.pose];
    let mut loc = LocalisationState::new(LocalisationParams::default(), &world, mounts, 1);
    loc.init(Some([1.5, 6.0, 0.0]));
    assert!(loc.step(0, &LocalisationInputs::default()).is_none());
    let odom = Odometry::default();
    let stale = LocalisationInputs {
        odom: Some(&odom),
        ..Default::default()
    };
    assert!(loc.step(500 * MS, &stale).is_none(), "odometry 500 ms old");
    let mut bad = Odometry::default();
    bad.header.stamp_ns = 500 * MS;
    bad.pose.x = f64::NAN;
    let nan = LocalisationInputs {
        odom: Some(&bad),
        ..Default::default()
    };
    assert!(loc.step(500 * MS, &nan).is_none(), "non-finite odometry");
}

#[test]
fn a_correction_maps_the_odometry_frame_and_back() {
    let c = Pose2::new(2.0, -1.0, 0.7);
    let p = [0.4, 1.3, -2.9];
    let there = odom_to_map(&c, p);
    let back = map_to_odom(&c, there);
    for k in 0..3 {
        assert!((back[k] - p[k]).abs() < 1e-12, "{back:?} vs {p:?}");
    }
}

#[test]
fn parameters_out_of_range_are_named() {
    let p = LocalisationParams {
        init: "anywhere".into(),
        ..Default::default()
    };
    let e = p.validate("processes.localisation.params").unwrap_err();
    assert!(e.contains("processes.localisation.params.init"), "{e}");
    let p = LocalisationParams {
        min_particles: 0,
        ..Default::default()
    };
    assert!(p.validate("s").unwrap_err().contains("s.min_particles"));
    assert!(LocalisationParams::default().validate("s").is_ok());
}
