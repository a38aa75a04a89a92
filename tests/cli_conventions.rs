//! The conventions of docs/cli.md: `--version` names the commit, completions
//! generate for bash, zsh and fish, usage errors exit 2.

use std::process::Command;

fn run(bin: &str, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(bin).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const BINS: [(&str, &str); 2] = [
    ("slope-sim", env!("CARGO_BIN_EXE_slope-sim")),
    ("slope-topo", env!("CARGO_BIN_EXE_slope-topo")),
];

#[test]
fn version_names_the_crate_version_and_the_commit() {
    // The commit of the checkout, when the tests run in one (as in CI).
    let head = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    for (name, bin) in BINS {
        let (code, out, err) = run(bin, &["--version"]);
        assert_eq!(code, 0, "{err}");
        let want = match &head {
            Some(c) if std::env::var_os("SLOPE_GIT_COMMIT").is_none() => {
                format!("{name} {} (commit {c})\n", env!("CARGO_PKG_VERSION"))
            }
            _ => format!("{name} {}\n", slope::build_info::VERSION),
        };
        assert_eq!(out, want);
    }
}

#[test]
fn completions_generate_for_bash_zsh_and_fish() {
    for (name, bin) in BINS {
        for shell in ["bash", "zsh", "fish"] {
            let (code, out, err) = run(bin, &["completions", shell]);
            assert_eq!(code, 0, "{name} {shell}: {err}");
            // The script names the program and completes its subcommands.
            let sub = if name == "slope-sim" {
                "record"
            } else {
                "export"
            };
            assert!(
                out.contains(name) && out.contains(sub) && out.len() > 1000,
                "{name} {shell}: {out}"
            );
        }
        let (code, _, err) = run(bin, &["completions", "tcsh"]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("possible values"), "{err}");
    }
}

#[test]
fn usage_errors_exit_2() {
    for (_, bin) in BINS {
        let (code, _, err) = run(bin, &["no-such-command"]);
        assert_eq!(code, 2, "{err}");
    }
}

#[test]
fn prepare_refuses_a_missing_output_folder_before_it_prepares() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("missing").join("packed.mcap");
    let (code, _, err) = run(
        env!("CARGO_BIN_EXE_slope-sim"),
        &["prepare", "--out", out.to_str().unwrap(), "-q"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("does not exist") && err.contains("missing"),
        "{err}"
    );
    assert!(!out.exists());
}
