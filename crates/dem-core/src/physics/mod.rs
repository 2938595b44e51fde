//! Interaction laws: the beam, the overlap repulsion, and the stability estimate.

pub mod beam;
pub mod breaking;
pub mod contact;
pub mod stability;
