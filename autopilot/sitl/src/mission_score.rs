//! How closely a `--mission` flight kept to its plan, judged on the plant's truth rather than
//! on what the vehicle says about itself: the height error at each item the vehicle reports
//! reached, and how far from the landing item's point it came to rest. The summary line prints
//! both, so the SITL and the board simulator can be compared on the same mission.

use pacflyer_autopilot::mavlink::consts::cmd;
use pacflyer_autopilot::mission_item::MissionItem;

use crate::hil::Truth;
use crate::run::flat_distance_m;

/// `MAV_FRAME_GLOBAL` (AMSL) and `MAV_FRAME_GLOBAL_RELATIVE_ALT`, in both their plain and
/// `_INT` numbers: the frames whose height this can judge (not terrain-relative ones).
const FRAME_GLOBAL: [u8; 2] = [0, 5];
const FRAME_RELATIVE: [u8; 2] = [3, 6];

/// Items whose `z` is a height the vehicle is meant to be at when it reports them reached.
fn holds_height(command: u16) -> bool {
    matches!(
        command,
        cmd::NAV_WAYPOINT
            | cmd::NAV_LOITER_UNLIM
            | cmd::NAV_LOITER_TURNS
            | cmd::NAV_LOITER_TIME
            | cmd::NAV_LOITER_TO_ALT
            | cmd::NAV_TAKEOFF
            | cmd::NAV_VTOL_TAKEOFF
    )
}

#[derive(Clone, Copy, Debug, Default)]
pub struct MissionScore {
    /// The truth at first contact: the vehicle on the ground at home (lat, lon 1e-7 deg, AMSL m).
    home: Option<(i32, i32, f32)>,
    last_reached: Option<u16>,
    /// Largest |true height - item's height| at the items reached so far, m.
    pub max_alt_err_m: Option<f64>,
}

impl MissionScore {
    /// Every truth sample; the first one is taken as home.
    pub fn truth(&mut self, t: &Truth) {
        self.home.get_or_insert((t.lat_e7, t.lon_e7, t.alt_msl_m));
    }

    /// The vehicle's MISSION_ITEM_REACHED count as the runner last saw it, with the truth now.
    pub fn reached(&mut self, reached: Option<u16>, items: &[MissionItem], t: &Truth) {
        if reached.is_none() || reached == self.last_reached {
            return;
        }
        self.last_reached = reached;
        let (Some(seq), Some(home)) = (reached, self.home) else { return };
        let Some(item) = items.get(usize::from(seq)) else { return };
        if !holds_height(item.command) {
            return;
        }
        let target_msl = if FRAME_RELATIVE.contains(&item.frame) {
            home.2 + item.z
        } else if FRAME_GLOBAL.contains(&item.frame) {
            item.z
        } else {
            return;
        };
        let err = f64::from((t.alt_msl_m - target_msl).abs());
        self.max_alt_err_m = Some(self.max_alt_err_m.map_or(err, |m| m.max(err)));
    }

    /// Horizontal distance from the truth at the end to where the mission meant to land: the
    /// last item's point for NAV_LAND / NAV_VTOL_LAND with a position, home for RTL. `None`
    /// for a mission that does not end by landing, or lands wherever it is (lat/lon 0).
    pub fn landing_error_m(&self, items: &[MissionItem], t: &Truth) -> Option<f64> {
        let last = items.last()?;
        let (lat, lon) = match last.command {
            cmd::NAV_LAND | cmd::NAV_VTOL_LAND if last.x != 0 || last.y != 0 => (last.x, last.y),
            cmd::NAV_RETURN_TO_LAUNCH => self.home.map(|h| (h.0, h.1))?,
            _ => return None,
        };
        Some(flat_distance_m(lat, lon, t.lat_e7, t.lon_e7))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAT: i32 = 473_977_000;
    const LON: i32 = 85_456_000;
    /// 1e-7 deg of latitude, m.
    const M_PER_E7: f64 = 6_371_000.0 * core::f64::consts::PI / 180.0 * 1e-7;

    fn truth(dlat_e7: i32, alt_msl_m: f32) -> Truth {
        Truth {
            q: [1.0, 0.0, 0.0, 0.0],
            lat_e7: LAT + dlat_e7,
            lon_e7: LON,
            alt_msl_m,
            vel_ned_m_s: [0.0; 3],
            true_airspeed_m_s: 0.0,
        }
    }

    fn item(seq: u16, command: u16, frame: u8, x: i32, z: f32) -> MissionItem {
        MissionItem { seq, command, frame, x, y: LON, z, ..MissionItem::default() }
    }

    fn plan() -> Vec<MissionItem> {
        vec![
            item(0, cmd::NAV_WAYPOINT, 0, LAT, 488.0),
            item(1, cmd::NAV_VTOL_TAKEOFF, 3, LAT, 20.0),
            item(2, cmd::DO_CHANGE_SPEED, 2, 0, 0.0),
            item(3, cmd::NAV_WAYPOINT, 0, LAT + 1000, 530.0),
            item(4, cmd::NAV_VTOL_LAND, 3, LAT + 500, 0.0),
        ]
    }

    #[test]
    fn height_error_is_taken_at_each_item_reached_against_its_frame() {
        let mut s = MissionScore::default();
        let items = plan();
        s.truth(&truth(0, 500.0));
        s.reached(None, &items, &truth(0, 500.0));
        assert_eq!(s.max_alt_err_m, None);
        // The take-off's 20 m relative to home at 500 m AMSL.
        s.reached(Some(1), &items, &truth(0, 519.0));
        assert!((s.max_alt_err_m.unwrap() - 1.0).abs() < 1e-4);
        // A report repeated later does not count again.
        s.reached(Some(1), &items, &truth(0, 600.0));
        assert!((s.max_alt_err_m.unwrap() - 1.0).abs() < 1e-4);
        // A command item has no height; the AMSL waypoint's error is 2.5 m.
        s.reached(Some(2), &items, &truth(0, 700.0));
        s.reached(Some(3), &items, &truth(0, 532.5));
        assert!((s.max_alt_err_m.unwrap() - 2.5).abs() < 1e-4);
    }

    #[test]
    fn landing_error_is_measured_from_the_land_point_or_home() {
        let mut s = MissionScore::default();
        s.truth(&truth(0, 500.0));
        let items = plan();
        let e = s.landing_error_m(&items, &truth(510, 500.0)).unwrap();
        assert!((e - 10.0 * M_PER_E7).abs() < 1e-6, "{e}");
        let mut rtl = plan();
        rtl[4] = item(4, cmd::NAV_RETURN_TO_LAUNCH, 2, 0, 0.0);
        let e = s.landing_error_m(&rtl, &truth(-30, 500.0)).unwrap();
        assert!((e - 30.0 * M_PER_E7).abs() < 1e-6, "{e}");
        // Landing wherever it is has no point to miss; nor has a mission that does not land.
        let mut here = plan();
        here[4].x = 0;
        here[4].y = 0;
        assert_eq!(s.landing_error_m(&here, &truth(0, 500.0)), None);
        assert_eq!(s.landing_error_m(&items[..4], &truth(0, 500.0)), None);
    }
}
