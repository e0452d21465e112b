//! A [`Sweep`] over the step's table of `m_b ∇W_ab` (`StepContext::pair_gradients`, lent by an
//! implicit solver) gives the accelerations of the sweep over the neighbour search: the same
//! pairs, the same terms, to rounding — with and without a periodic axis, for the artificial
//! and the laminar viscosity; and a term without a gradient form ignores the table.

use glam::DVec2;
use sph_core::{PairCache, ParticleInit, Particles, Sources};
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::{Domain, NeighborKind, NeighborSearch};
use sph_physics::plugins::{ArtificialViscosity, LaminarViscosity, PressureForce, ViscosityForm};
use sph_physics::solvers::{Dfsph, Iisph};
use sph_physics::{AccelerationTerm, Material, Pipeline, PressureSolver, SolverTolerances, Stage, StepContext, Sweep};
use sph_tests::{lattice_2d, tait_water, uniform};

const DX: f64 = 0.02;
const RHO0: f64 = 1000.0;

/// A jittered 24 × 24 block of fluid with random velocities and densities over two rows of
/// wall particles, moving too (so wall pairs approach and recede).
fn particles() -> Particles<DVec2> {
    let mut p = lattice_2d(24, 24, DX, RHO0, 0.2);
    for k in 0..48 {
        let x = DVec2::new((k % 24) as f64 + 0.5, -((k / 24) as f64) - 0.5) * DX;
        p.add_boundary(ParticleInit { x, v: DVec2::ZERO, m: RHO0 * DX * DX, rho: RHO0 });
    }
    let mut rnd = uniform(0x1234_5678_9abc_def1);
    let f = p.fields_mut();
    for (v, rho) in f.v.iter_mut().zip(f.rho.iter_mut()) {
        *v = DVec2::new(rnd(), rnd());
        *rho = RHO0 * (1.0 + 0.01 * rnd());
    }
    p
}

/// The context of one evaluation at rest time 0 (`Δt = 0`: an implicit solver's `prepare`
/// stops after its tables), lending `table` (or none).
fn context<'a>(
    search: &'a dyn NeighborSearch<DVec2>,
    kernel: SmoothingKernel<DVec2, WendlandC2>,
    material: &'a Material,
    table: Option<&'a PairCache<DVec2>>,
) -> StepContext<'a, DVec2, WendlandC2> {
    StepContext {
        search,
        kernel,
        material,
        gravity: DVec2::new(0.0, -9.81),
        time: 0.0,
        dt: 0.0,
        step: 0,
        owned: None,
        halo: None,
        pair_gradients: table,
    }
}

/// The accelerations of `term`'s sweep, with the table `table` lent (or none).
fn sweep<T: AccelerationTerm<DVec2, WendlandC2> + 'static>(
    p: &mut Particles<DVec2>,
    search: &dyn NeighborSearch<DVec2>,
    kernel: SmoothingKernel<DVec2, WendlandC2>,
    material: &Material,
    term: T,
    table: Option<&PairCache<DVec2>>,
) -> Vec<DVec2> {
    let mut pipe: Pipeline<DVec2, WendlandC2> = Pipeline::new();
    pipe.push(Box::new(Sweep::new(term, "term")));
    pipe.init(p).unwrap();
    p.fields_mut().a.iter_mut().for_each(|a| *a = DVec2::ZERO);
    pipe.run_stage(Stage::Forces, &context(search, kernel, material, table), p);
    p.a()[..p.n_fluid()].to_vec()
}

/// The table an implicit solver builds, `m_b ∇W_ab` of every fluid target with all sources,
/// times `scale` (0: a table of zeros, the same pairs).
fn table(
    p: &Particles<DVec2>,
    search: &dyn NeighborSearch<DVec2>,
    kernel: SmoothingKernel<DVec2, WendlandC2>,
    scale: f64,
) -> PairCache<DVec2> {
    let nh = sph_core::Neighborhood::new(search, p.x(), kernel, p.n_fluid());
    let m = p.m();
    let mut cache = PairCache::new();
    let mut out = vec![(); p.n_fluid()];
    cache.build(
        &nh,
        p.n_fluid(),
        |a| a,
        Sources::All,
        &mut out,
        |_| (),
        |_, pair| pair.grad_w() * (m[pair.b] * scale),
        |_| (),
    );
    cache
}

/// `term` from the table matches it from the search to 1e-12 of the largest acceleration, on
/// a closed set and with a periodic x axis (the table's `r_ab` rebuilt with the minimum
/// image); a fused pair `(term, term)` streams the table as one (twice the term); a table of
/// zeros gives zero for both, so the table is what the sweep read. `label` names the case.
fn assert_streams_the_table_as_the_search<T>(term: T, material: &Material, label: &str)
where
    T: AccelerationTerm<DVec2, WendlandC2> + Copy + 'static,
{
    let kernel = SmoothingKernel::new(WendlandC2, 1.3 * DX);
    let periodic = Domain::new(DVec2::new(0.0, -1.0), DVec2::new(24.0 * DX, 1.0), [true, false, false]).unwrap();
    for domain in [None, Some(periodic)] {
        let mut p = particles();
        let mut search = NeighborKind::Grid.build::<DVec2>(kernel.support_radius(), domain).unwrap();
        search.update(p.x(), p.ids()).unwrap();
        let queried = sweep(&mut p, search.as_ref(), kernel, material, term, None);
        let t = table(&p, search.as_ref(), kernel, 1.0);
        let streamed = sweep(&mut p, search.as_ref(), kernel, material, term, Some(&t));
        let scale = queried.iter().map(|a| a.length()).fold(0.0, f64::max);
        assert!(scale > 1.0, "{label}, {domain:?}: a random flow has viscous accelerations ({scale})");
        for (k, (q, s)) in queried.iter().zip(&streamed).enumerate() {
            assert!(
                (*q - *s).length() <= 1e-12 * scale,
                "{label}, {domain:?}, particle {k}: {q} from the search, {s} from the table"
            );
        }
        // a fused pair of terms streams the table as one
        let both = sweep(&mut p, search.as_ref(), kernel, material, (term, term), Some(&t));
        for (q, b) in queried.iter().zip(&both) {
            assert!((*q * 2.0 - *b).length() <= 1e-12 * scale, "{label}: the fused pair");
        }
        let zeros = table(&p, search.as_ref(), kernel, 0.0);
        for from_zeros in [
            sweep(&mut p, search.as_ref(), kernel, material, term, Some(&zeros)),
            sweep(&mut p, search.as_ref(), kernel, material, (term, term), Some(&zeros)),
        ] {
            assert!(from_zeros.iter().all(|a| *a == DVec2::ZERO), "{label}: the sweep read the table");
        }
    }
}

