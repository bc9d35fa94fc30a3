//! The airframe description: every number the plant uses, loaded from TOML.
//!
//! The default file `airframes/pacflyer.toml` carries a `# source:` comment on every value
//! (thesis section, docs/airframe.md, or *assumed*). Field names carry their units.

use serde::{Deserialize, Serialize};

/// Mass, centre of gravity and inertia (thesis eq. 3.1.8).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MassProperties {
    pub mass_kg: f64,
    /// Extra mass of the landing gear (the thesis mass excludes it).
    pub gear_mass_kg: f64,
    /// Centre of gravity in the body frame, from the body origin (wing quarter chord).
    pub cog_m: [f64; 3],
    pub ixx_kg_m2: f64,
    pub iyy_kg_m2: f64,
    pub izz_kg_m2: f64,
    pub ixz_kg_m2: f64,
}

impl MassProperties {
    /// Total flying mass.
    pub fn total_kg(&self) -> f64 {
        self.mass_kg + self.gear_mass_kg
    }
}

/// Rotor placement about the CoG (docs/airframe.md "Hover geometry").
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Geometry {
    /// Front rotors' longitudinal arm ahead of the CoG.
    pub l_f_m: f64,
    /// Rear rotor's arm behind the CoG.
    pub l_b_m: f64,
    /// Lateral arm of each front rotor.
    pub l_s_m: f64,
    /// Height of the rotor hubs below the CoG (positive down).
    pub rotor_dz_m: f64,
    pub hover_share_front: f64,
    pub hover_share_rear: f64,
}

/// Spin sense seen from above (rotors up).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Rotation {
    Cw,
    Ccw,
}

/// One motor + propeller assembly (thesis eq. 3.1.3, tables B.1/B.2, 3.2).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PropulsionParams {
    pub kv_rpm_v: f64,
    pub ri_ohm: f64,
    pub i0_a: f64,
    /// Static thrust coefficient at `reference_density_kg_m3`: T = b w^2 (w in rad/s).
    pub b_n_s2: f64,
    /// Air density of the bench test that gave `b_n_s2` (thrust and torque scale with rho).
    pub reference_density_kg_m3: f64,
    /// Propeller diameter.
    pub diameter_m: f64,
    /// Static figure of merit: ideal power T^1.5 / sqrt(2 rho A) over shaft power in hover.
    pub figure_of_merit: f64,
    /// Induced power over the momentum-theory ideal, kappa (tip losses, non-uniform inflow).
    pub induced_power_factor: f64,
    /// In-plane (H) force per unit thrust and advance ratio: H = k_h T mu, mu = V_inplane / (w R).
    pub h_force_coefficient: f64,
    pub inertia_kg_m2: f64,
    /// Speed cap enforced by the ESC (thesis table 3.2 saturation).
    pub max_rpm: f64,
    /// Axial inflow speed per revolution at which thrust vanishes.
    pub zero_thrust_advance_m: f64,
    /// Spin sense of this assembly (for the front pair: the front-right rotor's).
    pub rotation: Rotation,
}

impl PropulsionParams {
    /// Disc area pi D^2 / 4.
    pub fn disc_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.diameter_m * self.diameter_m / 4.0
    }

    /// Static drag-torque coefficient d (tau = d w^2) at the reference density, from the figure
    /// of merit: shaft power d w^3 = (b w^2)^1.5 / (FM sqrt(2 rho A)), so
    /// d = b^1.5 / (FM sqrt(2 rho A)).
    pub fn static_torque_coefficient_nm_s2(&self) -> f64 {
        let ideal = (2.0 * self.reference_density_kg_m3 * self.disc_area_m2()).sqrt();
        self.b_n_s2.powf(1.5) / (self.figure_of_merit * ideal)
    }

    /// Static drag torque per thrust d/b (thesis eq. 3.2.2's k_front / k_rear), in metres. It
    /// does not depend on the density: thrust and torque both scale with rho.
    pub fn k_drag_m(&self) -> f64 {
        self.static_torque_coefficient_nm_s2() / self.b_n_s2
    }
}

