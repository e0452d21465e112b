//! Scenes: shipped scenes parse and run a few steps; a scene holds only the plugins it names
//! and allocates only their fields; bad scenes give located errors.

use sph_app::build::{load_scene, parse_scene};

/// The plugins and optional fields a scene's simulation holds, from the library's own set-up
/// (`sph check`'s), so this test instantiates no solver code of its own.
fn inspect(path: &'static str, text: String) -> (Vec<&'static str>, Vec<String>, Vec<String>) {
    let scene = parse_scene(&text, path).unwrap();
    let s = sph_app::commands::check::set_up(&scene, path).unwrap_or_else(|e| panic!("{e}"));
    (s.plugins, s.scalar_fields, s.vector_fields)
}

fn scene_text(physics: &str) -> String {
    format!(
        r#"Scene(
    spacing: 0.1,
    material: (expected_max_speed: Some(1.0)),
    gravity: [0.0, -9.81],
    fluid: [Block(lo: [0.0, 0.0], hi: [1.0, 1.0])],
    walls: [Tank(lo: [0.0, 0.0], hi: [1.0, 1.5], layers: 3)],
    physics: [{physics}],
    end_time: 0.01,
)"#
    )
}

#[test]
fn a_scene_runs_only_the_plugins_it_names_and_allocates_only_their_fields() {
    let text = scene_text("SummationDensity, EquationOfState, PressureForce, BodyForce, DynamicBoundary");
    let (plugins, scalars, vectors) = inspect("a.ron", text);
    assert_eq!(plugins, ["summation_density", "equation_of_state", "pressure_force", "body_force", "dynamic_boundary"]);
    assert_eq!(scalars, ["drho_dt"], "only the dynamic boundary needs a density rate");
    assert!(vectors.is_empty(), "no wall velocity without Adami walls");

    let text = scene_text("SummationDensity, EquationOfState, PressureForce");
    let (plugins, scalars, vectors) = inspect("b.ron", text);
    assert_eq!(plugins.len(), 3);
    assert!(scalars.is_empty() && vectors.is_empty(), "no optional field at all: {scalars:?} {vectors:?}");

    let text = scene_text("Continuity(), EquationOfState, AdamiWall, PressureForce, ArtificialViscosity(alpha: 0.1)");
    let (plugins, scalars, vectors) = inspect("c.ron", text.clone());
    assert_eq!((scalars, vectors), (vec!["drho_dt".to_string()], vec!["wall_velocity".to_string()]));
    // the dam breaks' pipeline: the continuity equation joins the force sweep
    assert_eq!(plugins, ["equation_of_state", "adami_wall", "continuity_density+pressure_force+artificial_viscosity"]);
    let (plugins, _, _) = inspect("c2.ron", text.replace("end_time: 0.01,", "end_time: 0.01, fuse_forces: false,"));
    assert_eq!(
        plugins,
        ["continuity_density", "equation_of_state", "adami_wall", "pressure_force", "artificial_viscosity"]
    );

    // Antuono's δ-SPH needs the renormalised density gradient; the damping needs nothing
    let text = scene_text(
        "Continuity(diffusion: Antuono(delta: 0.1)), EquationOfState, PressureForce, Damping(tau: 0.1, until: 0.5)",
    );
    let (plugins, scalars, vectors) = inspect("d.ron", text);
    assert_eq!(plugins, ["continuity_density", "equation_of_state", "pressure_force", "velocity_damping"]);
    assert_eq!((scalars, vectors), (vec!["drho_dt".to_string()], vec!["grad_rho".to_string()]));
}

