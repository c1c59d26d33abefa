//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use std::net::TcpListener;
use std::time::Duration;

/// A block of three consecutive free loopback ports (robot, sim, viz) for one test. Distinct
/// per call within a process, and offset by the process id so concurrent test binaries rarely
/// collide. All below 32 768, where Linux's ephemeral ports start: a peer that keeps
/// connecting to a port nobody listens on yet can be handed that very port as its source and
/// connect to itself (TCP self-connect), and the node meant to listen there then cannot bind.
pub fn free_port_base() -> u16 {
    use std::sync::atomic::{AtomicU16, Ordering};
    static NEXT_BLOCK: AtomicU16 = AtomicU16::new(0);
    let process_offset = (std::process::id() % 400) as u16 * 30;
    loop {
        let block = NEXT_BLOCK.fetch_add(1, Ordering::Relaxed);
        let base = 20_000 + (process_offset + block * 3) % 12_000;
        if (0..3).all(|i| TcpListener::bind(("127.0.0.1", base + i)).is_ok()) {
            return base;
        }
    }
}

/// Bounded waits in networked tests.
pub const TIMEOUT: Duration = Duration::from_secs(10);

/// Path of the `foothold` binary built for these tests.
pub fn foothold_bin() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_BIN_EXE_foothold"))
}
