//! GPU lanes (being written).
