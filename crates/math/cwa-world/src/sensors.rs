//! The ring of ultrasonic range sensors (Fig. 5.9).

use crate::error::{param, WorldError};
use crate::world::World;
use cwa_path::Vec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// One sensor's reading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Echo {
    /// An echo at this range from the sensor, metres.
    Range(f64),
    /// No echo: nothing within range, or a dropout. Never reported as 0 m.
    NoEcho,
}

impl Echo {
    /// The range, if any.
    pub fn range_m(&self) -> Option<f64> {
        match self {
            Echo::Range(r) => Some(*r),
            Echo::NoEcho => None,
        }
    }
}

/// Parameters of the ring. Defaults: 24 sensors 15° apart (sensor 0 facing
/// forward, counter-clockwise), mounted 0.35 m from the VCP, ranges
/// 0.05–3.0 m, a 15° beam sampled by 5 rays, 10 Hz, no noise, no dropouts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RingParams {
    /// Number of sensors.
    pub count: usize,
    /// Angle between neighbours, degrees (Fig. 5.9: 15°).
    pub spacing_deg: f64,
    /// Distance of each sensor from the VCP, m.
    pub mount_radius_m: f64,
    /// Shortest range the sensor reports (closer echoes read this), m.
    pub min_range_m: f64,
    /// Longest range; beyond it there is no echo, m.
    pub max_range_m: f64,
    /// Full beam width, degrees.
    pub beam_width_deg: f64,
    /// Rays cast across each beam (the shortest hit is the echo).
    pub rays_per_beam: usize,
    /// Readings per second (held between updates).
    pub update_hz: f64,
    /// Standard deviation of additive range noise, m.
    pub noise_sigma_m: f64,
    /// Probability that a reading is lost (no echo).
    pub dropout_probability: f64,
    /// Seed of the noise and dropouts.
    pub seed: u64,
}

impl Default for RingParams {
    fn default() -> Self {
        Self {
            count: 24,
            spacing_deg: 15.0,
            mount_radius_m: 0.35,
            min_range_m: 0.05,
            max_range_m: 3.0,
            beam_width_deg: 15.0,
            rays_per_beam: 5,
            update_hz: 10.0,
            noise_sigma_m: 0.0,
            dropout_probability: 0.0,
            seed: 0,
        }
    }
}

impl RingParams {
    /// Rejects nonsense, naming the field (`sensors.<name>`).
    pub fn validate(&self) -> Result<(), WorldError> {
        if !(1..=360).contains(&self.count) {
            return Err(param(
                "sensors.count",
                format!("must be 1 to 360, got {}", self.count),
            ));
        }
        if !(1..=64).contains(&self.rays_per_beam) {
            return Err(param(
                "sensors.rays_per_beam",
                format!("must be 1 to 64, got {}", self.rays_per_beam),
            ));
        }
        let pos = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(param(f, format!("must be a finite number > 0, got {v}")))
            }
        };
        pos("sensors.spacing_deg", self.spacing_deg)?;
        pos("sensors.max_range_m", self.max_range_m)?;
        pos("sensors.update_hz", self.update_hz)?;
        for (f, v) in [
            ("sensors.mount_radius_m", self.mount_radius_m),
            ("sensors.min_range_m", self.min_range_m),
            ("sensors.noise_sigma_m", self.noise_sigma_m),
            ("sensors.beam_width_deg", self.beam_width_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(param(f, format!("must be a finite number ≥ 0, got {v}")));
            }
        }
        if self.min_range_m >= self.max_range_m {
            return Err(param("sensors.min_range_m", "must be below max_range_m"));
        }
        if !(0.0..=1.0).contains(&self.dropout_probability) {
            return Err(param(
                "sensors.dropout_probability",
                format!("must be in [0, 1], got {}", self.dropout_probability),
            ));
        }
        if self.beam_width_deg >= 180.0 {
            return Err(param("sensors.beam_width_deg", "must be below 180"));
        }
        Ok(())
    }
}

/// The sensor ring with its last readings and its seeded generator.
#[derive(Debug, Clone)]
pub struct UltrasonicRing {
    params: RingParams,
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    readings: Vec<Echo>,
    next_update_s: f64,
    /// Per sensor, its direction in the chair frame, then each ray's
    /// (unit vectors, computed once: a scan only turns them by the heading).
    beams: Vec<(Vec2, Vec<Vec2>)>,
    /// Scratch of a scan, kept to allocate nothing once grown: the
    /// obstacles within the ring's reach, those in one beam, and one
    /// beam's ray directions in the world.
    near: Vec<u32>,
    in_beam: Vec<u32>,
    dirs: Vec<Vec2>,
}

