//! The progress bars of the training commands (on stderr, hidden when quiet).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` `unit`s labelled `prefix`, showing elapsed time, rate and a
/// message; hidden when `quiet`.
pub fn bar(len: u64, prefix: String, unit: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{prefix}} [{{elapsed_precise}}] {{bar:30}} {{pos}}/{{len}} {unit}, {{per_sec}}, {{msg}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(prefix);
    bar
}
