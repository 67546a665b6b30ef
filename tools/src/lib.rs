//! imsynth tools library.
