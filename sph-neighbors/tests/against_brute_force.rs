//! Every strategy returns exactly the brute-force neighbour lists (same particles, same order,
//! same displacements), in 2D and 3D, periodic and not, on hostile point sets.

use glam::{DVec2, DVec3};
use proptest::prelude::*;
use sph_kernels::prelude::*;
use sph_neighbors::{
    BruteForce, CellGrid, Domain, Neighbor, NeighborError, NeighborKind, NeighborSearch, QueryCache, StoredList,
};

const KINDS: [NeighborKind; 4] = [
    NeighborKind::Grid,
    NeighborKind::KdTree,
    NeighborKind::StoredList { skin: 0.0, rebuild_every: 1 },
    NeighborKind::StoredList { skin: 0.3, rebuild_every: 1 },
];

/// Compares every strategy's list of every particle, and of a few arbitrary points, with the
/// brute-force oracle.
fn check_all<V: SphVector<Real = f64>>(x: &[V], ids: &[u64], radius: f64, domain: Option<Domain<V>>, probes: &[V]) {
    let mut brute = BruteForce::new(radius, domain).unwrap();
    brute.update(x, ids).unwrap();
    let (mut want, mut got): (Vec<Neighbor<V>>, Vec<Neighbor<V>>) = (Vec::new(), Vec::new());
    // one cache through all strategies and particles: a query in another cell or another
    // search's must refill it
    let mut cache = QueryCache::new();
    for kind in KINDS {
        let mut s = kind.build::<V>(radius, domain).unwrap();
        s.update(x, ids).unwrap();
        for a in (0..x.len()).chain((0..x.len()).rev()) {
            brute.neighbors(a, x, &mut want);
            s.neighbors_cached(a, x, &mut got, &mut cache);
            assert_eq!(got, want, "{} particle {a} of {}, cached", s.name(), x.len());
        }
        for a in 0..x.len() {
            brute.neighbors(a, x, &mut want);
            s.neighbors(a, x, &mut got);
            assert_eq!(got, want, "{} particle {a} of {}", s.name(), x.len());
            assert!(want.iter().any(|n| n.j as usize == a), "a particle is its own neighbour");
            // a subset query is the full list's entries with their index in the subset
            let n = x.len();
            for subset in [0..n / 3, n / 3..n, n / 4..(3 * n / 4).max(n / 4)] {
                s.neighbors_in(a, x, subset.clone(), &mut got);
                let expected: Vec<_> = want.iter().filter(|nb| subset.contains(&(nb.j as usize))).copied().collect();
                assert_eq!(got, expected, "{} particle {a}, subset {subset:?}", s.name());
                // the cache alternates between the subsets: each must refill it
                s.neighbors_in_cached(a, x, subset.clone(), &mut got, &mut cache);
                assert_eq!(got, expected, "{} particle {a}, subset {subset:?}, cached", s.name());
            }
        }
        for &p in probes {
            brute.neighbors_of_point(p, x, &mut want);
            s.neighbors_of_point(p, x, &mut got);
            assert_eq!(got, want, "{} probe {p:?}", s.name());
        }
    }
}

fn points<V: SphVector<Real = f64>>(n: std::ops::Range<usize>, extent: f64) -> impl Strategy<Value = Vec<V>> {
    proptest::collection::vec(proptest::collection::vec(0.0..extent, V::DIM), n)
        .prop_map(|v| v.into_iter().map(|c| V::from_fn(|i| c[i])).collect())
}

/// Points clustered around up to 4 centres (a dense core, far outliers).
fn clustered<V: SphVector<Real = f64>>() -> impl Strategy<Value = Vec<V>> {
    (
        points::<V>(1..5, 10.0),
        proptest::collection::vec((0usize..4, proptest::collection::vec(-0.05f64..0.05, 3)), 0..200),
    )
        .prop_map(|(centres, offs)| {
            offs.into_iter().map(|(c, o)| centres[c % centres.len()] + V::from_fn(|i| o[i])).collect()
        })
}

