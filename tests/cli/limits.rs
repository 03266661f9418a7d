//! Running the `cdpr` binary under a memory limit and a timeout, for the hostile-input
//! tests: an input that makes the binary allocate without bound fails its allocation
//! (and the test sees the abort) instead of taking the machine's memory, and one that
//! makes it hang is killed instead of hanging the test run.
//!
//! The limit is set in the child by the shell (`ulimit -v`, the address space in KiB)
//! before it `exec`s the binary, so that no `unsafe` `pre_exec` is needed.

use std::io::Read;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// 1 GiB: room for the binary's mappings and any honest command of these tests.
pub const MEMORY: u64 = 1 << 30;

/// 120 s: far above any honest command of these tests, even in a debug build on a busy
/// machine; only a hang reaches it.
pub const TIMEOUT: Duration = Duration::from_secs(120);

/// Runs `cdpr args..` with at most `mem_bytes` of address space, killed after `timeout`.
/// Returns its output; a killed child has no exit code (`status.code()` is `None`).
pub fn run_limited(args: &[&str], mem_bytes: u64, timeout: Duration) -> Output {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {} && exec \"$0\" \"$@\"", mem_bytes / 1024))
        .arg(env!("CARGO_BIN_EXE_cdpr"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    // Read both pipes while the child runs: a child that fills one would block forever.
    let drain = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut pipe) = pipe {
                let _ = pipe.read_to_end(&mut bytes);
            }
            bytes
        })
    };
    let stdout = drain(child.stdout.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let stderr = drain(child.stderr.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("the child can be waited for") {
            break status;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            break child.wait().expect("the killed child can be waited for");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: stdout.join().expect("the stdout reader does not panic"),
        stderr: stderr.join().expect("the stderr reader does not panic"),
    }
}
