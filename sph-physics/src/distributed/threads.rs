//! [`ThreadComm`]: the ranks of a distributed run as threads of one process.

use super::Communicator;
use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, Sender, channel};

/// A [`Communicator`] between threads of one process, over channels: `ThreadComm::world(n)`
/// gives the `n` ranks, one for each thread to move into. For tests (the same decomposition
/// and messages as over MPI, without `mpirun`) and for trying a decomposition on one
/// machine; a real run uses MPI.
///
/// ```
/// use sph_physics::distributed::{Communicator, ThreadComm};
/// let ranks = ThreadComm::world(3);
/// let sums: Vec<u64> = std::thread::scope(|s| {
///     let handles: Vec<_> = ranks
///         .into_iter()
///         .map(|mut c| s.spawn(move || c.sum(c.rank() as u64 + 1)))
///         .collect();
///     handles.into_iter().map(|h| h.join().unwrap()).collect()
/// });
/// assert_eq!(sums, vec![6, 6, 6]);
/// ```
pub struct ThreadComm {
    rank: usize,
    to: Vec<Sender<(usize, Vec<u64>)>>,
    inbox: Receiver<(usize, Vec<u64>)>,
    /// Messages that arrived ahead of their exchange, by sender (each sender's in order).
    early: Vec<VecDeque<Vec<u64>>>,
}

impl ThreadComm {
    /// The `n` ranks of a world.
    pub fn world(n: usize) -> Vec<ThreadComm> {
        let (to, inboxes): (Vec<_>, Vec<_>) = (0..n).map(|_| channel()).unzip();
        inboxes
            .into_iter()
            .enumerate()
            .map(|(rank, inbox)| ThreadComm { rank, to: to.clone(), inbox, early: vec![VecDeque::new(); n] })
            .collect()
    }
}

impl Communicator for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.to.len()
    }
    /// Every rank sends one message to every other rank (an empty one too), so that the
    /// k-th message from a rank belongs to the k-th exchange.
    fn exchange(&mut self, send: &[Vec<u64>], recv: &mut [Vec<u64>]) {
        let me = self.rank;
        for (r, tx) in self.to.iter().enumerate().filter(|&(r, _)| r != me) {
            tx.send((me, send[r].clone())).expect("a rank hung up during an exchange");
        }
        recv[me].clone_from(&send[me]);
        for r in (0..self.size()).filter(|&r| r != me) {
            while self.early[r].is_empty() {
                let (from, words) = self.inbox.recv().expect("a rank hung up during an exchange");
                self.early[from].push_back(words);
            }
            recv[r] = self.early[r].pop_front().expect("a message is queued");
        }
    }
}
