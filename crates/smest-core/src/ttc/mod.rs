//! Guaranteed time to contact from a tracked contour (SPEC 7).