/// Points on the multiples of the radius (exactly on cell faces), with duplicates.
fn on_faces() -> impl Strategy<Value = Vec<[i32; 3]>> {
    proptest::collection::vec(proptest::array::uniform3(0i32..6), 0..150)
}

fn shuffled_ids(n: usize) -> impl Strategy<Value = Vec<u64>> {
    Just((0..n as u64).map(|i| i * 7 + 3).collect::<Vec<_>>()).prop_shuffle()
}

fn with_ids<V: SphVector<Real = f64>>(s: impl Strategy<Value = Vec<V>>) -> impl Strategy<Value = (Vec<V>, Vec<u64>)> {
    s.prop_flat_map(|x| {
        let n = x.len();
        (Just(x), shuffled_ids(n))
    })
}

macro_rules! brute_force_props {
    ($m:ident, $v:ty) => {
        mod $m {
            use super::*;
            type V = $v;

            proptest! {
                #![proptest_config(ProptestConfig::with_cases(48))]

                #[test]
                fn uniform((x, ids) in with_ids(points::<V>(0..300, 1.0)), radius in 0.02f64..0.4, p in points::<V>(3..4, 1.2)) {
                    check_all(&x, &ids, radius, None, &p);
                }

                #[test]
                fn clustered_and_duplicated((x, ids) in with_ids(clustered::<V>()), radius in 0.01f64..1.0, p in points::<V>(3..4, 10.0)) {
                    let mut x = x;
                    let n = x.len();
                    x.extend_from_within(..n / 3); // exact duplicates
                    let ids: Vec<u64> = ids.iter().copied().chain((0..(n / 3) as u64).map(|i| 1_000_000 + i)).collect();
                    check_all(&x, &ids, radius, None, &p);
                }

                #[test]
                fn points_on_cell_faces(radius in 0.05f64..1.0, cells in on_faces()) {
                    let x: Vec<V> = cells.iter().map(|c| V::from_fn(|i| c[i] as f64 * radius)).collect();
                    let ids: Vec<u64> = (0..x.len() as u64).rev().collect();
                    let probes: Vec<V> = x.iter().take(3).copied().collect();
                    check_all(&x, &ids, radius, None, &probes);
                }

                #[test]
                fn radius_larger_than_the_domain((x, ids) in with_ids(points::<V>(0..60, 1.0)), radius in 1.5f64..5.0) {
                    check_all(&x, &ids, radius, None, &[V::splat(0.5), V::splat(-3.0)]);
                }

                #[test]
                // radius · (1 + skin 0.3) must stay below half the period for the stored list
                fn periodic((x, ids) in with_ids(points::<V>(0..250, 1.0)), radius in 0.02f64..0.38,
                            flags in proptest::array::uniform3(any::<bool>()), p in points::<V>(3..4, 1.0)) {
                    let domain = Domain::new(V::ZERO, V::splat(1.0), flags).unwrap();
                    check_all(&x, &ids, radius, Some(domain), &p);
                }

                #[test]
                fn periodic_long_box((x, ids) in with_ids(points::<V>(0..200, 1.0)), radius in 0.02f64..0.45) {
                    // a box 3 long in x, periodic in x only; radius up to 0.45 leaves few cells
                    let stretch = V::from_fn(|i| if i == 0 { 3.0 } else { 1.0 });
                    let x: Vec<V> = x.into_iter().map(|p| p.mul_elementwise(stretch)).collect();
                    let domain = Domain::new(V::ZERO, stretch, [true, false, false]).unwrap();
                    check_all(&x, &ids, radius, Some(domain), &[]);
                }

                /// The stored list with a skin and k > 1 never misses a neighbour: particles move
                /// randomly (sometimes beyond skin/2, which forces an early rebuild) and after every
                /// update the lists equal the brute-force lists at the current positions.
                #[test]
                fn stored_list_never_misses_under_motion(
                    (x0, ids) in with_ids(points::<V>(1..150, 1.0)),
                    radius in 0.05f64..0.3,
                    skin in 0.0f64..0.5,
                    k in 2usize..12,
                    periodic in any::<bool>(),
                    moves in proptest::collection::vec((proptest::array::uniform3(-1.0f64..1.0), 0.0f64..0.08), 12),
                ) {
                    let domain = periodic.then(|| Domain::new(V::ZERO, V::splat(1.0), [true; 3]).unwrap());
                    let mut list = StoredList::new(radius, skin, k, domain).unwrap();
                    let mut brute = BruteForce::new(radius, domain).unwrap();
                    let mut x = x0;
                    let (mut want, mut got) = (Vec::new(), Vec::new());
                    for (step, (dir, amp)) in moves.iter().enumerate() {
                        for (a, p) in x.iter_mut().enumerate() {
                            let phase = (a as f64 + 1.0) * 0.618;
                            let d = V::from_fn(|i| (dir[i] + phase).sin() * amp * radius);
                            *p = match &domain { Some(dom) => dom.wrap(*p + d), None => *p + d };
                        }
                        list.update(&x, &ids).unwrap();
                        brute.update(&x, &ids).unwrap();
                        for a in 0..x.len() {
                            brute.neighbors(a, &x, &mut want);
                            list.neighbors(a, &x, &mut got);
                            prop_assert_eq!(&got, &want, "step {} particle {}", step, a);
                        }
                        let probe = x[step % x.len()] + V::splat(0.01);
                        brute.neighbors_of_point(probe, &x, &mut want);
                        list.neighbors_of_point(probe, &x, &mut got);
                        prop_assert_eq!(&got, &want);
                    }
                }
            }
        }
    };
}

