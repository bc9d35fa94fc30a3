//! `--truth-log FILE`: the ground truth and the applied commands of every step as CSV.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use crate::TruthState;

/// Column names, units in the names.
pub const HEADER: &str =
    "time_s,n_m,e_m,d_m,vn_m_s,ve_m_s,vd_m_s,qw,qx,qy,qz,roll_rad,pitch_rad,yaw_rad,\
p_rad_s,q_rad_s,r_rad_s,lat_deg,lon_deg,alt_msl_m,airspeed_m_s,alpha_rad,on_ground,\
rpm_fr,rpm_fl,rpm_rear,thrust_fr_n,thrust_fl_n,thrust_rear_n,front_tilt_rad,rear_tilt_rad,\
battery_v,battery_remaining,cmd0,cmd1,cmd2,cmd3,cmd4,cmd5,cmd6,cmd7";

pub struct TruthLog<W: Write> {
    out: W,
}

impl TruthLog<BufWriter<File>> {
    pub fn create(path: &Path) -> io::Result<Self> {
        TruthLog::new(BufWriter::new(File::create(path)?))
    }
}

impl<W: Write> TruthLog<W> {
    pub fn new(mut out: W) -> io::Result<Self> {
        writeln!(out, "{HEADER}")?;
        Ok(TruthLog { out })
    }

    /// One row: the state after the step that `controls` drove.
    pub fn row(&mut self, t: &TruthState, controls: &[f32; 8]) -> io::Result<()> {
        let w = &mut self.out;
        write!(w, "{:.6}", t.time_us as f64 * 1e-6)?;
        let groups: [&[f64]; 5] = [
            &t.position_ned_m,
            &t.velocity_ned_m_s,
            &t.attitude_quat,
            &t.euler_rad,
            &t.rates_body_rad_s,
        ];
        for v in groups.iter().flat_map(|g| g.iter()) {
            write!(w, ",{v:.6}")?;
        }
        write!(w, ",{:.8},{:.8},{:.3}", t.lat_deg, t.lon_deg, t.alt_msl_m)?;
        write!(w, ",{:.4},{:.5},{}", t.airspeed_m_s, t.alpha_rad, u8::from(t.on_ground))?;
        for v in t.motor_rpm.iter().chain(&t.thrust_n) {
            write!(w, ",{v:.3}")?;
        }
        write!(
            w,
            ",{:.5},{:.5},{:.4},{:.5}",
            t.front_tilt_rad, t.rear_tilt_rad, t.battery_voltage_v, t.battery_remaining
        )?;
        for c in controls {
            write!(w, ",{c:.5}")?;
        }
        writeln!(w)
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_have_as_many_fields_as_the_header() {
        let mut log = TruthLog::new(Vec::new()).unwrap();
        let t = TruthState { time_us: 1_250_000, on_ground: true, ..Default::default() };
        log.row(&t, &[0.5; 8]).unwrap();
        let text = String::from_utf8(log.into_inner()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        let n = lines[0].split(',').count();
        assert_eq!(n, 41);
        assert_eq!(lines[1].split(',').count(), n);
        assert!(lines[1].starts_with("1.250000,"));
    }
}
