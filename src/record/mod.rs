//! Recording: the protobuf types of the log (`schemas/`) and the MCAP sink.

/// Generated protobuf types of `schemas/slope/v1/*.proto`.
#[allow(missing_docs, clippy::all)]
pub mod pb {
    include!(concat!(env!("OUT_DIR"), "/slope.v1.rs"));
}

/// The FileDescriptorSet of all slope schemas, embedded as each MCAP schema's data.
pub const SLOPE_FDS: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/slope_descriptor.bin"));
