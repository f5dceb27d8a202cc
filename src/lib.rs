//! subtrace
