//! Contact laws (SPEC §1).

pub mod multi_hertz;
