//! Built-in verification suite.
