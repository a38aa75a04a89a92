//! Scene files: TOML → validated scene.
