//! JSON output: every file the bench writes as JSON goes through here.

use crate::error::{Error, Result};
use serde::Serialize;

/// Pretty JSON of a serialisable value, newline-terminated.
pub fn json<T: Serialize>(v: &T) -> Result<String> {
    serde_json::to_string_pretty(v)
        .map(|s| s + "\n")
        .map_err(|e| Error::Output(format!("JSON: {e}")))
}
