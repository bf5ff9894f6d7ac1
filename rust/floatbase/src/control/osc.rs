//! Operational space control (to be written).
