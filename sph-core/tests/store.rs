//! The particle store keeps every field in step through adds, removals and permutations,
//! allocates optional fields only on registration, and reports missing fields clearly.

use glam::DVec2;
use proptest::prelude::*;
use sph_core::{FieldError, ParticleInit, Particles, StoreError, is_boundary_id, morton_permutation};
use std::collections::BTreeMap;

/// What the store should hold for one id: (x, v, m, rho, temperature, normal, is_boundary).
type Model = BTreeMap<u64, (DVec2, DVec2, f64, f64, f64, DVec2, bool)>;

fn check(p: &Particles<DVec2>, model: &Model) {
    let t = p.scalar_handle("temperature").unwrap();
    let nrm = p.vector_handle("normal").unwrap();
    assert_eq!(p.len(), model.len());
    let n_fluid = model.values().filter(|e| !e.6).count();
    assert_eq!(p.n_fluid(), n_fluid);
    for i in 0..p.len() {
        let id = p.ids()[i];
        let e = model[&id];
        assert_eq!((p.x()[i], p.v()[i], p.m()[i], p.rho()[i]), (e.0, e.1, e.2, e.3), "id {id}");
        assert_eq!((p.scalar(t)[i], p.vector(nrm)[i]), (e.4, e.5), "id {id}");
        assert_eq!(is_boundary_id(id), e.6);
        assert_eq!(i >= p.n_fluid(), e.6, "fluid first, then boundary");
    }
}

#[derive(Clone, Debug)]
enum Op {
    AddFluid(f64),
    AddBoundary(f64),
    Remove(Vec<usize>),
    Shuffle(u64),
    Morton,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        (0.0f64..1.0).prop_map(Op::AddFluid),
        (0.0f64..1.0).prop_map(Op::AddBoundary),
        proptest::collection::vec(0usize..64, 0..4).prop_map(Op::Remove),
        any::<u64>().prop_map(Op::Shuffle),
        Just(Op::Morton),
    ]
}

proptest! {
    #[test]
    fn fields_stay_in_step(ops in proptest::collection::vec(op(), 1..80)) {
        let mut p = Particles::<DVec2>::new();
        let t = p.register_scalar("temperature", 7.0).unwrap();
        let nrm = p.register_vector("normal", DVec2::ZERO).unwrap();
        let mut model = Model::new();
        for (k, o) in ops.iter().enumerate() {
            match o {
                Op::AddFluid(s) | Op::AddBoundary(s) => {
                    let init = ParticleInit { x: DVec2::new(*s, k as f64), v: DVec2::splat(*s * 2.0), m: 1.0 + s, rho: 1000.0 + s };
                    let boundary = matches!(o, Op::AddBoundary(_));
                    let id = if boundary { p.add_boundary(init) } else { p.add_fluid(init) };
                    // give the new particle its own temperature and normal
                    let i = p.ids().iter().position(|&x| x == id).unwrap();
                    p.scalar_mut(t)[i] = k as f64;
                    p.vector_mut(nrm)[i] = DVec2::new(0.0, k as f64);
                    model.insert(id, (init.x, init.v, init.m, init.rho, k as f64, DVec2::new(0.0, k as f64), boundary));
                }
                Op::Remove(idx) => {
                    let idx: Vec<usize> = idx.iter().copied().filter(|&i| i < p.len()).collect();
                    for id in p.remove(&idx).unwrap() {
                        model.remove(&id);
                    }
                }
                Op::Shuffle(seed) => {
                    // a random permutation within each range
                    let mut perm: Vec<usize> = (0..p.len()).collect();
                    let mut s = *seed | 1;
                    let mut shuffle = |r: &mut [usize]| for i in (1..r.len()).rev() {
                        s ^= s << 13; s ^= s >> 7; s ^= s << 17;
                        r.swap(i, (s % (i as u64 + 1)) as usize);
                    };
                    let nf = p.n_fluid();
                    shuffle(&mut perm[..nf]);
                    shuffle(&mut perm[nf..]);
                    p.permute(&perm).unwrap();
                }
                Op::Morton => {
                    let mut perm = morton_permutation(p.x(), p.fluid(), 0.1);
                    let b = morton_permutation(p.x(), p.boundary(), 0.1);
                    perm[p.n_fluid()..].copy_from_slice(&b[p.n_fluid()..]);
                    p.permute(&perm).unwrap();
                }
            }
            check(&p, &model);
        }
    }
}

#[test]
fn optional_fields_cost_nothing_until_registered() {
    let mut p = Particles::<DVec2>::new();
    for i in 0..100 {
        p.add_fluid(ParticleInit { x: DVec2::splat(i as f64), v: DVec2::ZERO, m: 1.0, rho: 1.0 });
    }
    assert!(p.extra().is_empty());
    let core = p.memory_bytes();
    let t = p.register_scalar("temperature", 1.0).unwrap();
    assert_eq!(p.memory_bytes() - core, 100 * 8);
    // registering twice returns the same handle and allocates nothing more
    assert_eq!(p.register_scalar("temperature", 5.0).unwrap(), t);
    assert_eq!(p.memory_bytes() - core, 100 * 8);
    let e = p.scalar_handle("temprature").unwrap_err();
    assert_eq!(e.to_string(), "no scalar field named `temprature`; registered scalar fields: [temperature]");
    assert!(matches!(p.vector_handle("temperature"), Err(FieldError::WrongType { .. })));
    assert!(matches!(p.register_vector("temperature", DVec2::ZERO), Err(FieldError::WrongType { .. })));
}

#[test]
fn bad_permutations_and_indices_are_errors() {
    let mut p = Particles::<DVec2>::new();
    for i in 0..3 {
        p.add_fluid(ParticleInit { x: DVec2::splat(i as f64), v: DVec2::ZERO, m: 1.0, rho: 1.0 });
    }
    p.add_boundary(ParticleInit { x: DVec2::ZERO, v: DVec2::ZERO, m: 1.0, rho: 1.0 });
    assert!(matches!(p.permute(&[0, 1]), Err(StoreError::BadPermutation(_))));
    assert!(matches!(p.permute(&[0, 0, 1, 3]), Err(StoreError::BadPermutation(_))));
    assert!(matches!(p.permute(&[3, 1, 2, 0]), Err(StoreError::BadPermutation(_)))); // mixes kinds
    assert!(matches!(p.remove(&[9]), Err(StoreError::IndexOutOfRange { index: 9, len: 4 })));
    p.permute(&[2, 0, 1, 3]).unwrap();
    assert_eq!(p.ids(), &[2, 0, 1, sph_core::BOUNDARY_ID_BIT]);
}