/// An implicit pressure solver replaces the density, equation-of-state and pressure plugins:
/// the scene names only the other physics, DFSPH keeps its three warm-start fields and IISPH
/// none (its warm start is `p`); a weakly-compressible pressure plugin beside it is an error.
#[test]
fn an_implicit_pressure_solver_holds_only_its_own_fields() {
    let with = |solver: &str, physics: &str| {
        scene_text(physics).replace("end_time: 0.01,", &format!("end_time: 0.01, pressure_solver: {solver},"))
    };
    let (plugins, scalars, vectors) = inspect(
        "dfsph.ron",
        with("Dfsph(tolerances: (max_density_error: 1e-3))", "ArtificialViscosity(alpha: 0.05), BodyForce"),
    );
    assert_eq!(plugins, ["artificial_viscosity", "body_force"]);
    assert_eq!(scalars, ["dfsph_alpha", "dfsph_kappa", "dfsph_kappa_v"]);
    assert!(vectors.is_empty());
    // the published summation density is a scene option
    let (plugins, _, _) = inspect("summation.ron", with("Dfsph(density: Summation)", "BodyForce"));
    assert_eq!(plugins, ["body_force"]);
    let e = parse_scene(&with("Iisph(density: Continuity)", "BodyForce"), "c.ron").unwrap_err().to_string();
    assert!(e.contains("c.ron:") && e.contains("Continuity"), "an unknown density is located: {e}");
    let (plugins, scalars, vectors) = inspect("iisph.ron", with("Iisph()", "BodyForce"));
    assert_eq!(plugins, ["body_force"]);
    assert!(scalars.is_empty() && vectors.is_empty(), "{scalars:?} {vectors:?}");

    let e = parse_scene(&with("Dfsph()", "BodyForce, PressureForce"), "p.ron").unwrap_err().to_string();
    assert!(e.contains("p.ron") && e.contains("physics[1]") && e.contains("remove it"), "{e}");
    let e = parse_scene(&with("Iisph(tolerances: (max_density_error: 0.5))", "BodyForce"), "t.ron")
        .unwrap_err()
        .to_string();
    assert!(e.contains("pressure_solver.tolerances.max_density_error") && e.contains("0.5"), "{e}");
    let e = parse_scene(&with("Dfsph(max_dt: -1.0)", "BodyForce"), "d.ron").unwrap_err().to_string();
    assert!(e.contains("pressure_solver.max_dt"), "{e}");
    // Chebyshev acceleration: a spectral radius in (0, 1), or None
    inspect("cheb.ron", with("Iisph(chebyshev: Some(0.95))", "BodyForce"));
    for bad in ["Some(1.0)", "Some(0.0)", "Some(-0.5)"] {
        let e = parse_scene(&with(&format!("Dfsph(chebyshev: {bad})"), "BodyForce"), "r.ron").unwrap_err().to_string();
        assert!(e.contains("r.ron") && e.contains("pressure_solver.chebyshev") && e.contains("(0, 1)"), "{e}");
    }
    // the Jacobi relaxation: a factor in (0, 1), or None for the kernel's automatic one
    inspect("omega.ron", with("Iisph(omega: Some(0.4))", "BodyForce"));
    for bad in ["Some(1.0)", "Some(0.0)", "Some(-0.1)", "Some(NaN)"] {
        let e = parse_scene(&with(&format!("Dfsph(omega: {bad})"), "BodyForce"), "w.ron").unwrap_err().to_string();
        assert!(e.contains("w.ron") && e.contains("pressure_solver.omega") && e.contains("(0, 1)"), "{e}");
    }
    let e = parse_scene(&with("Dfsph(tolerance: 1e-3)", "BodyForce"), "u.ron").unwrap_err().to_string();
    assert!(e.contains("u.ron:") && e.contains("tolerance"), "a typo is located: {e}");
    let lattice = with("Dfsph()", "BodyForce").replace("hi: [1.0, 1.0])", "hi: [1.0, 1.0], mass: Lattice)");
    let e = parse_scene(&lattice, "l.ron").unwrap_err().to_string();
    assert!(e.contains("fluid[0].mass") && e.contains("Rest"), "{e}");
}

