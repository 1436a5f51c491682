//! airlight placeholder