brute_force_props!(d2, DVec2);
brute_force_props!(d3, DVec3);

#[test]
fn stored_list_reuses_when_nothing_moves_and_rebuilds_every_k() {
    let x: Vec<DVec3> =
        (0..64).map(|i| DVec3::new((i % 4) as f64, ((i / 4) % 4) as f64, (i / 16) as f64) * 0.1).collect();
    let ids: Vec<u64> = (0..64).collect();
    let mut list = StoredList::new(0.15, 0.2, 4, None).unwrap();
    let rebuilt: Vec<bool> = (0..9).map(|_| list.update(&x, &ids).unwrap().rebuilt).collect();
    assert_eq!(rebuilt, [true, false, false, false, true, false, false, false, true]);
    // a reorder (new id order) forces a rebuild
    let ids2: Vec<u64> = (0..64).rev().collect();
    assert!(list.update(&x, &ids2).unwrap().rebuilt);
    // a move beyond skin·r/2 = 0.015 forces one too
    let mut x2 = x.clone();
    x2[5].x += 0.016;
    assert!(!list.update(&x, &ids2).unwrap().rebuilt);
    assert!(list.update(&x2, &ids2).unwrap().rebuilt);
}

/// 2000 points of a 16 × 16 lattice of spacing 0.1 (4 blocks of the stored list: 3 of 512
/// and one of 464), with ids not in index order.
fn block_lattice() -> (Vec<DVec3>, Vec<u64>) {
    let n = 2000;
    let x0 = (0..n).map(|i| DVec3::new((i % 16) as f64, ((i / 16) % 16) as f64, (i / 256) as f64) * 0.1).collect();
    let ids = (0..n as u64).map(|i| i * 7 % n as u64).collect();
    (x0, ids)
}

/// `x0` moved by up to 0.012 along the diagonal, differently for each point and `step`.
fn jiggled(x0: &[DVec3], step: usize) -> Vec<DVec3> {
    x0.iter().enumerate().map(|(a, p)| *p + DVec3::splat(((a * 31 + step * 17) % 13) as f64 * 1e-3)).collect()
}