#[test]
fn shipped_scenes_parse_and_step() {
    for (path, coarsen) in [
        ("../scenes/hydrostatic_2d.ron", 4.0),
        ("../scenes/dam_break_2d.ron", 4.0),
        ("../scenes/dam_break_3d.ron", 4.0),
        ("../scenes/dam_break_3d_dfsph.ron", 4.0),
        ("../scenes/poiseuille_2d.ron", 2.0),
        ("../scenes/taylor_green_2d.ron", 2.0),
        ("../scenes/heat_conduction_2d.ron", 2.0),
        ("../scenes/laplace_droplet_2d.ron", 2.0),
        ("../scenes/laplace_droplet_3d.ron", 2.0),
    ] {
        let mut scene = load_scene(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
        scene.spacing *= coarsen; // coarse: a smoke test of every shipped scene
        let r = sph_app::runner::run_scene(
            &scene,
            path,
            &sph_app::runner::RunOptions { end_time: Some(0.002), ..Default::default() },
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(r.steps > 0 && r.fluid > 0, "{path}");
    }
}

#[test]
fn bad_scenes_give_located_errors() {
    let e = parse_scene("Scene(spacing: 0.1, viscosty: 1.0)", "typo.ron").unwrap_err().to_string();
    assert!(e.starts_with("typo.ron:1:"), "{e}");
    assert!(e.contains("viscosty"), "{e}");
    let text = scene_text("PressureForce").replace("spacing: 0.1", "spacing: 0.1, h_over_dx: 0.4");
    let e = parse_scene(&text, "h.ron").unwrap_err().to_string();
    assert!(e.contains("h_over_dx") && e.contains("0.4"), "{e}");
    let text = scene_text("PressureForce").replace("layers: 3", "layers: 1");
    let e = parse_scene(&text, "w.ron").unwrap_err().to_string();
    assert!(e.contains("walls[0].layers") && e.contains("use at least 3"), "{e}");
    let text = scene_text("PressureForce").replace("material: (expected_max_speed: Some(1.0)),", "");
    let e = parse_scene(&text, "m.ron").unwrap_err().to_string();
    assert!(e.contains("c0"), "{e}");
    let text = scene_text("PressureForce, Damping(tau: 0.0, until: 1.0)");
    let e = parse_scene(&text, "t.ron").unwrap_err().to_string();
    assert!(e.contains("physics[1]") && e.contains("tau > 0"), "{e}");
    let text = scene_text("Continuity(diffusion: Antuono(delta: -0.1)), PressureForce");
    let e = parse_scene(&text, "a.ron").unwrap_err().to_string();
    assert!(e.contains("physics[0].diffusion") && e.contains("delta"), "{e}");
}

/// Internal-flow plugins declare what they use: shifting and the transport velocity write the
/// advection correction `shift_velocity`; laminar viscosity needs nothing; a pressure force
/// followed by laminar viscosity is one fused sweep.
#[test]
fn internal_flow_plugins_allocate_only_their_fields() {
    let text = scene_text("SummationDensity, EquationOfState, PressureForce, LaminarViscosity()")
        .replace("material: (", "material: (nu: 1e-3, ");
    let (plugins, scalars, vectors) = inspect("v.ron", text);
    assert_eq!(plugins, ["summation_density", "equation_of_state", "pressure_force+laminar_viscosity"]);
    assert!(scalars.is_empty() && vectors.is_empty(), "{scalars:?} {vectors:?}");
    for shift in ["Shifting()", "TransportVelocity()"] {
        let text = scene_text(&format!("SummationDensity, EquationOfState, {shift}, PressureForce"));
        let (_, scalars, vectors) = inspect("s.ron", text);
        assert!(scalars.is_empty(), "{shift}: {scalars:?}");
        assert_eq!(vectors, ["shift_velocity"], "{shift}");
    }
}

/// A tank in a domain periodic along x is a channel: walls only across y.
#[test]
fn a_tank_has_no_walls_across_periodic_axes() {
    let text = r#"Scene(
    spacing: 0.1,
    domain: Some((lo: [0.0, -1.0], hi: [1.0, 2.0], periodic: [true, false])),
    material: (expected_max_speed: Some(1.0)),
    fluid: [Block(lo: [0.0, 0.0], hi: [1.0, 1.0], hydrostatic: false)],
    walls: [Tank(lo: [0.0, 0.0], hi: [1.0, 1.0], layers: 3, open_top: false)],
    physics: [SummationDensity, EquationOfState, PressureForce],
    end_time: 0.01,
)"#;
    let scene = parse_scene(text, "channel.ron").unwrap();
    let p = sph_app::build::particles_of::<glam::DVec2>(&scene);
    assert_eq!((p.n_fluid(), p.n_boundary()), (100, 2 * 3 * 10), "two plates of 3 layers × 10 columns");
    assert!(p.x()[p.boundary()].iter().all(|x| x.x > 0.0 && x.x < 1.0), "no wall particle beyond the period");
}

#[test]
fn bad_internal_flow_scenes_give_located_errors() {
    // laminar viscosity without a viscosity
    let text = scene_text("SummationDensity, EquationOfState, PressureForce, LaminarViscosity()");
    let e = parse_scene(&text, "nu.ron").unwrap_err().to_string();
    assert!(e.contains("physics[3]") && e.contains("material.nu"), "{e}");
    // a period that is not a whole number of spacings leaves a seam
    let text = scene_text("PressureForce").replace(
        "spacing: 0.1,",
        "spacing: 0.1, domain: Some((lo: [0.0, -1.0], hi: [1.05, 2.0], periodic: [true, false])),",
    );
    let e = parse_scene(&text, "seam.ron").unwrap_err().to_string();
    assert!(e.contains("domain") && e.contains("whole number of spacings") && e.contains("10 or 11"), "{e}");
    // Taylor–Green is 2D and needs a square block
    let text =
        scene_text("PressureForce").replace("hi: [1.0, 1.0])", "hi: [1.0, 0.5], flow: Some(TaylorGreen(u_max: 1.0)))");
    let e = parse_scene(&text, "tg.ron").unwrap_err().to_string();
    assert!(e.contains("fluid[0]") && e.contains("square"), "{e}");
    let text = scene_text("PressureForce, Shifting(coefficient: -1.0)");
    let e = parse_scene(&text, "sh.ron").unwrap_err().to_string();
    assert!(e.contains("physics[1]") && e.contains("coefficient"), "{e}");
    let text = scene_text("PressureForce, TransportVelocity(background_pressure: Some(0.0))");
    let e = parse_scene(&text, "tv.ron").unwrap_err().to_string();
    assert!(e.contains("physics[1].background_pressure"), "{e}");
}

/// Heat physics allocates its fields only when named: temperature, conductivity and heat
/// capacity (set per block and wall) plus the rate; a scene without it allocates none.
#[test]
fn heat_fields_exist_only_with_heat_physics() {
    let text =
        scene_text("SummationDensity, EquationOfState, PressureForce, HeatConduction, Buoyancy(beta: 2e-4, t0: 293.0)");
    let (plugins, scalars, vectors) = inspect("heat.ron", text);
    assert_eq!(plugins[3..], ["heat_conduction", "buoyancy"]);
    assert_eq!(scalars, ["temperature", "conductivity", "heat_capacity", "dtemperature_dt"]);
    assert!(vectors.is_empty());
    let text = scene_text("SummationDensity, EquationOfState, PressureForce");
    let (_, scalars, _) = inspect("cold.ron", text);
    assert!(scalars.is_empty(), "{scalars:?}");
    let text = scene_text("HeatConduction").replace("material: (", "material: (heat_capacity: 0.0, ");
    let e = parse_scene(&text, "c.ron").unwrap_err().to_string();
    assert!(e.contains("material.heat_capacity"), "{e}");
}

/// Surface tension allocates the colour (set per block), normal and curvature fields only when
/// named.
#[test]
fn surface_tension_fields_exist_only_with_surface_tension() {
    let text = scene_text("SummationDensity, EquationOfState, PressureForce, SurfaceTension()")
        .replace("hi: [1.0, 1.0])", "hi: [1.0, 1.0], colour: 1.0)");
    let (plugins, scalars, vectors) = inspect("st.ron", text);
    assert_eq!(plugins[3], "surface_tension_csf");
    assert_eq!(scalars, ["colour", "curvature"]);
    assert_eq!(vectors, ["normal"]);
    let text =
        scene_text("PressureForce, SurfaceTension()").replace("material: (", "material: (surface_tension: -1.0, ");
    let e = parse_scene(&text, "bad.ron").unwrap_err().to_string();
    assert!(e.contains("material.surface_tension"), "{e}");
}

/// The shipped DFSPH scene at a coarse spacing (dx = 0.05 m, 2 000 fluid particles), changed
/// by `adjust`, run to `end_time`: the run and its pressure solver's totals.
fn run_coarse_dfsph_scene(
    end_time: f64,
    adjust: impl FnOnce(&mut sph_app::scene::Scene),
) -> (sph_app::runner::RunResult, sph_physics::SolverTotals) {
    let path = "../scenes/dam_break_3d_dfsph.ron";
    let mut scene = load_scene(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    scene.spacing = 0.05;
    adjust(&mut scene);
    let opts = sph_app::runner::RunOptions { end_time: Some(end_time), ..Default::default() };
    let r = sph_app::runner::run_scene(&scene, path, &opts).unwrap_or_else(|e| panic!("{e}"));
    let (name, totals) = r.pressure_solver.as_ref().expect("the scene runs DFSPH");
    assert_eq!(name, "dfsph");
    let totals = *totals;
    (r, totals)
}

/// The shipped DFSPH scene at a coarse spacing (dx = 0.05 m) to 0.2 s without its force
/// condition (its viscous one, 16 ms here, does not bind), so that the steps are the
/// solver's 5 ms `max_dt` (40 steps) and the solves long, with `adjust` applied to its
/// `Dfsph(..)`: asserts the density measured at each step stays within the 5e-4 tolerance
/// (the measured feedback) and returns the mean iterations a step. `label` names the run.
fn iterations_at_5_ms_steps(label: &str, adjust: impl FnOnce(&mut Option<f64>, &mut Option<f64>)) -> f64 {
    use sph_app::scene::PressureSolverSpec;
    let (r, totals) = run_coarse_dfsph_scene(0.2, |scene| {
        scene.time_step = sph_physics::TimeStepControl::Adaptive { cfl: 0.4, force: 1.0, viscous: 0.0625 };
        let PressureSolverSpec::Dfsph { chebyshev, omega, .. } = &mut scene.pressure_solver else { panic!("DFSPH") };
        adjust(chebyshev, omega);
    });
    println!(
        "{label}: {} steps, {:.2} iterations/step, measured error max {:.3e}",
        r.steps,
        totals.mean_density_iterations(),
        totals.max_density_error
    );
    assert!(totals.max_density_error <= 5e-4, "{label}: {:.3e}", totals.max_density_error);
    totals.mean_density_iterations()
}

/// A scene's `chebyshev: Some(ρ)` reaches the solver: at the long solves of
/// [`iterations_at_5_ms_steps`] it takes fewer iterations a step with it (measured 5.08
/// against 10.22 at the scene's ω = 0.6), both runs within the tolerance.
#[test]
fn a_scenes_chebyshev_option_accelerates_its_solver() {
    let plain = iterations_at_5_ms_steps("plain", |chebyshev, _| *chebyshev = None);
    let fast = iterations_at_5_ms_steps("Some(0.95)", |chebyshev, _| *chebyshev = Some(0.95));
    assert!(fast < 0.8 * plain, "{fast:.2} iterations a step with Chebyshev against {plain:.2}");
}

/// A scene's `omega` reaches the solver: at the long solves of [`iterations_at_5_ms_steps`]
/// the DFSPH scene takes fewer iterations a step with its shipped `Some(0.6)` than with the
/// automatic ω (0.5 for the cubic spline at h/dx = 1 in 3D), both within the tolerance.
/// Jacobi's smooth modes, the slow ones, shrink by `1 − ω λ` an iteration, so the
/// iterations go as 1/ω: at most 0.9 of them here.
#[test]
fn a_scenes_omega_reaches_its_solver() {
    let auto = iterations_at_5_ms_steps("automatic ω", |_, omega| {
        assert_eq!(*omega, Some(0.6), "the shipped scene's ω");
        *omega = None;
    });
    let shipped = iterations_at_5_ms_steps("ω = 0.6", |_, omega| *omega = Some(0.6));
    assert!(shipped < 0.9 * auto, "{shipped:.2} iterations a step with ω = 0.6 against {auto:.2}");
}

/// The DFSPH scene's solver holds a layer at rest: its fluid replaced by a 0.3 m layer over
/// the whole tank floor (dx = 0.05 m, 2 400 fluid particles), 0.5 s at its own steps. With
/// the shipped ω = 0.6 (ω λ_max = 1.69 on the lattice) the layer stands: it moves at most
/// 5% of √(gH) (8.6 cm/s; measured 3.0 cm/s) and the solve converges in at most 40
/// iterations a step on average (measured 7.0), within the tolerance at every step. The
/// test fails past the lattice bound: ω = 0.75 (ω λ_max = 2.11) took 111.6 iterations a
/// step, reached a density error of 7.5e-3 and 0.30 m/s (measured). ω = 0.7 (1.97) passes
/// it at rest but lost the tolerance in the disordered flow of the 3D dam break (5.5e-3 at
/// 7 936 particles; docs/performance.md, "The relaxation factor").
#[test]
fn the_dfsph_scenes_solver_holds_a_layer_at_rest() {
    use sph_app::scene::{FluidSpec, PressureSolverSpec};
    let mut eta = 0.0;
    let (r, totals) = run_coarse_dfsph_scene(0.5, |scene| {
        let PressureSolverSpec::Dfsph { tolerances, .. } = scene.pressure_solver else { panic!("DFSPH") };
        eta = tolerances.max_density_error;
        let FluidSpec::Block { hi, .. } = &mut scene.fluid[0] else { panic!("a block") };
        *hi = vec![2.0, 0.5, 0.3];
    });
    // the fastest fluid particle after every step
    let vmax = r.gauges.iter().map(|g| g.max_speed).fold(0.0, f64::max);
    let last = r.gauges.last().map_or(0.0, |g| g.time);
    assert!(last >= 0.5 - 1e-9, "sampled to the end: the last sample at t = {last}");
    println!(
        "{} steps, {:.2} iterations/step, density error mean {:.3e} max {:.3e}, max |v| {vmax:.4} m/s",
        r.steps,
        totals.mean_density_iterations(),
        totals.mean_density_error(),
        totals.max_density_error
    );
    assert!(totals.max_density_error <= eta, "{:.3e}", totals.max_density_error);
    assert!(totals.mean_density_iterations() < 40.0, "{:.1} iterations a step", totals.mean_density_iterations());
    assert!(vmax < 0.05 * (9.81f64 * 0.3).sqrt(), "a layer at rest moves at {vmax:.4} m/s");
}

/// The DFSPH scene (cubic spline at h/dx = 1, 2 wall layers) collapses the column at a
/// coarse spacing (dx = 0.05 m, 2 000 fluid particles) to t = 0.2 s, past T = 1.19 where the
/// front's lead on Martin & Moyce 1952 peaks (10.9% at dx = 0.0317 m, docs/validation.md):
/// the density measured at each step stays within the scene's density tolerance (the
/// solver's measured feedback), no mass is lost, and the front stays within 25% of the
/// experiment (the issue puts SPlisHSPlasH 12–24% ahead on this scene between t = 0.1 and
/// 0.4 s).
#[test]
fn the_dfsph_scene_collapses_within_its_density_tolerance() {
    use sph_app::scene::PressureSolverSpec;
    let mut eta = 0.0;
    let (r, totals) = run_coarse_dfsph_scene(0.2, |scene| {
        let PressureSolverSpec::Dfsph { tolerances, .. } = scene.pressure_solver else {
            panic!("the scene runs DFSPH")
        };
        eta = tolerances.max_density_error;
    });
    println!(
        "{} steps, {:.2} iterations/step, density error mean {:.3e} max {:.3e}",
        r.steps,
        totals.mean_density_iterations(),
        totals.mean_density_error(),
        totals.max_density_error
    );
    assert!(totals.max_density_error <= eta, "{}", totals.max_density_error);
    assert_eq!(r.mass.0, r.mass.1, "no fluid lost");
    assert!(r.excluded.is_empty(), "{:?}", r.excluded);
    let front = sph_app::validate::martin_moyce(&r, 0.5);
    println!("front: {:.1}% {:?}", 100.0 * front.error, front.details);
    assert!(front.details.len() >= 3, "the front was sampled to T = 1.19: {:?}", front.details);
    assert!(front.error < 0.25, "front {:.1}% off: {:?}", 100.0 * front.error, front.details);
}

/// The measured feedback keeps the density measured at each step within the tolerance where
/// the solve's own prediction does not: the DFSPH scene at a coarse spacing (dx = 0.05 m)
/// to 0.3 s, at its CFL step, once with `measured_feedback: false` (the published stopping
/// rule: the measured maximum passes the tolerance) and once with it (the default: within
/// the tolerance, with more iterations a step or shorter steps).
#[test]
fn the_measured_feedback_keeps_the_measured_density_error_within_the_tolerance() {
    use sph_app::scene::PressureSolverSpec;
    let run = |feedback: bool| {
        let mut eta = 0.0;
        let (r, totals) = run_coarse_dfsph_scene(0.3, |scene| {
            let PressureSolverSpec::Dfsph { tolerances, .. } = &mut scene.pressure_solver else { panic!("DFSPH") };
            tolerances.measured_feedback = feedback;
            eta = tolerances.max_density_error;
        });
        println!(
            "feedback {feedback}: {} steps, {:.2} iterations/step, measured error mean {:.3e} max {:.3e}",
            r.steps,
            totals.mean_density_iterations(),
            totals.mean_density_error(),
            totals.max_density_error
        );
        (totals.max_density_error, eta)
    };
    let ((without, eta), (with, _)) = (run(false), run(true));
    assert!(without > eta, "without the feedback the measured maximum {without:.3e} passes {eta:.0e}");
    assert!(with <= eta, "with it {with:.3e} stays within {eta:.0e}");
}