/// Electronic speed controller.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EscParams {
    /// Applied voltage U_a = cmd^exponent * V_batt * U_cap / calibration_voltage (see `motor`).
    pub throttle_exponent: f64,
    /// Pack voltage at which full command gives the saturation speed.
    pub calibration_voltage_v: f64,
}

/// LiPo pack.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BatteryParams {
    pub cells: u32,
    pub capacity_mah: f64,
    pub cell_full_v: f64,
    pub cell_nominal_v: f64,
    pub cell_empty_v: f64,
    pub internal_resistance_ohm: f64,
    pub initial_charge: f64,
}

impl BatteryParams {
    /// Nominal pack voltage (cells x nominal cell voltage), 14.8 V for the 4S pack.
    pub fn nominal_v(&self) -> f64 {
        self.cells as f64 * self.cell_nominal_v
    }

    /// Full pack voltage, 16.8 V for the 4S pack.
    pub fn full_v(&self) -> f64 {
        self.cells as f64 * self.cell_full_v
    }
}

/// A servo: piecewise-linear command -> angle through (cmd_min, deg_at_min), (0, 0) and
/// (cmd_max, deg_at_max); slew limited.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ServoParams {
    pub cmd_min: f64,
    pub cmd_max: f64,
    pub deg_at_min: f64,
    pub deg_at_max: f64,
    pub rate_deg_s: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Servos {
    pub rear_tilt: ServoParams,
    pub front_tilt: ServoParams,
    pub aileron: ServoParams,
    pub elevator: ServoParams,
    pub rudder: ServoParams,
}

/// Main wing (strip model, full angle-of-attack range).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct WingParams {
    pub span_m: f64,
    pub chord_m: f64,
    pub strips_per_side: usize,
    pub dihedral_deg: f64,
    pub incidence_deg: f64,
    pub cl0: f64,
    pub cm0: f64,
    pub cd0: f64,
    pub oswald: f64,
    pub alpha_stall_deg: f64,
    pub stall_blend_per_rad: f64,
    pub cd90: f64,
    pub aileron_chord_fraction: f64,
    pub aileron_span_start: f64,
    pub flap_effectiveness: f64,
}