/// Lists are rebuilt only for the blocks (512 particles) queried since the last build; the
/// others are answered from the cell grid, and every answer equals the brute-force list at
/// the current positions, listed or not, while the particles move.
#[test]
fn stored_list_keeps_lists_only_where_queried_and_answers_the_rest_alike() {
    let (x0, ids) = block_lattice();
    let n = x0.len();
    let mut list = StoredList::new(0.25, 0.3, 3, None).unwrap();
    let mut brute = BruteForce::new(0.25, None).unwrap();
    let (mut want, mut got) = (Vec::new(), Vec::new());
    let mut x = x0.clone();
    let moved = |x: &mut Vec<DVec3>, step: usize| *x = jiggled(&x0, step);
    // the first build lists every block
    assert!(list.update(&x, &ids).unwrap().rebuilt);
    assert_eq!(list.listed_particles(), n);
    let all_pairs = list.stored_pairs();
    // only the first block is queried until the next rebuild (every 3 updates)
    for step in 1..3 {
        moved(&mut x, step);
        assert!(!list.update(&x, &ids).unwrap().rebuilt);
        brute.update(&x, &ids).unwrap();
        for a in 0..512 {
            list.neighbors(a, &x, &mut got);
            brute.neighbors(a, &x, &mut want);
            assert_eq!(got, want, "step {step} particle {a}");
        }
    }
    moved(&mut x, 3);
    assert!(list.update(&x, &ids).unwrap().rebuilt);
    assert_eq!(list.listed_particles(), 512);
    assert!(list.stored_pairs() < all_pairs / 3, "{} of {all_pairs}", list.stored_pairs());
    // the unlisted blocks answer from the grid, subsets included
    brute.update(&x, &ids).unwrap();
    for a in 0..n {
        list.neighbors(a, &x, &mut got);
        brute.neighbors(a, &x, &mut want);
        assert_eq!(got, want, "particle {a}");
        list.neighbors_in(a, &x, 1000..n, &mut got);
        want.retain(|nb| nb.j >= 1000);
        assert_eq!(got, want, "particle {a}, subset");
    }
    // and, queried now, all have lists again after the next rebuild
    for step in 4..7 {
        moved(&mut x, step);
        list.update(&x, &ids).unwrap();
    }
    assert_eq!(list.rebuilds(), 3);
    assert_eq!(list.listed_particles(), n);
    let mut fresh = StoredList::new(0.25, 0.3, 3, None).unwrap();
    fresh.update(&x, &ids).unwrap();
    assert_eq!(list.stored_pairs(), fresh.stored_pairs());
}

