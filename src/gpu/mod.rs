//! gpu placeholder
