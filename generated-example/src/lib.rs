//! The paper's quadcopter as a user crate of mpcgen.
