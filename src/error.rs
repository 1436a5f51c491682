//! The one error type of the crate.

/// Every fallible operation in crepuscular returns this error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A numeric argument was NaN, infinite, negative or otherwise outside its documented range.
    #[error("invalid argument `{name}`: {reason}")]
    InvalidArgument {
        /// The argument's name, as in the function signature.
        name: &'static str,
        /// What was wrong with it.
        reason: String,
    },
    /// A size (width, height, length) was zero, too large, or did not match the data.
    #[error("invalid size: {0}")]
    InvalidSize(String),
    /// No GPU adapter could be found (and the caller required one).
    #[error("no GPU adapter: {0}")]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("could not create a GPU device: {0}")]
    RequestDevice(String),
    /// A WGSL shader failed to parse or validate.
    #[error("shader `{name}` is invalid: {message}")]
    Shader {
        /// The shader's file name.
        name: String,
        /// naga's diagnostic.
        message: String,
    },
    /// A GPU operation (buffer mapping, polling) failed.
    #[error("GPU operation failed: {0}")]
    Gpu(String),
    /// Reading or writing a file failed.
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
    /// Encoding or decoding an image failed.
    #[error("image error: {0}")]
    Image(String),
}
