//! The RON map file format (version 1) and its loading into a validated `World`.
