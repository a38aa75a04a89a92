//! Progress bars on stderr, made one way: hidden unless asked for, and a
//! plain bar should indicatif refuse a template.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `total` units drawn with `template` (indicatif's syntax); a
/// hidden bar, which draws nothing, when not `shown`.
pub fn bar(shown: bool, total: u64, template: &str) -> ProgressBar {
    if !shown {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    b.set_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b
}

/// The bar of a command that reads `frames` frames of a log (`analyze`,
/// `export`), named by `command`.
pub fn frames_bar(command: &str, frames: usize, shown: bool) -> ProgressBar {
    let template = format!(
        "{{spinner}} {command} [{{bar:30}}] {{pos}}/{{len}} frames {{per_sec}} eta {{eta}}"
    );
    bar(shown, frames as u64, &template)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bar_not_asked_for_is_hidden_and_one_asked_for_counts_its_frames() {
        assert!(frames_bar("export", 10, false).is_hidden());
        let b = frames_bar("export", 10, true);
        assert_eq!(b.length(), Some(10));
    }
}
