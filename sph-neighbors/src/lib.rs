//! # sph-neighbors (skeleton)
//!
//! Neighbour search strategies behind one trait: a counting-sort cell grid, a kd-tree on
//! rstar, and a stored (CSR) neighbour list with a skin. Filled by the neighbour-search issue.
