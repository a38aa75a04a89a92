//! An error and its causes as one line for people.
//!
//! Our error types print their cause inside their own message ("cannot read
//! run.mcap: No such file or directory") and also hand it on as the source,
//! so that programs can walk the chain. anyhow's `{:#}` prints every link,
//! which repeats such a cause. [`describe`] drops a link whose text the line
//! already holds.

/// `e` and its causes, outermost first, joined by ": ", each text once.
pub fn describe(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("cannot read {path}: {source}")]
    struct Read {
        path: String,
        source: std::io::Error,
    }

    #[test]
    fn a_cause_named_in_its_parent_is_said_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory");
        let e = anyhow::Error::new(Read {
            path: "run.mcap".into(),
            source: io,
        })
        .context("cannot resume from run.mcap");
        assert_eq!(
            format!("{e:#}"),
            "cannot resume from run.mcap: cannot read run.mcap: No such file or directory: No such file or directory"
        );
        assert_eq!(
            describe(&e),
            "cannot resume from run.mcap: cannot read run.mcap: No such file or directory"
        );
        // A cause the message does not repeat is kept.
        let plain = anyhow::anyhow!("disk full").context("cannot write run.mcap");
        assert_eq!(describe(&plain), "cannot write run.mcap: disk full");
    }
}
