//! The control layer's integration tests, one binary: the laws against an exact stand-in for
//! the hand (`laws`) and in closed loop with the kinematics layer's simulator
//! (`closed_loop`).

mod closed_loop;
mod common;
mod laws;