/// A block queried only for a subset of the indices (walls asking for their fluid
/// neighbours) keeps lists of that subset's candidates alone after the next rebuild; every
/// answer still equals the brute-force list, a full query of such a block included (answered
/// from the grid), and once it is queried in full its lists are whole again.
#[test]
fn stored_list_keeps_only_the_queried_subset_of_a_block() {
    let (x0, ids) = block_lattice();
    let (n, fluid) = (x0.len(), 0..1024); // "fluid" 0..1024, "walls" the rest
    let mut list = StoredList::new(0.25, 0.3, 2, None).unwrap();
    let mut brute = BruteForce::new(0.25, None).unwrap();
    let (mut want, mut got) = (Vec::new(), Vec::new());
    let moved = |step: usize| jiggled(&x0, step);
    let mut x = x0.clone();
    assert!(list.update(&x, &ids).unwrap().rebuilt);
    let whole = list.stored_pairs();
    let query = |list: &StoredList<DVec3>, x: &[DVec3], a: usize, got: &mut Vec<Neighbor<DVec3>>| {
        if fluid.contains(&a) { list.neighbors(a, x, got) } else { list.neighbors_in(a, x, fluid.clone(), got) }
    };
    for a in 0..n {
        query(&list, &x, a, &mut got);
    }
    x = moved(1);
    assert!(!list.update(&x, &ids).unwrap().rebuilt);
    x = moved(2);
    assert!(list.update(&x, &ids).unwrap().rebuilt);
    assert_eq!((list.listed_particles(), list.fully_listed_particles()), (n, 1024));
    assert!(list.stored_pairs() < whole, "{} of {whole}", list.stored_pairs());
    brute.update(&x, &ids).unwrap();
    for a in 0..n {
        brute.neighbors(a, &x, &mut want);
        list.neighbors(a, &x, &mut got);
        assert_eq!(got, want, "particle {a}, full");
        for subset in [fluid.clone(), 100..600, 1500..n] {
            list.neighbors_in(a, &x, subset.clone(), &mut got);
            let mut want = want.clone();
            want.retain(|nb| subset.contains(&(nb.j as usize)));
            assert_eq!(got, want, "particle {a}, subset {subset:?}");
        }
        list.neighbors_in(a, &x, 0..0, &mut got);
        assert!(got.is_empty());
    }
    // queried in full above, every block has whole lists after the next rebuild
    x = moved(3);
    assert!(!list.update(&x, &ids).unwrap().rebuilt);
    x = moved(4);
    assert!(list.update(&x, &ids).unwrap().rebuilt);
    assert_eq!(list.fully_listed_particles(), n);
    let mut fresh = StoredList::new(0.25, 0.3, 2, None).unwrap();
    fresh.update(&x, &ids).unwrap();
    assert_eq!(list.stored_pairs(), fresh.stored_pairs());
}

/// `may_have_neighbors_in` says `false` only for runs of targets none of which has a
/// neighbour in the subset (checked against brute force while the particles move), says it
/// for the walls far from the "fluid" once their lists were narrowed to it, and counts as a
/// query: walls asked only through it keep fluid lists at the next rebuild, so the answer
/// stays `false` rather than "not listed".
#[test]
fn stored_list_knows_runs_without_neighbours_in_a_subset() {
    let (x0, ids) = block_lattice();
    let (n, fluid) = (x0.len(), 0..1024); // planes z ≤ 0.3; the walls' top plane, 1792.., is 0.4 above
    let mut list = StoredList::new(0.25, 0.3, 2, None).unwrap();
    let mut brute = BruteForce::new(0.25, None).unwrap();
    let mut want = Vec::new();
    let mut x = x0.clone();
    let runs = |lo: usize, hi: usize| (lo..hi).step_by(64).map(move |a| a..(a + 64).min(hi));
    for step in 0..6 {
        list.update(&x, &ids).unwrap();
        brute.update(&x, &ids).unwrap();
        let mut skipped = 0;
        for run in runs(0, n).chain(runs(1000, 1100)).chain([1800..1801, 5..5]) {
            if !list.may_have_neighbors_in(run.clone(), fluid.clone()) {
                skipped += 1;
                for a in run {
                    brute.neighbors(a, &x, &mut want);
                    assert!(want.iter().all(|nb| !fluid.contains(&(nb.j as usize))), "step {step}, particle {a}");
                }
            }
        }
        for a in fluid.clone() {
            let mut got = Vec::new();
            list.neighbors(a, &x, &mut got);
        }
        // the first build lists every block whole, and knows the far walls at once; the
        // later ones narrowed to the fluid (asked for by `may_have_neighbors_in` alone) too
        assert!(skipped >= 3, "step {step}: {skipped} runs skipped");
        assert!(!list.may_have_neighbors_in(1792..n, fluid.clone()), "step {step}");
        assert!(list.may_have_neighbors_in(0..64, fluid.clone()), "step {step}");
        assert!(!list.may_have_neighbors_in(0..64, 0..0), "an empty subset has no neighbours");
        x = jiggled(&x0, step + 1);
    }
    assert!(list.rebuilds() >= 3);
    assert_eq!(list.fully_listed_particles(), 1024, "the walls' lists hold the fluid only");
}