/// The nearest of `readings` (one per sensor of a ring laid out by
/// `params`) as the distance from the VCP (range plus the mount radius) and
/// the unit direction towards it in the chair frame, or `None` if no sensor
/// has an echo. A non-finite range counts as the nearest (distance 0):
/// when in doubt, the obstacle is close.
pub fn nearest_echo(readings: &[Echo], params: &RingParams) -> Option<(f64, Vec2)> {
    readings
        .iter()
        .enumerate()
        .filter_map(|(i, e)| {
            e.range_m().map(|r| {
                let d = r + params.mount_radius_m;
                (if d.is_finite() { d.max(0.0) } else { 0.0 }, i)
            })
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(d, i)| {
            let a = (i as f64 * params.spacing_deg).to_radians();
            (d, Vec2::new(a.cos(), a.sin()))
        })
}

impl UltrasonicRing {
    /// Makes the ring (validated).
    pub fn new(params: RingParams) -> Result<Self, WorldError> {
        params.validate()?;
        let noise = (params.noise_sigma_m > 0.0)
            .then(|| Normal::new(0.0, params.noise_sigma_m).ok())
            .flatten();
        let half = 0.5 * params.beam_width_deg.to_radians();
        let unit = |a: f64| Vec2::new(a.cos(), a.sin());
        let beams = (0..params.count)
            .map(|i| {
                let a = (i as f64 * params.spacing_deg).to_radians();
                let rays = (0..params.rays_per_beam)
                    .map(|k| {
                        let off = if params.rays_per_beam == 1 {
                            0.0
                        } else {
                            -half + 2.0 * half * k as f64 / (params.rays_per_beam - 1) as f64
                        };
                        unit(a + off)
                    })
                    .collect();
                (unit(a), rays)
            })
            .collect();
        Ok(Self {
            params,
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            noise,
            readings: vec![Echo::NoEcho; params.count],
            next_update_s: 0.0,
            beams,
            near: Vec::new(),
            in_beam: Vec::new(),
            dirs: Vec::with_capacity(params.rays_per_beam),
        })
    }

    /// Reserves the scan's scratch lists for every obstacle of `world`, so
    /// that no scan in it allocates (otherwise they grow on the first
    /// scans, once).
    pub fn reserve_for(&mut self, world: &World) {
        let n = world.obstacles().len();
        self.near.reserve(n.saturating_sub(self.near.len()));
        self.in_beam.reserve(n.saturating_sub(self.in_beam.len()));
    }

    /// The parameters.
    pub fn params(&self) -> &RingParams {
        &self.params
    }

    /// Direction of sensor `i` in the chair frame, radians (sensor 0 forward).
    pub fn sensor_angle_rad(&self, i: usize) -> f64 {
        (i as f64 * self.params.spacing_deg).to_radians()
    }

    /// The last readings.
    pub fn readings(&self) -> &[Echo] {
        &self.readings
    }

    /// At time `t_s`, takes new readings if an update is due (every
    /// `1/update_hz` s) and returns whether it did; between updates the last
    /// readings are held.
    pub fn update(
        &mut self,
        t_s: f64,
        world: &World,
        vcp_in_world: Vec2,
        heading_rad: f64,
    ) -> bool {
        if t_s + 1e-12 < self.next_update_s {
            return false;
        }
        self.next_update_s = t_s + 1.0 / self.params.update_hz;
        self.scan(world, vcp_in_world, heading_rad);
        true
    }

    /// Takes one reading from every sensor now: rays across each beam from
    /// the sensor's mount point, the shortest hit within `max_range_m`,
    /// plus noise, clamped to `[min_range_m, max_range_m]`; a dropout or no
    /// hit gives [`Echo::NoEcho`].
    ///
    /// Through the broad phase: the obstacles whose box meets the square
    /// of half side `mount_radius_m + max_range_m` about the VCP are
    /// gathered once, each beam keeps those whose box meets the box of its
    /// rays, and each ray asks only these, so the readings are those of
    /// asking every obstacle ([`World::ray_cast`]) at a cost set by what is
    /// within reach, not by the size of the world. Allocates nothing once
    /// the scratch lists have grown.
    pub fn scan(&mut self, world: &World, vcp_in_world: Vec2, heading_rad: f64) -> &[Echo] {
        let p = self.params;
        let (sh, ch) = heading_rad.sin_cos();
        let turn = |u: &Vec2| Vec2::new(ch * u.x - sh * u.y, sh * u.x + ch * u.y);
        let reach_m = (p.mount_radius_m + p.max_range_m) * (1.0 + 1e-9) + 1e-6;
        world.obstacles_near(vcp_in_world, reach_m, &mut self.near);
        for i in 0..p.count {
            let (axis, rays) = &self.beams[i];
            let mount = vcp_in_world + turn(axis) * p.mount_radius_m;
            let mut best: Option<f64> = None;
            if !self.near.is_empty() {
                self.dirs.clear();
                self.dirs.extend(rays.iter().map(turn));
                let (mut lo, mut hi) = (mount, mount);
                for d in &self.dirs {
                    let end = mount + d * p.max_range_m;
                    lo = lo.inf(&end);
                    hi = hi.sup(&end);
                }
                let (lo, hi) = (lo.add_scalar(-1e-6), hi.add_scalar(1e-6));
                self.in_beam.clear();
                self.in_beam.extend(self.near.iter().copied().filter(|&j| {
                    world.obstacle_box(j as usize).is_some_and(|(a, b)| {
                        a.x <= hi.x && lo.x <= b.x && a.y <= hi.y && lo.y <= b.y
                    })
                }));
                for dir in &self.dirs {
                    if let Some(t) = world.ray_cast_among(&self.in_beam, mount, *dir, p.max_range_m)
                    {
                        best = Some(best.map_or(t, |b: f64| b.min(t)));
                    }
                }
            }
            let dropped =
                p.dropout_probability > 0.0 && self.rng.random::<f64>() < p.dropout_probability;
            self.readings[i] = match (best, dropped) {
                (Some(r), false) => {
                    let noisy = r + self.noise.map_or(0.0, |n| n.sample(&mut self.rng));
                    if noisy > p.max_range_m {
                        Echo::NoEcho
                    } else {
                        Echo::Range(noisy.max(p.min_range_m))
                    }
                }
                _ => Echo::NoEcho,
            };
        }
        &self.readings
    }

    /// The nearest reading as the distance from the VCP; see
    /// [`nearest_echo`].
    pub fn nearest(&self) -> Option<(f64, Vec2)> {
        nearest_echo(&self.readings, &self.params)
    }
}
