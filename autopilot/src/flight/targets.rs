//! The point, height and heading the modes steer to. Mode changes latch them where the
//! vehicle is; the modes' guidance (hover, fixed wing, AUTO, DO_REPOSITION) moves them.

use crate::estimation::NavEstimate;
#[cfg(feature = "qacro")]
use crate::math::{Quat, Vec3};

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Targets {
    /// Horizontal hold point (NE, m from the origin) and height (NED down, m).
    pub north_m: f32,
    pub east_m: f32,
    pub down_m: f32,
    /// Heading target, rad.
    pub yaw_rad: f32,
    /// True while the pilot's sticks drive velocity / climb (the hold is re-latched on
    /// release).
    pub stick_h: bool,
    pub stick_v: bool,
    /// QLOITER after a stick release: the braking velocity target (NE, m/s), ramped down to
    /// zero; the hold point is latched where the vehicle then stops (ArduCopter's AC_Loiter).
    pub brake_ne_m_s: Option<[f32; 2]>,
    /// CRUISE's locked ground course, rad (`None` while the roll stick is out of centre).
    pub course_rad: Option<f32>,
    /// Take-off height (NED down, m) while a take-off is in progress.
    pub takeoff_down_m: Option<f32>,
    /// TAKEOFF before its transition: the loiter centre (NE, m) and height (down, m) the
    /// vertical climb goes on to ([`super::takeoff`]); not moved by [`Targets::latch`].
    pub takeoff_loiter: Option<[f32; 3]>,
    /// QACRO's attitude target, moved by the shaped stick rates (body, rad/s), held with them
    /// centred.
    #[cfg(feature = "qacro")]
    pub acro_att: Quat,
    #[cfg(feature = "qacro")]
    pub acro_rate: Vec3,
}

impl Targets {
    /// Hold the current position, height and heading.
    pub fn latch(&mut self, e: &NavEstimate) {
        self.latch_horizontal(e);
        self.down_m = e.pos_ned_m.z;
        self.yaw_rad = e.euler_rad.z;
        self.stick_v = false;
        self.course_rad = None;
        #[cfg(feature = "qacro")]
        {
            self.acro_att = e.attitude;
            self.acro_rate = Vec3::ZERO;
        }
    }

    /// Hold the current horizontal position: the pilot's stick and any braking let go.
    pub fn latch_horizontal(&mut self, e: &NavEstimate) {
        self.north_m = e.pos_ned_m.x;
        self.east_m = e.pos_ned_m.y;
        self.stick_h = false;
        self.brake_ne_m_s = None;
    }
}