/// The stored list's candidates filtered by distance, `(x_a − x_b)·(x_a − x_b) < r²`, are
/// the brute-force list (same particles, order and displacements) while the particles move
/// between rebuilds; a block listed only for a subset offers none (the caller queries
/// instead), nor do the grid and a periodic stored list.
#[test]
fn stored_candidates_filtered_by_distance_are_the_neighbours() {
    let (x0, ids) = block_lattice();
    let (n, fluid) = (x0.len(), 0..1024);
    let radius = 0.25;
    let mut list = StoredList::new(radius, 0.3, 4, None).unwrap();
    let mut brute = BruteForce::new(radius, None).unwrap();
    let mut want = Vec::new();
    let filtered = |x: &[DVec3], a: usize, ids: &[u32]| -> Vec<Neighbor<DVec3>> {
        let kept = ids.iter().map(|&j| (j, x[a] - x[j as usize])).filter(|(_, d)| d.length_squared() < radius * radius);
        kept.map(|(j, d)| Neighbor { j, r_ab: d, r: d.length_squared().sqrt() }).collect()
    };
    let mut offered = 0;
    for step in 0..8 {
        let x = jiggled(&x0, step);
        list.update(&x, &ids).unwrap();
        brute.update(&x, &ids).unwrap();
        for a in 0..n {
            // the walls ask for their fluid neighbours only, so after the first rebuild their
            // blocks hold fluid candidates alone and offer no candidates
            if !fluid.contains(&a) {
                let mut got = Vec::new();
                list.neighbors_in(a, &x, fluid.clone(), &mut got);
                continue;
            }
            let ids = list.candidates(a).expect("a fluid block is listed whole");
            brute.neighbors(a, &x, &mut want);
            assert_eq!(filtered(&x, a, ids), want, "step {step} particle {a}");
            offered += 1;
        }
    }
    assert_eq!(offered, 8 * 1024);
    assert_eq!(list.rebuilds(), 2);
    assert!((1024..n).all(|a| list.candidates(a).is_none()), "a block listed for the fluid alone offers none");
    let mut grid = CellGrid::new(radius, None).unwrap();
    grid.update(&x0, &ids).unwrap();
    assert!(grid.candidates(0).is_none());
    let domain = Domain::new(DVec3::splat(-0.05), DVec3::splat(1.55), [true, false, false]).unwrap();
    let mut periodic = StoredList::new(radius, 0.3, 4, Some(domain)).unwrap();
    periodic.update(&x0, &ids).unwrap();
    assert!(periodic.candidates(0).is_none(), "no minimum image in the candidates");
}

#[test]
fn bad_positions_give_clear_errors() {
    for kind in KINDS.into_iter().chain([NeighborKind::BruteForce]) {
        let mut s = kind.build::<DVec2>(0.1, None).unwrap();
        let x = vec![DVec2::ZERO, DVec2::new(f64::NAN, 0.0)];
        let e = s.update(&x, &[0, 1]).unwrap_err();
        assert!(matches!(e, NeighborError::NonFinitePosition { index: 1, .. }), "{e}");
        assert!(e.to_string().contains("particle 1"));
        let e = s.update(&x[..1], &[0, 1]).unwrap_err();
        assert!(matches!(e, NeighborError::IdsLength { .. }));

        let dom = Domain::new(DVec2::ZERO, DVec2::ONE, [false; 3]).unwrap();
        let mut s = kind.build::<DVec2>(0.1, Some(dom)).unwrap();
        let e = s.update(&[DVec2::new(0.5, 1.5)], &[0]).unwrap_err();
        assert!(matches!(e, NeighborError::OutsideDomain { index: 0, .. }), "{e}");
        // the empty set is fine
        s.update(&[], &[]).unwrap();
        let mut out = vec![];
        s.neighbors_of_point(DVec2::splat(0.5), &[], &mut out);
        assert!(out.is_empty());
    }
    let dom = Domain::new(DVec2::ZERO, DVec2::ONE, [true, false, false]).unwrap();
    assert!(matches!(
        NeighborKind::Grid.build::<DVec2>(0.6, Some(dom)),
        Err(NeighborError::PeriodTooShort { axis: 0, .. })
    ));
    assert!(matches!(NeighborKind::Grid.build::<DVec2>(f64::NAN, None), Err(NeighborError::BadRadius { .. })));
    assert!(Domain::new(DVec2::ONE, DVec2::ZERO, [false; 3]).is_err());
    assert!(NeighborKind::StoredList { skin: -1.0, rebuild_every: 1 }.build::<DVec2>(0.1, None).is_err());
    assert!(NeighborKind::StoredList { skin: 0.1, rebuild_every: 0 }.build::<DVec2>(0.1, None).is_err());
}

