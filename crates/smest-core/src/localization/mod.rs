//! Localization in a known map from visual angles (SPEC 3) and pose estimation (SPEC 4).
