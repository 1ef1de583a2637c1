//! The particle filter.

use crate::field::LikelihoodField;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
pub use rolland_world::ScanView;
use std::f64::consts::PI;

/// Parameters (AMCL's names and defaults where it has them).
#[derive(Debug, Clone, PartialEq)]
pub struct MclParams {
    pub min_particles: usize,
    pub max_particles: usize,
    /// KLD sampling: the bound on the error ε and the quantile z of 1 − δ.
    pub kld_err: f64,
    pub kld_z: f64,
    /// KLD bins: m, m, rad.
    pub bin_xy_m: f64,
    pub bin_theta: f64,
    /// Odometry noise α1..α4: rotation from rotation, rotation from translation,
    /// translation from translation, translation from rotation.
    pub alpha: [f64; 4],
    pub z_hit: f64,
    pub z_rand: f64,
    /// Beams used per scan (evenly spread).
    pub beams: usize,
    /// Augmented MCL: the averages' rates.
    pub alpha_slow: f64,
    pub alpha_fast: f64,
    /// Random particles only once the short-term fit falls below this share of the
    /// long-term one: a person hiding part of a scan lowers it by about a tenth, and random
    /// particles then spread the belief along a corridor (the hidden beams told where along
    /// it the chair is); a kidnap lowers it by more than half.
    pub recovery_below: f64,
}

