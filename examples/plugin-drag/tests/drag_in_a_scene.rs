//! The plugin API's acceptance test: a plugin from outside the sph crates runs in a scene.

use glam::DVec2;
use sph_app::build::{SceneVisitor, build_simulation, parse_scene};
use sph_app::scene::Precision;
use sph_kernels::prelude::*;
use sph_kernels::{KernelKind, WendlandC2};
use sph_plugin_drag::{DRAG_WORK, LinearDrag};

/// A free block (no walls, no gravity) moving uniformly: pressure and viscosity forces vanish
/// (uniform density, no relative motion), so only the drag acts and every particle follows
/// `v(t) = v0 e^(−k t)`.
const SCENE: &str = r#"Scene(
    dimension: 2,
    spacing: 0.05,
    material: (c0: Some(20.0)),
    fluid: [Block(lo: [0.0, 0.0], hi: [0.5, 0.5], velocity: [1.0, 0.5], hydrostatic: false)],
    physics: [Continuity(diffusion: None), EquationOfState, PressureForce, ArtificialViscosity(alpha: 0.1)],
    integrator: PredictorCorrector,
    time_step: Fixed(1e-3),
    end_time: 0.5,
)"#;

struct Check;
impl SceneVisitor for Check {
    type Output = ();
    fn visit<V: SphVector, K: Kernel>(self, kernel: K) {
        let scene = parse_scene(SCENE, "drag.ron").unwrap();
        let k = 2.0;
        let drag: Box<dyn sph_physics::Plugin<V, K>> = Box::new(LinearDrag::new(k, V::ZERO));
        let mut sim = build_simulation::<V, K>(&scene, kernel, "drag.ron", vec![drag]).unwrap();
        assert!(sim.plugin_names().contains(&"linear_drag"));
        assert!(sim.particles().scalar_handle(DRAG_WORK).is_ok(), "the plugin's own field exists");
        for _ in 0..500 {
            sim.step().unwrap();
        }
        let t = sim.time();
        let v0 = V::from_fn(|i| V::Real::of([1.0, 0.5][i]));
        let exact = v0 * V::Real::of((-k * t).exp());
        for v in sim.particles().v() {
            let err = (*v - exact).length().as_f64() / exact.length().as_f64();
            assert!(err < 1e-6, "v = {v:?}, exact {exact:?}, relative error {err:e}");
        }
    }
}

#[test]
fn a_downstream_drag_plugin_runs_in_a_scene() {
    let scene = parse_scene(SCENE, "drag.ron").unwrap();
    // The scene is 2D, f64, Wendland C2, so the visitor runs with those types. A program that
    // takes any scene calls `dispatch(&scene, Check)` instead, which compiles the visitor for
    // every dimension x precision x kernel (24 copies of the solver: minutes of build time).
    assert_eq!((scene.dimension, scene.precision, scene.kernel), (2, Precision::F64, KernelKind::WendlandC2));
    Check.visit::<DVec2, WendlandC2>(WendlandC2);
}