/// The stored list tests positions, keys and displacements in one pass on the steps between
/// builds (`flagged`): a bad position found there is named as at a build, a reorder or a move
/// past half the skin rebuilds, and a small move does not.
#[test]
fn stored_list_checks_every_update_between_builds() {
    let dom = Domain::new(DVec2::ZERO, DVec2::ONE, [false; 3]).unwrap();
    let (radius, skin) = (0.1, 0.2); // rebuild past skin·r/2 = 0.01
    let mut s = StoredList::<DVec2>::new(radius, skin, 100, Some(dom)).unwrap();
    let x0: Vec<DVec2> = (0..50).map(|i| DVec2::new(0.01 + 0.019 * i as f64, 0.5)).collect();
    let ids: Vec<u64> = (0..50).collect();
    assert!(s.update(&x0, &ids).unwrap().rebuilt);
    let mut x = x0.clone();
    x[7].x += 0.009;
    assert!(!s.update(&x, &ids).unwrap().rebuilt, "a move within half the skin keeps the lists");
    let mut bad = x.clone();
    bad[13].y = f64::NAN;
    let e = s.update(&bad, &ids).unwrap_err();
    assert!(matches!(e, NeighborError::NonFinitePosition { index: 13, .. }), "{e}");
    bad[13] = DVec2::new(0.5, 1.5);
    let e = s.update(&bad, &ids).unwrap_err();
    assert!(matches!(e, NeighborError::OutsideDomain { index: 13, .. }), "{e}");
    let e = s.update(&x, &ids[..49]).unwrap_err();
    assert!(matches!(e, NeighborError::IdsLength { .. }), "{e}");
    assert_eq!(s.rebuilds(), 1, "no failed update rebuilt");
    let mut swapped = ids.clone();
    swapped.swap(3, 4);
    assert!(s.update(&x, &swapped).unwrap().rebuilt, "new keys rebuild");
    x[20].x += 0.011;
    assert!(s.update(&x, &swapped).unwrap().rebuilt, "a move past half the skin rebuilds");
    assert!(!s.update(&x, &swapped).unwrap().rebuilt);
    assert_eq!(s.rebuilds(), 3);
}

