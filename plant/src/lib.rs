//! Simulated PacFlyer (placeholder: filled by the plant issue).
