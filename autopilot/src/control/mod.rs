//! Hover control (thesis §3.2): the PID block, the attitude cascade, the decoupling mixer with
//! its actuator maps, and the position controller.

pub mod attitude;
pub mod mixer;
pub mod pid;
pub mod position;
// Cruise side and transitions: thesis §4.2, §5.2.
pub mod cruise;
pub mod envelope;
pub mod navigation;
pub mod transition;
