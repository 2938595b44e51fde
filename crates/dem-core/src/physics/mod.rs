//! Interaction laws: the beam, the overlap repulsion, contact friction, and the stability estimate.

pub mod beam;
pub mod breaking;
pub mod contact;
pub mod friction;
pub mod stability;
