//! Progress bars (indicatif) for the long CPU references: drawn on a terminal, hidden when the
//! output is a file or a pipe (CI logs keep their plain lines).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps labelled `what`, with elapsed time and an estimate of what is left.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template(
        "  {msg} [{bar:40}] {pos}/{len} ({elapsed_precise}, about {eta} left)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_string());
    bar
}
