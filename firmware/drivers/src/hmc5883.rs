//! HMC5883L compass samples: the six data bytes to a body-frame field in gauss.
//!
//! The data registers run X, Z, Y (not X, Y, Z), big-endian; -4096 marks an overflow. The part
//! is mounted as ArduPilot's APM2 driver maps it: body x = -X, body y = Y, body z = -Z.

use pacflyer_autopilot::sensors::MagSample;

/// TWI address (7 bit).
pub const ADDRESS: u8 = 0x1E;

pub mod reg {
    pub const CONFIG_A: u8 = 0x00;
    pub const CONFIG_B: u8 = 0x01;
    pub const MODE: u8 = 0x02;
    pub const DATA_X_MSB: u8 = 0x03;
    pub const ID_A: u8 = 0x0A;
}

/// Identification registers A, B, C.
pub const ID: [u8; 3] = *b"H43";
/// CONFIG_A: 8-sample average, 75 Hz output, normal measurement.
pub const CONFIG_A: u8 = 0x78;
/// CONFIG_B: gain for +-1.3 Ga, 1090 LSB/Ga.
pub const CONFIG_B: u8 = 0x20;
/// MODE: continuous measurement.
pub const MODE_CONTINUOUS: u8 = 0x00;
pub const LSB_PER_GAUSS: f32 = 1090.0;
/// The value a data register holds when its axis overflowed.
pub const OVERFLOW: i16 = -4096;

/// The field from the six bytes read from DATA_X_MSB on; `None` on an overflowed axis.
pub fn sample(d: &[u8; 6]) -> Option<MagSample> {
    let x = i16::from_be_bytes([d[0], d[1]]);
    let z = i16::from_be_bytes([d[2], d[3]]);
    let y = i16::from_be_bytes([d[4], d[5]]);
    if [x, y, z].contains(&OVERFLOW) {
        return None;
    }
    let s = 1.0 / LSB_PER_GAUSS;
    Some(MagSample { field_gauss: [-f32::from(x) * s, f32::from(y) * s, -f32::from(z) * s] })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registers_are_x_z_y_and_map_to_the_body() {
        // X = 545 (0.5 G), Z = -1090 (-1 G), Y = 109 (0.1 G).
        let d = [0x02, 0x21, 0xFB, 0xBE, 0x00, 0x6D];
        let m = sample(&d).unwrap().field_gauss;
        assert!((m[0] + 0.5).abs() < 1e-6, "{m:?}");
        assert!((m[1] - 0.1).abs() < 1e-6, "{m:?}");
        assert!((m[2] - 1.0).abs() < 1e-6, "{m:?}");
    }

    #[test]
    fn an_overflowed_axis_drops_the_sample() {
        let [hi, lo] = OVERFLOW.to_be_bytes();
        assert_eq!(sample(&[0, 1, 0, 1, hi, lo]), None);
    }
}