/// The artificial viscosity from the table matches it from the search
/// ([`assert_streams_the_table_as_the_search`]; rounding: `m_b ∇W_ab` multiplied in another
/// order, `|r_ab|²` taken without the square root).
#[test]
fn the_artificial_viscosity_from_the_solvers_table_matches_the_search() {
    let av = ArtificialViscosity::new(0.1, 0.0);
    assert_streams_the_table_as_the_search(av, &tait_water(RHO0, 20.0), "artificial viscosity");
}

/// Laminar viscosity, in both forms, from the table matches it from the search
/// ([`assert_streams_the_table_as_the_search`]; rounding: `m_b` multiplied in another order,
/// `|r_ab|²` without the square root).
#[test]
fn laminar_viscosity_from_the_solvers_table_matches_the_search() {
    let material = Material { nu: 0.01, ..tait_water(RHO0, 20.0) };
    for form in [ViscosityForm::Morris, ViscosityForm::Monaghan] {
        assert_streams_the_table_as_the_search(LaminarViscosity::new(form), &material, &format!("{form:?}"));
    }
}

/// A term without a gradient form (the pressure force) is evaluated from the search even
/// with a table lent: the same bits as without one, whatever the table holds.
#[test]
fn a_term_without_a_gradient_form_ignores_the_table() {
    let kernel = SmoothingKernel::new(WendlandC2, 1.3 * DX);
    let material = tait_water(RHO0, 20.0);
    let mut p = particles();
    p.fields_mut().p.iter_mut().enumerate().for_each(|(k, p)| *p = 100.0 + k as f64);
    let mut search = NeighborKind::Grid.build::<DVec2>(kernel.support_radius(), None).unwrap();
    search.update(p.x(), p.ids()).unwrap();
    let queried = sweep(&mut p, search.as_ref(), kernel, &material, PressureForce, None);
    let zeros = table(&p, search.as_ref(), kernel, 0.0);
    let with_table = sweep(&mut p, search.as_ref(), kernel, &material, PressureForce, Some(&zeros));
    assert!(queried.iter().any(|a| *a != DVec2::ZERO));
    assert_eq!(queried, with_table);
}

/// What DFSPH and IISPH lend is `m_b ∇W_ab` itself (the form `gradient_term` takes), for the
/// fluid targets and all their neighbours in id order: each table's `Σ_b (b + 1) g_ab`
/// (weighted, so that a missing, extra or reordered pair shows) matches the same sum of
/// `m_b ∇W_ab` from the search to 1e-12, and not that of `V_b ∇W_ab = m_b ∇W_ab / ρ0`.
#[test]
fn the_implicit_solvers_lend_their_table_of_m_b_grad_w() {
    let kernel = SmoothingKernel::new(WendlandC2, 1.3 * DX);
    let material = tait_water(RHO0, 20.0);
    let solvers: [Box<dyn PressureSolver<DVec2, WendlandC2>>; 2] =
        [Box::new(Dfsph::new(SolverTolerances::default(), 2)), Box::new(Iisph::new(SolverTolerances::default()))];
    for mut solver in solvers {
        let mut p = particles();
        for field in solver.fields() {
            if field.scalar {
                p.register_scalar(field.name, 0.0).unwrap();
            } else {
                p.register_vector(field.name, DVec2::ZERO).unwrap();
            }
        }
        solver.init(&mut p).unwrap();
        let mut search = NeighborKind::Grid.build::<DVec2>(kernel.support_radius(), None).unwrap();
        search.update(p.x(), p.ids()).unwrap();
        solver.prepare(&context(search.as_ref(), kernel, &material, None), &mut p);
        let n = p.n_fluid();
        let lent = solver.pair_gradients().expect("an implicit solver lends its table");
        assert_eq!(lent.targets(), n);
        let mut from_table = vec![DVec2::ZERO; n];
        lent.sweep(&mut from_table, |_, _| DVec2::ZERO, |acc, b, g| *acc += *g * (b + 1) as f64, |acc| acc);
        let nh = sph_core::Neighborhood::new(search.as_ref(), p.x(), kernel, n);
        let m = p.m();
        let mut from_search = vec![DVec2::ZERO; n];
        nh.accumulate_pairs(0..n, Sources::All, &mut from_search, |acc, pair| {
            *acc += pair.grad_w() * m[pair.b] * (pair.b + 1) as f64
        });
        let scale = from_search.iter().map(|g| g.length()).fold(0.0, f64::max);
        assert!(scale > 0.0);
        for (k, (t, q)) in from_table.iter().zip(&from_search).enumerate() {
            assert!(
                (*t - *q).length() <= 1e-12 * scale,
                "{}: target {k}: {t} from the table, {q} from the search",
                solver.name()
            );
        }
    }
}
