//! [`SitlCore`] for the real core, [`Autopilot`] over the storage file.

use pacflyer_autopilot::actuators::ActuatorCommands;
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::gcs::{LinkId, COMPONENT_ID, MAX_LINKS};

/// MAVLink MAV_PARAM_TYPE_REAL32.
const MAV_PARAM_TYPE_REAL32: u8 = 9;
use pacflyer_autopilot::sensors::{BatterySample, GpsFix, RcInput};
use pacflyer_autopilot::time::Micros;

use crate::core_if::SitlCore;
use crate::hil::SensorSet;
use crate::storage_file::FileStorage;

pub struct CoreAdapter {
    ap: Autopilot<FileStorage>,
}

impl CoreAdapter {
    pub fn new(storage: FileStorage, now: Micros) -> Self {
        let uid = uid_of(storage.path());
        let mut ap = Autopilot::new(storage, now);
        tracing::info!(loaded = ap.loaded_params(), uid, "parameters loaded from storage");
        // SITL "hardware": the uid of the storage file (a restart keeps it, two vehicles
        // differ); unix time at boot = now - core time, as ArduPilot's SITL GPS time.
        ap.set_uid(uid);
        let unix_now_us = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as u64);
        ap.set_unix_boot_us(unix_now_us.saturating_sub(now.0));
        Self { ap }
    }

    pub fn autopilot(&self) -> &Autopilot<FileStorage> {
        &self.ap
    }
}

/// The open onboard log ends with the process (a LOG_DISARMED log has no other end).
impl Drop for CoreAdapter {
    fn drop(&mut self) {
        self.ap.close_log();
    }
}

/// FNV-1a of the storage file's absolute path (stable across builds, never 0).
fn uid_of(path: &std::path::Path) -> u64 {
    let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in abs.as_os_str().as_encoded_bytes() {
        h = (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h.max(1)
}

impl SitlCore for CoreAdapter {
    fn link_count(&self) -> usize {
        MAX_LINKS
    }

    fn handle_sensors(&mut self, now: Micros, s: &SensorSet) {
        if let Some(imu) = &s.imu {
            self.ap.handle_imu(now, imu);
        }
        if let Some(b) = &s.baro {
            self.ap.handle_baro(now, b);
        }
        if let Some(m) = &s.mag {
            self.ap.handle_mag(now, m);
        }
        if let Some(a) = &s.airspeed {
            self.ap.handle_airspeed(now, a);
        }
    }

    fn handle_gps(&mut self, now: Micros, fix: &GpsFix) {
        self.ap.handle_gps(now, fix);
    }

    fn handle_rc(&mut self, now: Micros, rc: &RcInput) {
        self.ap.handle_rc(now, rc);
    }

    fn handle_battery(&mut self, now: Micros, s: &BatterySample) {
        self.ap.handle_battery(now, s);
    }

    fn handle_link_bytes(&mut self, now: Micros, link: usize, bytes: &[u8]) {
        if let Ok(link) = LinkId::try_from(link) {
            self.ap.handle_link_bytes(now, link, bytes);
        }
    }

    fn update(&mut self, now: Micros) {
        // Vehicle events leave as STATUSTEXT through the ground side (the shell logs those).
        self.ap.update(now);
        self.ap.set_output_pulses_from_commands();
    }

    fn update_actuators(&mut self, now: Micros) -> ActuatorCommands {
        let commands = self.ap.update_actuators(now);
        self.ap.set_output_pulses_from_commands();
        commands
    }

    fn update_rest(&mut self, now: Micros) {
        self.ap.update_rest(now);
    }

    fn poll_at(&self, now: Micros) -> Option<Micros> {
        self.ap.poll_at(now)
    }

    fn actuators(&self) -> ActuatorCommands {
        self.ap.actuators()
    }

    fn armed(&self) -> bool {
        self.ap.vehicle().armed()
    }

    fn poll_link_frame(&mut self, link: usize, buf: &mut [u8]) -> Option<usize> {
        self.ap.poll_link_bytes(LinkId::try_from(link).ok()?, buf)
    }

    fn system_id(&self) -> u8 {
        self.ap.gcs().system_id()
    }

    fn set_system_id(&mut self, now: Micros, id: u8) -> Result<(), String> {
        use pacflyer_autopilot::mavlink::frame::{Header, Version};
        use pacflyer_autopilot::mavlink::messages::{MavMessage, PARAM_SET_DATA};
        if self.system_id() == id {
            return Ok(());
        }
        // A PARAM_SET from a ground station (sysid 255) on link 0: the same path, bounds check
        // and persistence as when a person sets it.
        let msg = MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: id as f32,
            target_system: self.system_id(),
            target_component: COMPONENT_ID,
            param_id: "SYSID_THISMAV".into(),
            param_type: MAV_PARAM_TYPE_REAL32,
        });
        let h = Header {
            version: Version::V2,
            sequence: 0,
            system_id: 255,
            component_id: 190,
            message_id: 23,
        };
        self.ap.handle_mavlink(now, 0, &h, &msg);
        if self.system_id() == id {
            Ok(())
        } else {
            Err(format!(
                "the core kept system id {} (SYSID_THISMAV refused {id})",
                self.system_id()
            ))
        }
    }

    fn set_load_permille(&mut self, load: u16) {
        self.ap.set_load_permille(load);
    }

    fn send_statustext(&mut self, _now: Micros, severity: u8, text: &str) {
        self.ap.send_text(severity, text);
    }

    fn set_link_unsigned(&mut self, link: usize) -> bool {
        match LinkId::try_from(link) {
            Ok(l) if link < MAX_LINKS => {
                self.ap.set_link_unsigned(l, true);
                true
            }
            _ => false,
        }
    }
}
