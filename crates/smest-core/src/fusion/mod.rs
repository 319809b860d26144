//! Set-valued map fusion by LP (SPEC 6.2) and the team filter (SPEC 6.1).
