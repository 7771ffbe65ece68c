//! `taraz` command-line tool. Without arguments it runs `taraz reproduce`.

mod cli;

fn main() {
    restore_sigpipe();
    if let Err(e) = cli::run() {
        eprintln!("taraz: {e}");
        std::process::exit(1);
    }
}

/// Rust ignores SIGPIPE, so writing to a closed pipe (`taraz align … | head -1`) makes
/// `println!` panic (exit 101). Restoring the default disposition makes such a write
/// end the process quietly by the signal, like every other Unix filter (shell status 141).
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any other thread exists; SIG_DFL is a
    // valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
