//! The live view: the viewer topics and `/dem/stats` streamed through the
//! `foxglove` crate's WebSocket server (cargo feature `live`), so a viewer
//! can watch a run while it records. Nothing is built or sent while no
//! viewer is subscribed. Without the feature, [`LiveView::start`] says how
//! to get it.

use super::builder::VizMessage;

/// Parses `HOST:PORT` (e.g. `127.0.0.1:8765`; port 0 picks a free one).
pub fn parse_address(text: &str) -> Result<(String, u16), String> {
    let (host, port) = text
        .rsplit_once(':')
        .ok_or_else(|| format!("--live `{text}`: expected HOST:PORT, e.g. 127.0.0.1:8765"))?;
    let port = port
        .parse::<u16>()
        .map_err(|_| format!("--live `{text}`: `{port}` is not a port number (0-65535)"))?;
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        return Err(format!(
            "--live `{text}`: no host; use 127.0.0.1 for this machine only"
        ));
    }
    Ok((host.to_string(), port))
}

#[cfg(feature = "live")]
mod server {
    use super::super::topic::VizTopic;
    use super::VizMessage;
    use crate::record::{Topic, SLOPE_FDS};
    use foxglove::{
        Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle,
    };
    use std::sync::Arc;

    /// A running WebSocket server with one channel per viewer topic and one for `/dem/stats`.
    pub struct LiveView {
        // Kept so the channels stay registered while the server runs.
        _context: Arc<Context>,
        server: Option<WebSocketServerHandle>,
        viz: Vec<(VizTopic, Arc<RawChannel>)>,
        stats: Arc<RawChannel>,
    }

    impl LiveView {
        /// Starts the server on `address` (`HOST:PORT`), in its own threads.
        pub fn start(address: &str) -> Result<Self, String> {
            let (host, port) = super::parse_address(address)?;
            let context = Context::new();
            let mut viz = Vec::new();
            for t in VizTopic::ALL {
                let s = t.schema();
                let ch = context
                    .channel_builder(t.name())
                    .message_encoding(t.message_encoding())
                    .schema(s)
                    .build_raw()
                    .map_err(|e| format!("live channel {}: {e}", t.name()))?;
                viz.push((t, ch));
            }
            let stats = context
                .channel_builder(Topic::Stats.name())
                .message_encoding("protobuf")
                .schema(Schema::new(
                    Topic::Stats.schema_name(),
                    "protobuf",
                    SLOPE_FDS,
                ))
                .build_raw()
                .map_err(|e| format!("live channel /dem/stats: {e}"))?;
            let server = WebSocketServer::new()
                .name("slope-sim")
                .bind(host.clone(), port)
                .context(&context)
                // A slow viewer drops old frames instead of growing memory.
                .message_backlog_size(64)
                .start_blocking()
                .map_err(|e| format!("--live {address}: cannot start the WebSocket server: {e}"))?;
            Ok(Self {
                _context: context,
                server: Some(server),
                viz,
                stats,
            })
        }

        /// The port the server listens on.
        pub fn port(&self) -> u16 {
            self.server.as_ref().map(|s| s.port()).unwrap_or(0)
        }

        /// Whether a viewer is subscribed to any viewer topic.
        pub fn has_viewer(&self) -> bool {
            self.viz.iter().any(|(_, c)| c.has_sinks())
        }

        /// Whether a viewer is subscribed to `/dem/stats`.
        pub fn has_stats_viewer(&self) -> bool {
            self.stats.has_sinks()
        }

        /// Sends one viewer message to the subscribed viewers.
        pub fn log(&self, m: &VizMessage) {
            if let Some((_, c)) = self.viz.iter().find(|(t, _)| *t == m.topic) {
                c.log_with_meta(&m.data, PartialMetadata::with_log_time(m.log_time));
            }
        }

        /// Sends one encoded `slope.v1.FrameStats`.
        pub fn log_stats(&self, log_time: u64, data: &[u8]) {
            self.stats
                .log_with_meta(data, PartialMetadata::with_log_time(log_time));
        }

        /// Stops the server (also on drop).
        pub fn stop(&mut self) {
            if let Some(s) = self.server.take() {
                s.stop().wait_blocking();
            }
        }
    }

    impl Drop for LiveView {
        fn drop(&mut self) {
            self.stop();
        }
    }
}

#[cfg(not(feature = "live"))]
mod server {
    use super::VizMessage;
    use std::convert::Infallible;

    /// The live view; this build has no WebSocket server (feature `live` off),
    /// so it cannot be made.
    pub struct LiveView(Infallible);

    impl LiveView {
        /// Always an error naming the feature to build with.
        pub fn start(address: &str) -> Result<Self, String> {
            super::parse_address(address)?;
            Err("--live needs the WebSocket server, which this build does not have: build with `cargo build --release --features live`".into())
        }
        /// Unreachable (no value exists).
        pub fn port(&self) -> u16 {
            match self.0 {}
        }
        /// Unreachable (no value exists).
        pub fn has_viewer(&self) -> bool {
            match self.0 {}
        }
        /// Unreachable (no value exists).
        pub fn has_stats_viewer(&self) -> bool {
            match self.0 {}
        }
        /// Unreachable (no value exists).
        pub fn log(&self, _m: &VizMessage) {
            match self.0 {}
        }
        /// Unreachable (no value exists).
        pub fn log_stats(&self, _log_time: u64, _data: &[u8]) {
            match self.0 {}
        }
        /// Unreachable (no value exists).
        pub fn stop(&mut self) {
            match self.0 {}
        }
    }
}

pub use server::LiveView;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_parse_or_explain() {
        assert_eq!(
            parse_address("127.0.0.1:8765").unwrap(),
            ("127.0.0.1".into(), 8765)
        );
        assert_eq!(parse_address("[::1]:0").unwrap(), ("::1".into(), 0));
        for bad in ["8765", "127.0.0.1:http", ":8765", "127.0.0.1:70000"] {
            assert!(parse_address(bad).unwrap_err().contains("--live"), "{bad}");
        }
    }
}
