//! Compiles `schemas/` with protox (no system `protoc`) into prost types,
//! writes the FileDescriptorSet that every MCAP schema record embeds, and
//! sets `SLOPE_GIT_COMMIT` for `--version` (src/build_info.rs).
use prost::Message as _;

/// The trimmed output of `git ARGS` in the package directory, if it succeeds.
fn git(args: &[&str]) -> Option<String> {
    let out = std::process::Command::new("git").args(args).output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !text.is_empty()).then_some(text)
}

/// The commit checked out, or why there is none; rebuilt when HEAD moves.
fn git_commit() -> String {
    println!("cargo:rerun-if-env-changed=SLOPE_GIT_COMMIT");
    if let Some(c) = std::env::var("SLOPE_GIT_COMMIT")
        .ok()
        .filter(|c| !c.is_empty())
    {
        return c; // set by whoever builds from a source archive
    }
    let Some(commit) = git(&["rev-parse", "--short=12", "HEAD"]) else {
        return "unknown: built outside a git checkout".into();
    };
    let mut watched = vec!["HEAD".to_string(), "packed-refs".to_string()];
    watched.extend(git(&["symbolic-ref", "-q", "HEAD"]));
    for name in watched {
        if let Some(path) = git(&["rev-parse", "--git-path", &name]) {
            if std::path::Path::new(&path).exists() {
                println!("cargo:rerun-if-changed={path}");
            }
        }
    }
    commit
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=schemas");
    println!("cargo:rustc-env=SLOPE_GIT_COMMIT={}", git_commit());
    let files = [
        "slope/v1/scene.proto",
        "slope/v1/frame.proto",
        "slope/v1/event.proto",
        "slope/v1/checkpoint.proto",
    ];
    let fds = protox::compile(files, ["schemas"])?;
    // Viewers need all imports but not the source info.
    let mut embed = fds.clone();
    for f in &mut embed.file {
        f.source_code_info = None;
    }
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("slope_descriptor.bin"), embed.encode_to_vec())?;
    prost_build::Config::new().compile_fds(fds)?;
    Ok(())
}
