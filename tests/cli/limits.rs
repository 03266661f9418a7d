//! Running the `cdpr` binary under a memory limit and a timeout, for the tests of hostile
//! input: a case that would allocate without bound fails instead of taking the machine,
//! and one that would block fails instead of hanging the test run.

use std::io::Read;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `cdpr args...` with its address space limited to `mem_bytes` (`ulimit -v` in a
/// shell that then `exec`s the binary, so no `unsafe` is needed here) and kills it after
/// `timeout`, panicking with the command. Stdin is empty; stdout and stderr are read on
/// threads, so a chatty child cannot block on a full pipe.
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
        .expect("spawn sh");
    let drain = |mut pipe: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            pipe.read_to_end(&mut bytes).expect("read the child's output");
            bytes
        })
    };
    let stdout = drain(Box::new(child.stdout.take().expect("stdout")));
    let stderr = drain(Box::new(child.stderr.take().expect("stderr")));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for cdpr") {
            break status;
        }
        if start.elapsed() > timeout {
            // The child is ours; a kill that fails means it has just exited.
            let _ = child.kill();
            let _ = child.wait();
            panic!("cdpr {args:?} did not finish within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: stdout.join().expect("stdout thread"),
        stderr: stderr.join().expect("stderr thread"),
    }
}