impl Default for MclParams {
    fn default() -> Self {
        Self {
            min_particles: 300,
            max_particles: 5000,
            kld_err: 0.05,
            kld_z: 2.33,
            bin_xy_m: 0.2,
            bin_theta: 10f64.to_radians(),
            alpha: [0.05, 0.02, 0.05, 0.02],
            z_hit: 0.9,
            z_rand: 0.1,
            beams: 30,
            alpha_slow: 0.001,
            alpha_fast: 0.1,
            recovery_below: 0.8,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Particle {
    pose: [f64; 3],
    weight: f64,
}

/// The filter's belief, summarised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Mean pose on the map, (x, y, θ).
    pub pose: [f64; 3],
    /// Standard deviation of the particles' positions, m, and headings, rad.
    pub spread_m: f64,
    pub spread_theta: f64,
    /// `w_fast / w_slow`: below 1 the scans fit worse than they used to.
    pub fit_ratio: f64,
    /// The best particle's mean beam score `Σ p³ / n` (0: no beam fits; a scan on the
    /// walls at σ scores about `z_hit³ · 0.6`), 0 before the first correction.
    pub fit: f64,
    pub particles: usize,
}

pub struct Mcl {
    params: MclParams,
    field: LikelihoodField,
    particles: Vec<Particle>,
    spare: Vec<Particle>,
    /// KLD's occupied bins: an open-addressing set, [`EMPTY`] where free.
    bins: Vec<u64>,
    bins_used: usize,
    rng: ChaCha8Rng,
    w_slow: f64,
    w_fast: f64,
    last_odom: Option<[f64; 3]>,
    /// Beam end points in `base_link` with their `z_rand / range_max`: (x, y, floor).
    endpoints: Vec<[f64; 3]>,
    /// The best-weighted particle of the last correction: the estimate's cluster is around it.
    best: Option<[f64; 3]>,
    /// Its mean beam score.
    best_fit: f64,
    /// The spread (m, rad) of the particles weighed by the last correction, before
    /// resampling: random particles drawn in that resampling are not part of the belief yet
    /// (a person hiding part of a scan injects some; they must not make the chair lost).
    posterior_spread: Option<(f64, f64)>,
}

/// The estimate is the mean of the particles this near the best one (m, rad): a cloud split
/// over two places has no meaningful mean.
const CLUSTER_M: f64 = 0.5;
/// Beams per scan the end-point buffer is made for (more only grows it once).
const MAX_BEAMS_USED: usize = 600;
const CLUSTER_RAD: f64 = 0.5;
/// Of the random particles, this share is drawn near the best particle (a chair pushed or
/// slipped is most likely near where it was), the rest over the whole floor.
const LOCAL_SHARE: f64 = 0.5;
const LOCAL_SD_M: f64 = 1.0;
const LOCAL_SD_RAD: f64 = 0.6;

impl Mcl {
    pub fn new(field: LikelihoodField, params: MclParams, seed: u64) -> Self {
        let n = params.max_particles;
        Self {
            particles: Vec::with_capacity(n),
            spare: Vec::with_capacity(n),
            bins: vec![EMPTY; (2 * n).next_power_of_two()],
            bins_used: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            w_slow: 0.0,
            w_fast: 0.0,
            last_odom: None,
            best: None,
            best_fit: 0.0,
            posterior_spread: None,
            endpoints: Vec::with_capacity(4 * MAX_BEAMS_USED),
            field,
            params,
        }
    }

    /// Particles around `pose` (map frame) with the given standard deviations.
    pub fn init_at(&mut self, pose: [f64; 3], sd_m: f64, sd_theta: f64) {
        let n = self
            .params
            .max_particles
            .min(self.params.min_particles.max(1000));
        let (nx, nt) = (normal(sd_m), normal(sd_theta));
        self.particles.clear();
        for _ in 0..n {
            let p = [
                pose[0] + nx.sample(&mut self.rng),
                pose[1] + nx.sample(&mut self.rng),
                wrap(pose[2] + nt.sample(&mut self.rng)),
            ];
            self.particles.push(Particle {
                pose: p,
                weight: 1.0 / n as f64,
            });
        }
        self.restart(Some(pose));
    }

    /// Forgets the odometry, the fit averages and the best particle (a new belief).
    fn restart(&mut self, best: Option<[f64; 3]>) {
        self.last_odom = None;
        (self.w_slow, self.w_fast, self.best_fit) = (0.0, 0.0, 0.0);
        self.best = best;
        self.posterior_spread = None;
    }

    /// Particles over the whole free floor (global localisation).
    pub fn init_global(&mut self) {
        self.particles.clear();
        let n = self.params.max_particles;
        for _ in 0..n {
            let pose = self.random_pose();
            self.particles.push(Particle {
                pose,
                weight: 1.0 / n as f64,
            });
        }
        self.restart(None);
    }

    fn random_pose(&mut self) -> [f64; 3] {
        let cells = self.field.free_cells().max(1);
        let k = self.rng.gen_range(0..cells);
        let [x, y] = self.field.free_cell(k);
        [x, y, self.rng.gen_range(-PI..PI)]
    }

    /// A random particle: near the best one or anywhere on the free floor.
    fn injected_pose(&mut self) -> [f64; 3] {
        match self.best {
            Some(b) if self.rng.gen_bool(LOCAL_SHARE) => {
                let (n, t) = (normal(LOCAL_SD_M), normal(LOCAL_SD_RAD));
                [
                    b[0] + n.sample(&mut self.rng),
                    b[1] + n.sample(&mut self.rng),
                    wrap(b[2] + t.sample(&mut self.rng)),
                ]
            }
            _ => self.random_pose(),
        }
    }

    /// Moves every particle by the odometry's motion since the last call (`odom`: the pose in
    /// the odometry frame), with noise.
    pub fn predict(&mut self, odom: [f64; 3]) {
        let Some(last) = self.last_odom.replace(odom) else {
            return;
        };
        let (dx, dy) = (odom[0] - last[0], odom[1] - last[1]);
        let trans = dx.hypot(dy);
        let mut rot1 = if trans < 1e-4 {
            0.0
        } else {
            wrap(dy.atan2(dx) - last[2])
        };
        let mut trans_signed = trans;
        // Backwards: a small rotation and a negative translation, not a half turn.
        if rot1.abs() > PI / 2.0 {
            rot1 = wrap(rot1 - PI);
            trans_signed = -trans;
        }
        let rot2 = wrap(odom[2] - last[2] - rot1);
        let a = self.params.alpha;
        let sd = |v: f64| v.max(0.0).sqrt();
        let n_r1 = normal(sd(a[0] * rot1 * rot1 + a[1] * trans * trans));
        let n_t = normal(sd(a[2] * trans * trans + a[3] * (rot1 * rot1 + rot2 * rot2)));
        let n_r2 = normal(sd(a[0] * rot2 * rot2 + a[1] * trans * trans));
        for p in self.particles.iter_mut() {
            let r1 = rot1 - n_r1.sample(&mut self.rng);
            let t = trans_signed - n_t.sample(&mut self.rng) * trans_signed.signum();
            let r2 = rot2 - n_r2.sample(&mut self.rng);
            let th = p.pose[2] + r1;
            p.pose = [
                p.pose[0] + t * th.cos(),
                p.pose[1] + t * th.sin(),
                wrap(th + r2),
            ];
        }
    }

    /// Weighs the particles by `scans`, then resamples.
    pub fn correct(&mut self, scans: &[ScanView]) {
        if self.particles.is_empty() {
            return;
        }
        self.collect_endpoints(scans);
        let (mut total, mut best) = (0.0, (0.0, self.particles[0].pose));
        for k in 0..self.particles.len() {
            let w = self.likelihood(self.particles[k].pose);
            self.particles[k].weight = w;
            total += w;
            if w > best.0 {
                best = (w, self.particles[k].pose);
            }
        }
        self.best = Some(best.1);
        self.best_fit = (best.0 - 1.0) / self.endpoints.len().max(1) as f64;
        // The fit is the best particle's, not the mean's: the mean counts the random
        // particles too, and injecting more of them as it drops never ends.
        let fit = best.0;
        if self.w_slow == 0.0 {
            (self.w_slow, self.w_fast) = (fit, fit);
        }
        self.w_slow += self.params.alpha_slow * (fit - self.w_slow);
        self.w_fast += self.params.alpha_fast * (fit - self.w_fast);
        for p in self.particles.iter_mut() {
            p.weight /= total;
        }
        self.posterior_spread = Some(spread(&self.particles, |p| p.weight));
        self.resample();
    }

    /// The used beams' end points in `base_link`, once per correction: a particle then only
    /// moves them onto its pose.
    fn collect_endpoints(&mut self, scans: &[ScanView]) {
        self.endpoints.clear();
        for s in scans {
            let (sin, cos) = s.mount[2].sin_cos();
            let n = s.ranges.len();
            let step = (n / self.params.beams.max(1)).max(1);
            for i in (step / 2..n).step_by(step) {
                let r = s.ranges[i] as f64;
                if !(r.is_finite() && r > 0.0 && r < s.range_max) {
                    continue; // no echo or no reading: says nothing of where walls are
                }
                let a = s.angle_min + s.angle_increment * i as f64;
                let (bx, by) = (r * a.cos(), r * a.sin());
                let rand = self.params.z_rand / s.range_max;
                self.endpoints.push([
                    s.mount[0] + cos * bx - sin * by,
                    s.mount[1] + sin * bx + cos * by,
                    rand,
                ]);
            }
        }
    }

    /// `1 + Σ p³` over the collected beam end points.
    fn likelihood(&self, pose: [f64; 3]) -> f64 {
        let z_hit = self.params.z_hit;
        let (sin, cos) = pose[2].sin_cos();
        let mut w = 1.0;
        for &[x, y, rand] in &self.endpoints {
            let hit = self
                .field
                .hit(pose[0] + cos * x - sin * y, pose[1] + sin * x + cos * y)
                as f64;
            let p = z_hit * hit + rand;
            w += p * p * p;
        }
        w
    }

    /// Low-variance resampling to the KLD bound, with random particles where the fit dropped.
    fn resample(&mut self) {
        let p = self.params.clone();
        let ratio = self.w_fast / self.w_slow.max(1e-300) / p.recovery_below;
        let random_share = (1.0 - ratio).clamp(0.0, 1.0);
        let m = self.particles.len();
        let step = 1.0 / m as f64;
        let mut u = self.rng.gen_range(0.0..step);
        let (mut c, mut i) = (self.particles[0].weight, 0);
        self.spare.clear();
        self.bins.fill(EMPTY);
        self.bins_used = 0;
        let mut target = p.max_particles;
        while self.spare.len() < target {
            let pose = if self.rng.gen_bool(random_share) {
                self.injected_pose()
            } else {
                while u > c && i + 1 < m {
                    i += 1;
                    c += self.particles[i].weight;
                }
                u += step;
                if u > 1.0 {
                    u -= 1.0;
                    (c, i) = (self.particles[0].weight, 0);
                }
                self.particles[i].pose
            };
            self.spare.push(Particle { pose, weight: 0.0 });
            let key = bin(pose, p.bin_xy_m, p.bin_theta);
            if insert(&mut self.bins, key) {
                self.bins_used += 1;
                target = kld_bound(self.bins_used, p.kld_err, p.kld_z)
                    .clamp(p.min_particles, p.max_particles);
            }
        }
        let n = self.spare.len() as f64;
        for q in self.spare.iter_mut() {
            q.weight = 1.0 / n;
        }
        std::mem::swap(&mut self.particles, &mut self.spare);
    }

    /// The mean pose of the cluster around the best particle, and the spread of the belief
    /// (all particles as the last correction weighed them).
    pub fn estimate(&self) -> Estimate {
        let centre = self
            .best
            .unwrap_or_else(|| self.particles.first().map_or([0.0; 3], |p| p.pose));
        let near = |p: &&Particle| {
            let d = (p.pose[0] - centre[0]).hypot(p.pose[1] - centre[1]);
            d <= CLUSTER_M && wrap(p.pose[2] - centre[2]).abs() <= CLUSTER_RAD
        };
        let pose = mean_pose(self.particles.iter().filter(near)).unwrap_or(centre);
        let n = self.particles.len().max(1) as f64;
        let (spread_m, spread_theta) = self
            .posterior_spread
            .unwrap_or_else(|| spread(&self.particles, |_| 1.0 / n));
        Estimate {
            pose,
            spread_m,
            spread_theta,
            fit_ratio: self.w_fast / self.w_slow.max(1e-300),
            fit: self.best_fit,
            particles: self.particles.len(),
        }
    }
}

/// The weighted spread of particles (weights summing to 1): position (m, the root of the
/// mean squared distance from their mean) and heading (rad, circular).
fn spread(ps: &[Particle], weight: impl Fn(&Particle) -> f64) -> (f64, f64) {
    let (mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0);
    for p in ps {
        let w = weight(p);
        (x, y) = (x + w * p.pose[0], y + w * p.pose[1]);
        (s, c) = (s + w * p.pose[2].sin(), c + w * p.pose[2].cos());
    }
    let var: f64 = ps
        .iter()
        .map(|p| weight(p) * ((p.pose[0] - x).powi(2) + (p.pose[1] - y).powi(2)))
        .sum();
    let r = s.hypot(c).clamp(1e-12, 1.0);
    (var.max(0.0).sqrt(), (-2.0 * r.ln()).sqrt())
}

/// The mean of poses (the heading's circular mean); `None` for none.
fn mean_pose<'a>(ps: impl Iterator<Item = &'a Particle>) -> Option<[f64; 3]> {
    let (mut n, mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in ps {
        n += 1.0;
        x += p.pose[0];
        y += p.pose[1];
        s += p.pose[2].sin();
        c += p.pose[2].cos();
    }
    (n > 0.0).then(|| [x / n, y / n, s.atan2(c)])
}

/// Fox's bound: particles enough that the KL divergence stays below ε with probability 1 − δ
/// for `k` occupied bins.
fn kld_bound(k: usize, err: f64, z: f64) -> usize {
    if k <= 1 {
        return 1;
    }
    let k1 = (k - 1) as f64;
    let a = 2.0 / (9.0 * k1);
    (k1 / (2.0 * err) * (1.0 - a + a.sqrt() * z).powi(3)).ceil() as usize
}

const EMPTY: u64 = u64::MAX;

/// Inserts `key` into the set; true if it was not there. The set has twice the room of the
/// particles, so it never fills.
fn insert(set: &mut [u64], key: u64) -> bool {
    let mask = set.len() - 1;
    let mut i = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as usize & mask;
    loop {
        match set[i] {
            EMPTY => {
                set[i] = key;
                return true;
            }
            k if k == key => return false,
            _ => i = (i + 1) & mask,
        }
    }
}

fn bin(p: [f64; 3], xy: f64, th: f64) -> u64 {
    let ix = ((p[0] / xy).floor() as i64 & 0xFFFFF) as u64;
    let iy = ((p[1] / xy).floor() as i64 & 0xFFFFF) as u64;
    let it = (((p[2] + PI) / th).floor() as i64 & 0xFFF) as u64;
    (ix << 32) | (iy << 12) | it
}

/// A zero-mean normal deviate of deviation `sd` (0 if `sd` is not a finite number ≥ 0).
#[derive(Debug, Clone, Copy)]
struct Gauss(f64);

impl Gauss {
    fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        let z: f64 = rng.sample(StandardNormal);
        self.0 * z
    }
}

fn normal(sd: f64) -> Gauss {
    Gauss(if sd.is_finite() && sd > 0.0 { sd } else { 0.0 })
}

fn wrap(a: f64) -> f64 {
    let mut a = (a + PI).rem_euclid(2.0 * PI) - PI;
    if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests;
