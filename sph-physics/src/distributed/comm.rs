//! [`Communicator`]: what a distributed run needs of its transport.

/// The messages between the ranks of a distributed run: each rank holds one, and every rank
/// calls each method in the same order (they are collective). Buffers are `u64` words
/// ([`sph_core::Particles::pack`] records, or `f64` bits), so a value arrives bit for bit.
///
/// `sph-app` implements it over MPI (the `mpi` feature); [`super::ThreadComm`] implements it
/// between threads of one process, for tests and for trying a decomposition without MPI.
pub trait Communicator: Send {
    /// This rank, `0..size`.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// Sends `send[r]` to every rank `r` and receives into `recv[r]` what rank `r` sent this
    /// one (`send[rank]` is copied to `recv[rank]`); lengths are not known beforehand.
    fn exchange(&mut self, send: &[Vec<u64>], recv: &mut [Vec<u64>]);
    /// As [`Communicator::exchange`], when each `recv[r]` is already sized to what rank `r`
    /// sends (zero: nothing is sent): lets a transport skip the exchange of lengths and the
    /// empty messages.
    fn exchange_sized(&mut self, send: &[Vec<u64>], recv: &mut [Vec<u64>]) {
        self.exchange(send, recv);
    }
    /// The largest `x` over all ranks (exact: the same bits on every rank, whatever the
    /// rank count, since `max` is associative).
    fn max(&mut self, x: f64) -> f64 {
        let n = self.size();
        let send = vec![vec![x.to_bits()]; n];
        let mut recv = vec![Vec::new(); n];
        self.exchange(&send, &mut recv);
        recv.iter().map(|r| f64::from_bits(r[0])).fold(f64::NEG_INFINITY, f64::max)
    }
    /// The sum of `x` over all ranks (integers: exact in any order).
    fn sum(&mut self, x: u64) -> u64 {
        let n = self.size();
        let send = vec![vec![x]; n];
        let mut recv = vec![Vec::new(); n];
        self.exchange(&send, &mut recv);
        recv.iter().map(|r| r[0]).sum()
    }
    /// Every rank's `words`, in rank order, on every rank.
    fn all_gather(&mut self, words: &[u64]) -> Vec<Vec<u64>> {
        let n = self.size();
        let send = vec![words.to_vec(); n];
        let mut recv = vec![Vec::new(); n];
        self.exchange(&send, &mut recv);
        recv
    }
    /// Every rank's `words`, in rank order, on rank 0 (`None` elsewhere).
    fn gather(&mut self, words: &[u64]) -> Option<Vec<Vec<u64>>> {
        let n = self.size();
        let mut send = vec![Vec::new(); n];
        send[0] = words.to_vec();
        let mut recv = vec![Vec::new(); n];
        self.exchange(&send, &mut recv);
        (self.rank() == 0).then_some(recv)
    }
}

/// One rank alone: every exchange is a copy. A distributed run on it is the plain run.
#[derive(Clone, Copy, Debug, Default)]
pub struct SingleRank;

impl Communicator for SingleRank {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn exchange(&mut self, send: &[Vec<u64>], recv: &mut [Vec<u64>]) {
        recv[0].clone_from(&send[0]);
    }
}

impl<C: Communicator + ?Sized> Communicator for Box<C> {
    fn rank(&self) -> usize {
        (**self).rank()
    }
    fn size(&self) -> usize {
        (**self).size()
    }
    fn exchange(&mut self, send: &[Vec<u64>], recv: &mut [Vec<u64>]) {
        (**self).exchange(send, recv);
    }
    fn exchange_sized(&mut self, send: &[Vec<u64>], recv: &mut [Vec<u64>]) {
        (**self).exchange_sized(send, recv);
    }
    fn max(&mut self, x: f64) -> f64 {
        (**self).max(x)
    }
    fn sum(&mut self, x: u64) -> u64 {
        (**self).sum(x)
    }
    fn all_gather(&mut self, words: &[u64]) -> Vec<Vec<u64>> {
        (**self).all_gather(words)
    }
    fn gather(&mut self, words: &[u64]) -> Option<Vec<Vec<u64>>> {
        (**self).gather(words)
    }
}
