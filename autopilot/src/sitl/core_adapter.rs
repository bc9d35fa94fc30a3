//! [`SitlCore`] for the real core, [`Autopilot`] over the storage file.

use crate::actuators::ActuatorCommands;
use crate::autopilot::Autopilot;
use crate::sensors::{GpsFix, RcInput};
use crate::time::Micros;

use super::core_if::SitlCore;
use super::hil::SensorSet;
use super::storage_file::FileStorage;

pub struct CoreAdapter {
    ap: Autopilot<FileStorage>,
}

impl CoreAdapter {
    pub fn new(storage: FileStorage, now: Micros) -> Self {
        let ap = Autopilot::new(storage, now);
        tracing::info!(loaded = ap.loaded_params(), "parameters loaded from storage");
        Self { ap }
    }

    pub fn autopilot(&self) -> &Autopilot<FileStorage> {
        &self.ap
    }
}

impl SitlCore for CoreAdapter {
    fn link_count(&self) -> usize {
        0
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

    fn handle_link_bytes(&mut self, _now: Micros, _link: usize, _bytes: &[u8]) {}

    fn update(&mut self, now: Micros) {
        self.ap.update(now);
        while let Some(ev) = self.ap.vehicle_mut().poll_event() {
            tracing::info!(target: "vehicle", "{ev:?}");
        }
    }

    fn poll_at(&self) -> Option<Micros> {
        Some(self.ap.poll_at())
    }

    fn actuators(&self) -> ActuatorCommands {
        self.ap.actuators()
    }

    fn armed(&self) -> bool {
        self.ap.vehicle().armed()
    }

    fn poll_link_frame(&mut self, _link: usize, _buf: &mut [u8]) -> Option<usize> {
        None
    }

    fn send_statustext(&mut self, _now: Micros, _severity: u8, text: &str) {
        tracing::warn!(target: "vehicle", "{text}");
    }
}
