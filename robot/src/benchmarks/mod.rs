//! Benchmarks behind `foothold bench ...`: each returns a serialisable report.

pub mod perception;
