//! sampling placeholder
