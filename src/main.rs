//! `taraz` command-line tool. Without arguments it runs `taraz reproduce`.

mod cli;

fn main() {
    restore_sigpipe();
    watch_interrupts();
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

/// SIGINT and SIGTERM (Ctrl-C, `kill`) remove the staged temporary outputs
/// (`cli::outputs::remove_temporaries`) and then end the process by the same signal
/// (shell status 130 or 143). The signals are blocked in every thread and taken by one
/// thread with `sigwait`, so the clean-up runs as ordinary code, not in a signal handler.
/// A signal the parent set to be ignored (`nohup`, background jobs) stays ignored.
fn watch_interrupts() {
    #[cfg(unix)]
    {
        // SAFETY: called in `main` before any other thread exists, so the mask set here
        // is inherited by every thread; all pointers passed are to live locals.
        let set = unsafe {
            let mut set: libc::sigset_t = std::mem::zeroed();
            libc::sigemptyset(&mut set);
            for sig in [libc::SIGINT, libc::SIGTERM] {
                let mut old: libc::sigaction = std::mem::zeroed();
                if libc::sigaction(sig, std::ptr::null(), &mut old) == 0
                    && old.sa_sigaction != libc::SIG_IGN
                {
                    libc::sigaddset(&mut set, sig);
                }
            }
            if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
                return;
            }
            set
        };
        let spawned = std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || on_signal(&set));
        if spawned.is_err() {
            // No watcher: let the signals act by default again.
            // SAFETY: `set` is an initialised signal set.
            unsafe { libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut()) };
        }
    }
}

/// The watcher thread: waits for a signal of `set`, removes the temporaries, ends the
/// process by that signal.
#[cfg(unix)]
fn on_signal(set: &libc::sigset_t) {
    let mut sig: libc::c_int = 0;
    // SAFETY: `set` is an initialised signal set, blocked in every thread; `sig` a live local.
    while unsafe { libc::sigwait(set, &mut sig) } != 0 {}
    cli::outputs::remove_temporaries();
    // SAFETY: plain libc calls on an initialised local set; SIG_DFL is a valid disposition.
    unsafe {
        let mut one: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut one);
        libc::sigaddset(&mut one, sig);
        libc::signal(sig, libc::SIG_DFL);
        libc::pthread_sigmask(libc::SIG_UNBLOCK, &one, std::ptr::null_mut());
        libc::raise(sig);
    }
    // Not reached when the signal ends the process; the shell's status otherwise.
    std::process::exit(128 + sig);
}
