//! Disordered mounts (placeholder, being written).
