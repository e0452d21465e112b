//! Shared helpers for the cross-crate tests in `tests/tests/`: particle set-ups.

use glam::DVec2;
use sph_core::{ParticleInit, Particles};

/// A 2D `nx × ny` lattice of spacing `dx` starting at `origin + dx/2`, density `rho0`, mass
/// `rho0 dx²`, every particle displaced by `jitter · dx` times a fixed pseudo-random vector in
/// `[-1, 1]²` (0 for a perfect lattice).
pub fn lattice_2d(nx: usize, ny: usize, dx: f64, rho0: f64, jitter: f64) -> Particles<DVec2> {
    let mut p = Particles::new();
    let mut rnd = uniform(0x9e37_79b9_7f4a_7c15);
    for j in 0..ny {
        for i in 0..nx {
            let x = DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * dx + DVec2::new(rnd(), rnd()) * (jitter * dx);
            p.add_fluid(ParticleInit { x, v: DVec2::ZERO, m: rho0 * dx * dx, rho: rho0 });
        }
    }
    p
}

/// A fixed-seed xorshift generator (Marsaglia 2003, shifts 13, 7, 17) of uniform numbers in
/// `[-1, 1]`: reproducible pseudo-random jitter and velocities for the tests.
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Water for the tests: rest density `rho0`, speed of sound `c0`, Tait's equation with
/// γ = 7, no background pressure, no viscosity.
pub fn tait_water(rho0: f64, c0: f64) -> sph_physics::Material {
    sph_physics::Material { rho0, c0, gamma: 7.0, background_pressure: 0.0, eos: sph_physics::EosKind::Tait, nu: 0.0 }
}
