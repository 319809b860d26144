//! Set-membership SLAM from range and bearing (SPEC 5).