impl WingParams {
    pub fn area_m2(&self) -> f64 {
        self.span_m * self.chord_m
    }
    pub fn aspect_ratio(&self) -> f64 {
        self.span_m / self.chord_m
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct HTailParams {
    pub area_m2: f64,
    pub aspect_ratio: f64,
    pub arm_m: f64,
    pub dz_m: f64,
    pub incidence_deg: f64,
    pub cd0: f64,
    pub cd90: f64,
    pub alpha_stall_deg: f64,
    pub elevator_effectiveness: f64,
    /// Downwash angle at the tail per unit wing CL (rad).
    pub downwash_per_cl: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct VTailParams {
    pub area_m2: f64,
    pub aspect_ratio: f64,
    pub arm_m: f64,
    pub dz_m: f64,
    pub cd0: f64,
    pub cd90: f64,
    pub alpha_stall_deg: f64,
    pub rudder_effectiveness: f64,
}

/// Parasitic drag of everything that is not wing or tail, per body axis.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FuselageParams {
    pub drag_area_x_m2: f64,
    pub drag_area_y_m2: f64,
    pub drag_area_z_m2: f64,
}

/// Landing gear: spring-damper contacts with Coulomb friction.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GroundParams {
    pub contacts_m: Vec<[f64; 3]>,
    pub stiffness_n_m: f64,
    pub damping_n_s_m: f64,
    pub friction: f64,
    pub friction_slip_m_s: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SensorParams {
    pub imu_gyro_noise_deg_s: f64,
    pub imu_gyro_bias_deg_s: f64,
    pub imu_accel_noise_ug_rthz: f64,
    pub imu_accel_bandwidth_hz: f64,
    pub imu_accel_bias_m_s2: f64,
    pub baro_rate_hz: f64,
    pub baro_noise_m: f64,
    pub mag_rate_hz: f64,
    pub mag_noise_gauss: f64,
    pub mag_field_ned_gauss: [f64; 3],
    pub airspeed_rate_hz: f64,
    pub airspeed_noise_pa: f64,
    pub airspeed_offset_pa: f64,
    pub gps_rate_hz: f64,
    pub gps_latency_s: f64,
    pub gps_horizontal_sigma_m: f64,
    pub gps_vertical_sigma_m: f64,
    pub gps_error_time_constant_s: f64,
    pub gps_velocity_sigma_m_s: f64,
    pub gps_satellites: u8,
    /// Scale of the rotor vibration in the IMU (`vibration`): 1 the stated amplitudes, 0 off
    /// (also when a file leaves the vibration fields out).
    #[serde(default)]
    pub vibration_scale: f64,
    /// Once-per-revolution accelerometer vibration of one rotor at its top speed (in the disc
    /// plane; it grows with the speed squared).
    #[serde(default)]
    pub vibration_1p_m_s2: f64,
    /// Blade-pass accelerometer vibration of one rotor at its top speed (along its axis).
    #[serde(default)]
    pub vibration_blade_pass_m_s2: f64,
    /// Gyro vibration per unit accelerometer vibration (rad/s per m/s^2, i.e. seconds).
    #[serde(default)]
    pub vibration_gyro_per_accel_s: f64,
    /// Blades per propeller (the blade-pass tone is this many times the shaft frequency).
    #[serde(default)]
    pub vibration_blades: u32,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EnvironmentParams {
    pub gravity_m_s2: f64,
    pub sea_level_pressure_pa: f64,
    pub sea_level_temperature_k: f64,
    pub lapse_rate_k_m: f64,
    pub air_density_scale: f64,
}

/// Which rotors' slipstreams blow over the lifting surfaces (`prop_wash`).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct PropWashParams {
    /// The front rotors' slipstream over the wing and tail strips it reaches.
    pub front: bool,
    /// The rear rotor's slipstream over the tail.
    pub rear: bool,
}

/// The whole airframe.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Airframe {
    pub name: String,
    pub mass: MassProperties,
    pub geometry: Geometry,
    pub front_propulsion: PropulsionParams,
    pub rear_propulsion: PropulsionParams,
    pub esc: EscParams,
    pub battery: BatteryParams,
    pub servos: Servos,
    pub wing: WingParams,
    pub htail: HTailParams,
    pub vtail: VTailParams,
    pub fuselage: FuselageParams,
    pub ground: GroundParams,
    pub sensors: SensorParams,
    pub environment: EnvironmentParams,
    /// Absent: no prop wash.
    #[serde(default)]
    pub prop_wash: PropWashParams,
}

/// The PacFlyer airframe file, compiled in.
pub const PACFLYER_TOML: &str = include_str!("../airframes/pacflyer.toml");

impl Airframe {
    /// The default PacFlyer airframe (parsed once per process: campaigns and tests build
    /// thousands of simulations, and the parse costs as much as a few thousand physics steps).
    pub fn pacflyer() -> Airframe {
        static PARSED: std::sync::OnceLock<Airframe> = std::sync::OnceLock::new();
        PARSED
            .get_or_init(|| {
                Self::from_toml_str(PACFLYER_TOML).expect("built-in airframes/pacflyer.toml parses")
            })
            .clone()
    }

    /// Parse an airframe from TOML text, then check it for values the physics cannot use.
    pub fn from_toml_str(text: &str) -> Result<Airframe, String> {
        let af: Airframe = toml::from_str(text).map_err(|e| format!("airframe TOML: {e}"))?;
        af.validate()?;
        Ok(af)
    }

    /// Read and parse an airframe file.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Airframe, String> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("reading airframe {}: {e}", path.display()))?;
        Self::from_toml_str(&text)
    }

