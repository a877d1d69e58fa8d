//! colloidem fluid.
