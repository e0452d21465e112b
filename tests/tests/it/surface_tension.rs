//! The Akinci et al. (2013) cohesion + curvature forces are pair forces, antisymmetric for
//! equal masses (`k_ab` and both terms change sign under `a ↔ b`): on an irregular blob with a
//! free surface, where every particle feels a net force, the total force `Σ m_a a_a` is zero
//! to round-off (Newton's third law).

use glam::DVec2;
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::NeighborKind;
use sph_physics::plugins::AkinciSurfaceTension;
use sph_physics::{EosKind, IntegratorKind, Material, Pipeline, Simulation, SimulationSetup, TimeStepControl};
use sph_tests::lattice_2d;

#[test]
fn akinci_forces_conserve_momentum() {
    let dx = 0.01;
    let h = 1.5 * dx;
    let mut pipeline = Pipeline::new();
    pipeline.push(Box::new(AkinciSurfaceTension::new(1.0, 0.0)));
    let mut sim = Simulation::new(SimulationSetup {
        particles: lattice_2d(16, 12, dx, 1000.0, 0.2),
        search: NeighborKind::Grid.build::<DVec2>(2.0 * h, None).unwrap(),
        pipeline,
        kernel: SmoothingKernel::new(WendlandC2, h),
        material: Material {
            rho0: 1000.0,
            c0: 5.0,
            gamma: 7.0,
            background_pressure: 0.0,
            eos: EosKind::Linear,
            nu: 0.0,
        },
        gravity: DVec2::ZERO,
        integrator: IntegratorKind::PredictorCorrector,
        time_step: TimeStepControl::Fixed(1e-4),
    })
    .unwrap();
    sim.step().unwrap();
    let p = sim.particles();
    let n = p.n_fluid();
    let total: DVec2 = (0..n).map(|i| p.a()[i] * p.m()[i]).sum();
    let scale: f64 = (0..n).map(|i| (p.a()[i] * p.m()[i]).length()).sum();
    println!("Σ m a = {total:?}, Σ |m a| = {scale:.3e}");
    assert!(scale > 0.0, "the forces vanish: nothing was tested");
    assert!(total.length() < 1e-12 * scale, "net force {total:?} against Σ|m a| = {scale:e}");
}
