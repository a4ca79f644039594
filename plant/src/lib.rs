//! Host simulator of the float-over barge (6-DOF CPTDM). Not yet implemented: this crate only
//! fixes its place in the workspace and its dependency on [`protocol`].

pub use protocol;