#[test]
fn single_particle_and_f32() {
    use glam::Vec3;
    for kind in KINDS {
        let mut s = kind.build::<Vec3>(0.5, None).unwrap();
        s.update(&[Vec3::ONE], &[42]).unwrap();
        let mut out = vec![];
        s.neighbors(0, &[Vec3::ONE], &mut out);
        assert_eq!(out, vec![Neighbor { j: 0, r_ab: Vec3::ZERO, r: 0.0 }]);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    /// In f32 the strategies agree with the f32 brute force too (the cell margin covers f32
    /// rounding in the distance test), periodic or not, including points on cell faces.
    #[test]
    fn f32_strategies_agree(c in proptest::collection::vec(proptest::array::uniform3(0u32..1000), 0..300),
                            radius in 0.02f32..0.3, periodic in any::<bool>(), lattice in any::<bool>()) {
        use glam::Vec3;
        let x: Vec<Vec3> = c.iter().map(|c| {
            let v = Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) * 1e-3;
            if lattice { (v * 10.0).floor() * radius * 0.5 } else { v }
        }).filter(|p| p.max_element() < 1.0).collect();
        let ids: Vec<u64> = (0..x.len() as u64).map(|i| (i * 2654435761) % 1_000_003).collect();
        let domain = periodic.then(|| Domain::new(Vec3::ZERO, Vec3::ONE, [true; 3]).unwrap());
        let mut brute = BruteForce::new(radius, domain).unwrap();
        brute.update(&x, &ids).unwrap();
        let (mut want, mut got) = (Vec::new(), Vec::new());
        let mut cache = QueryCache::new();
        for kind in KINDS {
            let mut s = kind.build::<Vec3>(radius as f64, domain).unwrap();
            s.update(&x, &ids).unwrap();
            for a in 0..x.len() {
                brute.neighbors(a, &x, &mut want);
                s.neighbors(a, &x, &mut got);
                prop_assert_eq!(&got, &want, "{} particle {}", s.name(), a);
                s.neighbors_cached(a, &x, &mut got, &mut cache);
                prop_assert_eq!(&got, &want, "{} particle {}, cached", s.name(), a);
            }
        }
    }
}

/// A [`QueryCache`] filled before an update is not reused after it, though the query after
/// the update is in the same cell as the one before: the points move a little, and the
/// grid's cached lists must follow them.
#[test]
fn query_cache_is_refilled_after_an_update() {
    let lattice: Vec<DVec3> =
        (0..512).map(|i| DVec3::new((i % 8) as f64, ((i / 8) % 8) as f64, (i / 64) as f64) * 0.1 + 0.05).collect();
    let ids: Vec<u64> = (0..512).collect();
    let mut grid = CellGrid::new(0.15, None).unwrap();
    let mut brute = BruteForce::new(0.15, None).unwrap();
    let (mut cache, mut got, mut want) = (QueryCache::new(), Vec::new(), Vec::new());
    for step in 0..3 {
        // a shear that changes which pairs lie within 0.15 but leaves the bounding box alone
        let x: Vec<DVec3> =
            lattice.iter().map(|p| *p + DVec3::new(0.0, 0.0, 0.02 * step as f64 * (p.x * 10.0 - 0.5).sin())).collect();
        grid.update(&x, &ids).unwrap();
        brute.update(&x, &ids).unwrap();
        // forwards, then backwards: the first query after an update is in the cell of the
        // last one before it, whose candidates have moved
        let order: Vec<usize> = if step % 2 == 0 { (0..x.len()).collect() } else { (0..x.len()).rev().collect() };
        for a in order {
            brute.neighbors(a, &x, &mut want);
            grid.neighbors_cached(a, &x, &mut got, &mut cache);
            assert_eq!(got, want, "step {step} particle {a}");
        }
    }
}

/// Lists are identical whatever the rayon thread count (the build is gather-only and the
/// counting sort is serial and stable).
#[test]
fn lists_do_not_depend_on_thread_count() {
    let x: Vec<DVec3> = (0..3000)
        .map(|i| {
            let f = i as f64;
            DVec3::new((f * 0.618).fract(), (f * 0.414).fract(), (f * 0.732).fract())
        })
        .collect();
    let ids: Vec<u64> = (0..3000).rev().collect();
    let lists = |threads: usize, kind: NeighborKind| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut s = kind.build::<DVec3>(0.08, None).unwrap();
            s.update(&x, &ids).unwrap();
            let mut all = Vec::new();
            let mut buf = Vec::new();
            for a in 0..x.len() {
                s.neighbors(a, &x, &mut buf);
                all.extend_from_slice(&buf);
            }
            all
        })
    };
    for kind in KINDS {
        assert_eq!(lists(1, kind), lists(2, kind), "{kind:?}");
    }
}