    fn validate(&self) -> Result<(), String> {
        let positive = [
            ("mass.mass_kg", self.mass.mass_kg),
            ("mass.ixx_kg_m2", self.mass.ixx_kg_m2),
            ("mass.iyy_kg_m2", self.mass.iyy_kg_m2),
            ("mass.izz_kg_m2", self.mass.izz_kg_m2),
            ("front_propulsion.kv_rpm_v", self.front_propulsion.kv_rpm_v),
            ("front_propulsion.ri_ohm", self.front_propulsion.ri_ohm),
            ("front_propulsion.inertia_kg_m2", self.front_propulsion.inertia_kg_m2),
            ("rear_propulsion.kv_rpm_v", self.rear_propulsion.kv_rpm_v),
            ("rear_propulsion.ri_ohm", self.rear_propulsion.ri_ohm),
            ("rear_propulsion.inertia_kg_m2", self.rear_propulsion.inertia_kg_m2),
            ("battery.capacity_mah", self.battery.capacity_mah),
            ("esc.calibration_voltage_v", self.esc.calibration_voltage_v),
            ("wing.span_m", self.wing.span_m),
            ("wing.chord_m", self.wing.chord_m),
            ("ground.stiffness_n_m", self.ground.stiffness_n_m),
            ("sensors.gps_rate_hz", self.sensors.gps_rate_hz),
            ("sensors.baro_rate_hz", self.sensors.baro_rate_hz),
            ("sensors.mag_rate_hz", self.sensors.mag_rate_hz),
            ("sensors.airspeed_rate_hz", self.sensors.airspeed_rate_hz),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("airframe: {name} must be positive, got {v}"));
            }
        }
        let m = &self.mass;
        if m.ixx_kg_m2 * m.izz_kg_m2 <= m.ixz_kg_m2 * m.ixz_kg_m2 {
            return Err("airframe: inertia tensor is not positive definite".into());
        }
        if !(1..=crate::aero::MAX_STRIPS_PER_SIDE).contains(&self.wing.strips_per_side) {
            return Err(format!(
                "airframe: wing.strips_per_side must be 1 to {}",
                crate::aero::MAX_STRIPS_PER_SIDE
            ));
        }
        if self.ground.contacts_m.is_empty() {
            return Err("airframe: ground.contacts_m needs at least one contact".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pacflyer_parses_and_matches_thesis_mass() {
        let af = Airframe::pacflyer();
        assert_eq!(af.mass.mass_kg, 5.035);
        assert_eq!(af.mass.ixz_kg_m2, 0.006);
        assert!(af.ground.contacts_m.len() >= 3);
    }

    #[test]
    fn every_number_in_the_file_has_a_source() {
        for (i, line) in PACFLYER_TOML.lines().enumerate() {
            let code = line.split('#').next().unwrap_or("");
            if code.contains('=') && code.chars().any(|c| c.is_ascii_digit()) {
                assert!(line.contains("# source:"), "line {} has no source: {line}", i + 1);
            }
        }
    }

    /// Every aerodynamic number (wing, tails, fuselage) names the thesis, a derivation or a
    /// reference, or says it is assumed and why: an "assumed" with at least a clause of reason.
    #[test]
    fn every_assumed_aerodynamic_number_says_why() {
        let mut section = "";
        for (i, line) in PACFLYER_TOML.lines().enumerate() {
            let t = line.trim();
            if t.starts_with('[') {
                section = t;
                continue;
            }
            let aero = ["[wing]", "[htail]", "[vtail]", "[fuselage]"].contains(&section);
            let code = line.split('#').next().unwrap_or("");
            if !aero || !code.contains('=') {
                continue;
            }
            let source = line.split("# source:").nth(1).unwrap_or("").trim();
            let ok = match source.split_once("assumed") {
                Some((_, why)) => why.split_whitespace().count() >= 5,
                None => ["thesis", "derived", "Hoerner"].iter().any(|s| source.contains(s)),
            };
            assert!(ok, "line {} ({section}): an assumed number without its reason: {line}", i + 1);
        }
    }

    #[test]
    fn bad_values_are_rejected() {
        let text = PACFLYER_TOML.replace("mass_kg = 5.035", "mass_kg = -1.0");
        assert!(Airframe::from_toml_str(&text).is_err());
        assert!(Airframe::from_toml_str("name = 3").is_err());
    }
}
