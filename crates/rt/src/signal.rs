//! SIGINT and SIGTERM as a stop flag, through signal-hook: the first asks for a clean stop, a
//! second of either ends the process (exit status 130) for when a clean stop hangs.

use std::io;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Installs handlers for SIGINT and SIGTERM that set the returned flag. Once the flag is set, a
/// further SIGINT or SIGTERM terminates the process with status 130.
pub fn stop_on_signals() -> io::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // The conditional shutdown is registered first, so it sees the flag as it was before
        // this signal set it: only a second signal terminates.
        signal_hook::flag::register_conditional_shutdown(signal, 130, stop.clone())?;
        signal_hook::flag::register(signal, stop.clone())?;
    }
    Ok(stop)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::Ordering;

    #[test]
    fn a_stop_signal_sets_the_flag() {
        let stop = stop_on_signals().unwrap();
        assert!(!stop.load(Ordering::SeqCst));
        signal_hook::low_level::raise(signal_hook::consts::SIGTERM).unwrap();
        assert!(stop.load(Ordering::SeqCst));
    }
}
