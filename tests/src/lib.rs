//! Integration tests for mpcgen; everything lives under `tests/`.
