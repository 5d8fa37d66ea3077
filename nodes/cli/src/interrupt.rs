//! What ctrl-c does to a reconstruction that checkpoints: the first SIGINT or
//! SIGTERM lets the iteration in progress finish and saves a checkpoint; a second
//! one ends the process at once.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Installs the handler and returns the flag it sets (the lab's
/// `reconstruct::InterruptHandler`).
pub fn checkpoint_on_interrupt() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let set = flag.clone();
    std::thread::spawn(move || {
        let Ok(runtime) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            return;
        };
        runtime.block_on(async {
            swarm_ros::shutdown_signal().await;
            set.store(true, Ordering::SeqCst);
            eprintln!(
                "reconstruct: interrupted; saving a checkpoint after this iteration (interrupt again to stop at once, losing what the last checkpoint does not hold)"
            );
            swarm_ros::shutdown_signal().await;
            std::process::exit(130);
        });
    });
    flag
}
