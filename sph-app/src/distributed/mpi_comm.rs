//! [`MpiComm`]: the [`Transport`] (`sph_physics::distributed::Communicator`) over MPI (rsmpi, over Open MPI), for the `mpi` feature.

use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use sph_physics::distributed::Communicator as Transport;

/// Initialises MPI for this process (called once, from `main`, before any run); the returned
/// universe finalises MPI when dropped, so `main` holds it to the end. MPI calls come from the
/// main thread only (rayon's workers compute, they do not communicate): `Funneled`. `None`
/// when the process was not started by an MPI launcher and MPI cannot initialise.
pub fn init_mpi() -> Option<mpi::environment::Universe> {
    mpi::initialize_with_threading(mpi::Threading::Funneled).map(|(u, _)| u)
}

/// MPI's world communicator: point-to-point non-blocking sends and receives for the halo and
/// migration (`MPI_Isend`/`MPI_Irecv`, the lengths first by `MPI_Alltoall` when unknown),
/// `MPI_Allreduce` for the maxima.
#[derive(Clone, Copy, Debug)]
pub struct MpiComm {
    rank: usize,
    size: usize,
}

impl MpiComm {
    /// The world, if MPI is initialised ([`init_mpi`]).
    pub fn world() -> Option<MpiComm> {
        if !mpi::environment::is_initialized() || mpi::environment::is_finalized() {
            return None;
        }
        let w = SimpleCommunicator::world();
        Some(MpiComm { rank: w.rank() as usize, size: w.size() as usize })
    }

    /// `MPI_Abort` on the world: every rank stops with `code`.
    pub fn abort(&self, code: i32) -> ! {
        SimpleCommunicator::world().abort(code)
    }
}

impl Transport for MpiComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn exchange(&mut self, send: &[Vec<u64>], recv: &mut [Vec<u64>]) {
        let world = SimpleCommunicator::world();
        let counts: Vec<u64> = send.iter().map(|b| b.len() as u64).collect();
        let mut incoming = vec![0u64; self.size];
        world.all_to_all_into(&counts[..], &mut incoming[..]);
        for (r, n) in recv.iter_mut().zip(incoming) {
            r.resize(n as usize, 0);
        }
        self.exchange_sized(send, recv);
    }
    fn exchange_sized(&mut self, send: &[Vec<u64>], recv: &mut [Vec<u64>]) {
        let world = SimpleCommunicator::world();
        let me = self.rank;
        recv[me].clone_from(&send[me]);
        mpi::request::multiple_scope(2 * self.size, |scope, requests| {
            for (r, buf) in send.iter().enumerate().filter(|(r, b)| *r != me && !b.is_empty()) {
                requests.add(world.process_at_rank(r as i32).immediate_send(scope, &buf[..]));
            }
            for (r, buf) in recv.iter_mut().enumerate().filter(|(r, b)| *r != me && !b.is_empty()) {
                requests.add(world.process_at_rank(r as i32).immediate_receive_into(scope, &mut buf[..]));
            }
            requests.wait_all(&mut Vec::new());
        });
    }
    fn max(&mut self, x: f64) -> f64 {
        let mut m = 0.0f64;
        SimpleCommunicator::world().all_reduce_into(&x, &mut m, SystemOperation::max());
        m
    }
}
