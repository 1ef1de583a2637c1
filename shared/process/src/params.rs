//! Process parameters from a deployment's `[processes.<name>.params]` table.

use serde::de::DeserializeOwned;

/// Parses a params table into `T` (which denies unknown fields), naming the table in errors.
pub fn parse_params<T: DeserializeOwned + Default>(
    table: &toml::Table,
    process: &str,
) -> Result<T, String> {
    if table.is_empty() {
        return Ok(T::default());
    }
    T::deserialize(toml::Value::Table(table.clone()))
        .map_err(|e| format!("processes.{process}.params: {}", e.to_string().trim()))
}
