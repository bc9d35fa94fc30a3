//! Rally points: where RTL and QRTL go instead of home (ArduPlane's AP_Rally rules). The
//! nearest stored rally point is taken unless home is the better choice:
//! - no rally point is stored;
//! - RALLY_LIMIT_KM > 0, every rally point is farther than that, and home is nearer;
//! - RALLY_INCL_HOME = 1 and home is nearer than the nearest rally point.
//!
//! The list is read item by item from storage; positions are north/east metres of the
//! estimator origin.

use crate::estimation::position::Origin;
use crate::math::f;
use crate::mavlink::consts::frame;
use crate::mission::MissionSource;
use crate::params::{ParamId as P, Params};

/// An RTL destination other than home.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RallyPoint {
    pub north_m: f32,
    pub east_m: f32,
    /// Height above home to return at, m.
    pub alt_rel_m: f32,
}

/// The rally point RTL should fly to from `pos_ne_m`, `None` for home. `home`: its NE
/// position and altitude AMSL (for rally points given in an AMSL frame).
pub fn best(
    list: &mut dyn MissionSource,
    origin: &Origin,
    pos_ne_m: [f32; 2],
    home: ([f32; 2], f32),
    p: &Params,
) -> Option<RallyPoint> {
    let dist = |n: f32, e: f32| {
        let (dn, de) = (n - pos_ne_m[0], e - pos_ne_m[1]);
        f::sqrtf(dn * dn + de * de)
    };
    let mut nearest: Option<(f32, RallyPoint)> = None;
    for seq in 0..list.count() {
        let Some(it) = list.item(seq) else { continue };
        let (n, e) = origin.to_ne(it.x, it.y);
        let relative =
            matches!(it.frame, frame::GLOBAL_RELATIVE_ALT | frame::GLOBAL_RELATIVE_ALT_INT);
        let alt_rel_m = if relative { it.z } else { it.z - home.1 };
        let d = dist(n, e);
        if nearest.is_none_or(|(best, _)| d < best) {
            nearest = Some((d, RallyPoint { north_m: n, east_m: e, alt_rel_m }));
        }
    }
    let (d, rp) = nearest?;
    let home_d = dist(home.0[0], home.0[1]);
    let limit_m = p.get(P::RALLY_LIMIT_KM) * 1000.0;
    if limit_m > 0.0 && d > limit_m && home_d < d {
        return None;
    }
    if p.get(P::RALLY_INCL_HOME) != 0.0 && home_d < d {
        return None;
    }
    Some(rp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::mission_item::MissionItem;

    use crate::fence::test_list::{List, LAT0, LON0};

    /// A rally point `n` metres north of the origin.
    fn north(n: f32, z: f32, frame: u8) -> MissionItem {
        let per_e7 = Origin::new(LAT0, LON0, 400.0).to_ne(LAT0 + 10_000_000, LON0).0 / 1e7;
        MissionItem { x: LAT0 + (n / per_e7) as i32, y: LON0, z, frame, ..Default::default() }
    }

    fn pick(list: Vec<MissionItem>, pos: [f32; 2], p: &Params) -> Option<RallyPoint> {
        let o = Origin::new(LAT0, LON0, 400.0);
        best(&mut List(list), &o, pos, ([0.0, 0.0], 400.0), p)
    }

    #[test]
    fn nearest_rally_point_or_home_by_the_arduplane_rules() {
        let mut p = Params::defaults();
        let rel = frame::GLOBAL_RELATIVE_ALT_INT;
        let list = vec![north(1000.0, 60.0, rel), north(3000.0, 480.0, frame::GLOBAL_INT)];
        // Nearest of the two; AMSL altitudes become heights above home.
        let a = pick(list.clone(), [1200.0, 0.0], &p).unwrap();
        assert!((a.north_m - 1000.0).abs() < 1.0 && a.alt_rel_m == 60.0, "{a:?}");
        let b = pick(list.clone(), [2600.0, 0.0], &p).unwrap();
        assert!((b.north_m - 3000.0).abs() < 1.0 && b.alt_rel_m == 80.0, "{b:?}");
        // Home nearer than the nearest rally point: still the rally point (RALLY_INCL_HOME 0,
        // ArduPlane's default) ...
        assert!(pick(list.clone(), [300.0, 0.0], &p).is_some());
        // ... unless home is included.
        p.set(P::RALLY_INCL_HOME, 1.0).unwrap();
        assert_eq!(pick(list.clone(), [300.0, 0.0], &p), None);
        assert!(pick(list.clone(), [900.0, 0.0], &p).is_some());
        p.set(P::RALLY_INCL_HOME, 0.0).unwrap();
        // Every rally point beyond RALLY_LIMIT_KM: home if it is nearer.
        p.set(P::RALLY_LIMIT_KM, 0.5).unwrap();
        assert_eq!(pick(list.clone(), [0.0, -800.0], &p), None);
        // ... but not if home is farther still.
        assert!(pick(list.clone(), [1000.0, 700.0], &p).is_some());
        p.set(P::RALLY_LIMIT_KM, 0.0).unwrap();
        assert!(pick(list.clone(), [0.0, -8000.0], &p).is_some(), "no limit");
        // No rally points: home.
        assert_eq!(pick(Vec::new(), [0.0, 0.0], &p), None);
    }
}
