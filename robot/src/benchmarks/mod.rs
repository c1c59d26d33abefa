//! Benchmarks behind `foothold bench ...`: each returns a serialisable report.

pub mod mpc;
pub mod perception;
pub mod planning;
