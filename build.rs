//! Compiles `schemas/` with protox (no system `protoc`) into prost types, and
//! writes the FileDescriptorSet that every MCAP schema record embeds.
use prost::Message as _;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=schemas");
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
