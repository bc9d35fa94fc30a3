//! What the shell needs from the core, as a trait: the loop in [`crate::run`] is written
//! against it, [`crate::core_adapter`] implements it for the real
//! [`pacflyer_autopilot::autopilot::Autopilot`], and the loop's own tests drive it with a scripted core.

use pacflyer_autopilot::actuators::ActuatorCommands;
use pacflyer_autopilot::sensors::{BatterySample, GpsFix, RcInput};
use pacflyer_autopilot::time::Micros;

use crate::hil::SensorSet;

/// MAVLink `MAV_SEVERITY` values for the shell's own STATUSTEXTs (the core's table).
pub use pacflyer_autopilot::mavlink::consts::severity;

/// The core as the SITL shell drives it. Call order per step: `handle_*` inputs (any order,
/// non-decreasing `now`), then `update_actuators(now)` (the actuator commands, sent to the
/// plant at once) and `update_rest(now)`, then drain `poll_link_frame` for every link.
/// `update(now)` is both at once (the loop without a plant).
pub trait SitlCore {
    /// Number of ground links the core serves (the shell maps sockets to `0..link_count()`).
    fn link_count(&self) -> usize;
    fn handle_sensors(&mut self, now: Micros, sensors: &SensorSet);
    fn handle_gps(&mut self, now: Micros, fix: &GpsFix);
    fn handle_rc(&mut self, now: Micros, rc: &RcInput);
    fn handle_battery(&mut self, now: Micros, sample: &BatterySample);
    /// Raw bytes received on ground link `link` (any fragmentation).
    fn handle_link_bytes(&mut self, now: Micros, link: usize, bytes: &[u8]);
    /// Run whatever is due at `now`.
    fn update(&mut self, now: Micros);
    /// The part of `update(now)` the actuator commands depend on; returns them. A core that
    /// cannot split its update runs all of it here.
    fn update_actuators(&mut self, now: Micros) -> ActuatorCommands {
        self.update(now);
        self.actuators()
    }
    /// The rest of `update(now)`, after `update_actuators(now)`: while the plant steps.
    fn update_rest(&mut self, _now: Micros) {}
    /// The next instant `update` has work to do (not before `now`), if the core knows it.
    fn poll_at(&self, now: Micros) -> Option<Micros>;
    fn actuators(&self) -> ActuatorCommands;
    fn armed(&self) -> bool;
    /// Move the next frame queued for `link` into `buf`; its length, or `None` when empty.
    fn poll_link_frame(&mut self, link: usize, buf: &mut [u8]) -> Option<usize>;
    /// The vehicle's MAVLink system id.
    fn system_id(&self) -> u8;
    /// Change (and persist) the system id, through the parameter protocol.
    fn set_system_id(&mut self, now: Micros, id: u8) -> Result<(), String>;
    /// The loop's load for SYS_STATUS `load`, 0.1 % (the core owns no clock to time itself).
    fn set_load_permille(&mut self, load: u16);
    /// Queue a STATUSTEXT from the shell (e.g. "plant lost") on every link.
    fn send_statustext(&mut self, now: Micros, severity: u8, text: &str);
    /// Turn MAVLink 2 signing off on `link` (`--unsigned-link`, the mission runner's internal
    /// link). False if this core cannot (the board simulator's firmware has no such setting).
    fn set_link_unsigned(&mut self, _link: usize) -> bool {
        false
    }
}
