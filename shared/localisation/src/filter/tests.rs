use super::*;
use rolland_world::OccupancyMap;

/// Front and rear scanner mounts in base_link, (x, y, θ): Rolland III's (rt_config/chair.toml).
const MOUNTS: [[f64; 3]; 2] = [[0.78, 0.0, 0.0], [-0.19, 0.0, PI]];
const FOV: f64 = 190.0 * PI / 180.0;
const BEAMS: usize = 528;
const RANGE_MAX: f64 = 30.0;

fn office() -> OccupancyMap {
    rolland_world::builtin_world("office").unwrap()
}

/// The two scans at the true `pose`, 1 cm range noise.
fn scans(map: &OccupancyMap, pose: [f64; 3], rng: &mut ChaCha8Rng) -> Vec<Vec<f32>> {
    let inc = FOV / (BEAMS - 1) as f64;
    MOUNTS
        .iter()
        .map(|m| {
            let (s, c) = pose[2].sin_cos();
            let (ox, oy) = (pose[0] + c * m[0] - s * m[1], pose[1] + s * m[0] + c * m[1]);
            (0..BEAMS)
                .map(|i| {
                    let a = pose[2] + m[2] - FOV / 2.0 + inc * i as f64;
                    let r = map.cast_ray(ox, oy, a, RANGE_MAX);
                    let noise: f64 = rng.sample(StandardNormal);
                    match r >= RANGE_MAX {
                        true => RANGE_MAX as f32,
                        false => (r + 0.01 * noise) as f32,
                    }
                })
                .collect()
        })
        .collect()
}

fn views(ranges: &[Vec<f32>]) -> Vec<ScanView<'_>> {
    MOUNTS
        .iter()
        .zip(ranges)
        .map(|(m, r)| ScanView {
            mount: *m,
            angle_min: -FOV / 2.0,
            angle_increment: FOV / (BEAMS - 1) as f64,
            range_max: RANGE_MAX,
            ranges: r,
        })
        .collect()
}

/// Composes `a ⊕ d` (d in a's frame).
fn compose(a: [f64; 3], d: [f64; 3]) -> [f64; 3] {
    let (s, c) = a[2].sin_cos();
    [
        a[0] + c * d[0] - s * d[1],
        a[1] + s * d[0] + c * d[1],
        wrap(a[2] + d[2]),
    ]
}

/// `b` seen from `a`.
fn relative(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let (s, c) = a[2].sin_cos();
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    [c * dx + s * dy, -s * dx + c * dy, wrap(b[2] - a[2])]
}

/// The true path: along the corridor at 0.6 m/s (10 Hz), weaving gently, `n` steps.
fn corridor_path(n: usize) -> Vec<[f64; 3]> {
    let mut p = [1.5, 6.0, 0.0];
    let mut out = vec![p];
    for k in 1..n {
        let omega = 0.15 * (k as f64 * 0.05).sin();
        p = compose(p, [0.06, 0.0, omega * 0.1]);
        out.push(p);
    }
    out
}

/// Odometry along `truth`: 2 % long, drifting 0.5° per metre to the left; a jump of the true
/// chair (a kidnap) is not in it.
fn odometry(truth: &[[f64; 3]], kidnap_at: Option<usize>) -> Vec<[f64; 3]> {
    let mut o = [0.0, 0.0, 0.0];
    let mut out = vec![o];
    for (k, w) in truth.windows(2).enumerate() {
        let d = match kidnap_at == Some(k + 1) {
            true => [0.06, 0.0, 0.0],
            false => relative(w[0], w[1]),
        };
        let len = d[0].hypot(d[1]);
        o = compose(
            o,
            [d[0] * 1.02, d[1] * 1.02, d[2] + len * 0.5f64.to_radians()],
        );
        out.push(o);
    }
    out
}

