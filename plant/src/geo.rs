//! NED <-> geodetic conversion about a fixed origin on the WGS-84 ellipsoid.
//!
//! Local tangent-plane (flat-earth) mapping with the ellipsoid's meridian and prime-vertical
//! radii at the origin: sub-centimetre over the few kilometres a SITL flight covers.

use crate::config::GeoOrigin;

const WGS84_A_M: f64 = 6378137.0;
const WGS84_E2: f64 = 6.694379990141316e-3;

fn radii_m(lat_deg: f64) -> (f64, f64) {
    let s = lat_deg.to_radians().sin();
    let d = 1.0 - WGS84_E2 * s * s;
    let prime_vertical = WGS84_A_M / d.sqrt();
    let meridian = WGS84_A_M * (1.0 - WGS84_E2) / (d * d.sqrt());
    (meridian, prime_vertical)
}

/// (lat_deg, lon_deg, alt_msl_m) of a NED position.
pub fn ned_to_geodetic(origin: &GeoOrigin, ned_m: [f64; 3]) -> (f64, f64, f64) {
    LocalFrame::new(origin).to_geodetic(ned_m)
}

/// `ned_to_geodetic` with the origin's radii worked out once (the truth output converts
/// every step).
#[derive(Clone, Copy, Debug)]
pub struct LocalFrame {
    origin: GeoOrigin,
    north_radius_m: f64,
    east_radius_m: f64,
}

impl LocalFrame {
    pub fn new(origin: &GeoOrigin) -> LocalFrame {
        let (rm, rn) = radii_m(origin.lat_deg);
        let coslat = origin.lat_deg.to_radians().cos();
        LocalFrame {
            origin: *origin,
            north_radius_m: rm + origin.alt_msl_m,
            east_radius_m: (rn + origin.alt_msl_m) * coslat,
        }
    }

    /// (lat_deg, lon_deg, alt_msl_m) of a NED position.
    pub fn to_geodetic(&self, ned_m: [f64; 3]) -> (f64, f64, f64) {
        let o = &self.origin;
        let lat = o.lat_deg + (ned_m[0] / self.north_radius_m).to_degrees();
        let lon = o.lon_deg + (ned_m[1] / self.east_radius_m).to_degrees();
        (lat, lon, o.alt_msl_m - ned_m[2])
    }
}

/// NED position of a geodetic point.
pub fn geodetic_to_ned(origin: &GeoOrigin, lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> [f64; 3] {
    NedFrame::new(origin).to_ned(lat_deg, lon_deg, alt_msl_m)
}

/// `geodetic_to_ned` with the origin's radii and cosine worked out once, for a caller that
/// converts every step (the scenarios' estimator error); the same operations in the same
/// order, so the same bits.
#[derive(Clone, Copy, Debug)]
pub struct NedFrame {
    origin: GeoOrigin,
    north_radius_m: f64,
    prime_vertical_radius_m: f64,
    coslat: f64,
}

impl NedFrame {
    pub fn new(origin: &GeoOrigin) -> NedFrame {
        let (rm, rn) = radii_m(origin.lat_deg);
        NedFrame {
            origin: *origin,
            north_radius_m: rm + origin.alt_msl_m,
            prime_vertical_radius_m: rn + origin.alt_msl_m,
            coslat: origin.lat_deg.to_radians().cos(),
        }
    }

    /// NED position of a geodetic point.
    pub fn to_ned(&self, lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> [f64; 3] {
        let o = &self.origin;
        [
            (lat_deg - o.lat_deg).to_radians() * self.north_radius_m,
            (lon_deg - o.lon_deg).to_radians() * self.prime_vertical_radius_m * self.coslat,
            o.alt_msl_m - alt_msl_m,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_scale() {
        let o = GeoOrigin::default();
        let (lat, lon, alt) = ned_to_geodetic(&o, [1000.0, -500.0, -30.0]);
        let back = geodetic_to_ned(&o, lat, lon, alt);
        for (a, b) in back.iter().zip([1000.0, -500.0, -30.0]) {
            assert!((a - b).abs() < 1e-6);
        }
        // One degree of latitude is about 111.2 km at 47 deg N.
        let (lat1, _, _) = ned_to_geodetic(&o, [111_200.0, 0.0, 0.0]);
        assert!((lat1 - o.lat_deg - 1.0).abs() < 0.002);
        assert_eq!(alt, o.alt_msl_m + 30.0);
    }
}
