//! The one error of every configuration file — deployment, chair, scenario: the file, and the
//! line (a parse error) or the field (a refused value) with what is wrong.

/// Why a configuration file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    /// Not TOML of the expected shape; the message names the line and column.
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    /// A value out of its range or inconsistent with another; `field` is its dotted path.
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        path: String,
        field: String,
        message: String,
    },
}