/// Drives `truth` with the filter started at `start` (deviations `sd`), scans on or off;
/// the position and heading errors at every step.
fn drive(
    truth: &[[f64; 3]],
    params: &MclParams,
    start: [f64; 3],
    sd: (f64, f64),
    scans_on: bool,
    kidnap_at: Option<usize>,
) -> (Vec<f64>, Vec<f64>) {
    let map = office();
    let field = LikelihoodField::new(&map, 0.1, 0.3);
    let mut mcl = Mcl::new(field, params.clone(), 7);
    mcl.init_at(start, sd.0, sd.1);
    let odom = odometry(truth, kidnap_at);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut em, mut eh) = (Vec::new(), Vec::new());
    for (t, o) in truth.iter().zip(&odom) {
        mcl.predict(*o);
        if scans_on {
            let r = scans(&map, *t, &mut rng);
            mcl.correct(&views(&r));
        }
        let e = mcl.estimate();
        em.push((e.pose[0] - t[0]).hypot(e.pose[1] - t[1]));
        eh.push(wrap(e.pose[2] - t[2]).abs().to_degrees());
    }
    (em, eh)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

#[test]
fn tracking_along_the_corridor_holds_the_chair_within_5_cm_and_2_degrees() {
    let truth = corridor_path(250);
    let (em, eh) = drive(
        &truth,
        &MclParams::default(),
        truth[0],
        (0.05, 0.03),
        true,
        None,
    );
    let (m, h) = (mean(&em[20..]), mean(&eh[20..]));
    println!(
        "tracking: mean {m:.3} m, {h:.2}°; max {:.3} m",
        em[20..].iter().cloned().fold(0.0, f64::max)
    );
    assert!(m <= 0.05 && h <= 2.0, "{m} m, {h}°");
    // Negative control: odometry alone drifts away.
    let (blind, _) = drive(
        &truth,
        &MclParams::default(),
        truth[0],
        (0.05, 0.03),
        false,
        None,
    );
    let last = *blind.last().unwrap();
    assert!(last > 0.15, "odometry alone ended {last} m off");
}

#[test]
fn a_wrong_start_converges_and_without_scans_it_does_not() {
    let truth = corridor_path(80);
    let wrong = [truth[0][0] + 0.4, truth[0][1] - 0.3, -10f64.to_radians()];
    let (em, _) = drive(&truth, &MclParams::default(), wrong, (0.5, 0.3), true, None);
    println!("wrong start: errors {:?}", &em[..]);
    assert!(em[40..].iter().all(|&e| e <= 0.1), "{:?}", &em[40..]);
    let (blind, _) = drive(
        &truth,
        &MclParams::default(),
        wrong,
        (0.5, 0.3),
        false,
        None,
    );
    assert!(blind[40..].iter().all(|&e| e > 0.2), "{:?}", &blind[40..]);
}

#[test]
fn a_kidnapped_chair_is_found_again_within_10_s() {
    // Converged after 6 s, then carried 1 m on and turned 30° without its odometry knowing.
    let mut truth = corridor_path(60);
    let at = truth.len();
    let mut p = compose(*truth.last().unwrap(), [1.0, 0.0, 30f64.to_radians()]);
    for _ in 0..120 {
        truth.push(p);
        // Back to along the corridor (it is 2 m wide: 30° across it meets the wall).
        p = compose(p, [0.06, 0.0, -(0.05f64).min(p[2].max(0.0))]);
    }
    let (em, _) = drive(
        &truth,
        &MclParams::default(),
        truth[0],
        (0.05, 0.03),
        true,
        Some(at),
    );
    let found = (at..truth.len()).find(|&k| em[k..].iter().take(20).all(|&e| e <= 0.1));
    println!(
        "kidnap at step {at}: found again at {found:?}; errors after {:?}",
        &em[at..at + 20]
    );
    let found = found.expect("never found again");
    assert!(found - at <= 100, "found after {} steps", found - at);
    // Negative control: without random particles (augmented MCL off) the cloud, a few
    // centimetres wide where the chair was, does not find it within 10 s.
    let no_recovery = MclParams {
        alpha_fast: 0.0,
        alpha_slow: 0.0,
        ..MclParams::default()
    };
    let (em, _) = drive(&truth, &no_recovery, truth[0], (0.05, 0.03), true, Some(at));
    let found = (at..at + 100).find(|&k| em[k..].iter().take(20).all(|&e| e <= 0.1));
    assert_eq!(found, None, "{:?}", &em[at..at + 20]);
}
