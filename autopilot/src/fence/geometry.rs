//! Where the vehicle is against the stored fence zones: inside or outside each inclusion and
//! exclusion polygon and circle.
//!
//! The zones are read item by item from the stored fence list (never copied to RAM): a
//! polygon is tested edge by edge as its vertices arrive (crossing-number test with the
//! vehicle at the origin), keeping only its first and previous vertex. Positions are metres
//! north and east of the estimator origin ([`Origin::to_ne`]).

use crate::estimation::position::Origin;
use crate::math::f;
use crate::mavlink::consts::cmd;
use crate::mission::MissionSource;

/// The vehicle against the fence list's zones.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Zones {
    /// The list holds at least one polygon or circle.
    pub present: bool,
    /// Outside an inclusion zone or inside an exclusion zone (AC_Fence: every inclusion zone
    /// must hold the vehicle).
    pub breached: bool,
    /// The list's return point (lat, lon in 1e-7 deg).
    pub return_point: Option<(i32, i32)>,
}

/// One polygon while its vertices arrive, relative to the vehicle.
#[derive(Clone, Copy)]
struct Polygon {
    exclusion: bool,
    left: u8,
    first: [f32; 2],
    prev: [f32; 2],
    inside: bool,
}

impl Polygon {
    fn edge(&mut self, a: [f32; 2], b: [f32; 2]) {
        if crosses(a, b) {
            self.inside = !self.inside;
        }
    }
}

/// The edge a-b crosses the ray from the origin towards +east (crossing-number test).
fn crosses(a: [f32; 2], b: [f32; 2]) -> bool {
    if (a[0] > 0.0) == (b[0] > 0.0) {
        return false;
    }
    let t = -a[0] / (b[0] - a[0]);
    a[1] + t * (b[1] - a[1]) > 0.0
}

/// True when the point `p` (NE, m) is inside the polygon `vertices` (NE, m): for tests and
/// callers that hold a polygon in memory.
pub fn point_in_polygon(p: [f32; 2], vertices: &[[f32; 2]]) -> bool {
    let n = vertices.len();
    let rel = |v: [f32; 2]| [v[0] - p[0], v[1] - p[1]];
    (0..n).filter(|&i| crosses(rel(vertices[i]), rel(vertices[(i + 1) % n]))).count() % 2 == 1
}

/// Checks position `pos_ne_m` against every zone of `list` (`None`: no position, only the
/// return point and presence are found).
pub fn check(
    list: &mut dyn MissionSource,
    origin: Option<&Origin>,
    pos_ne_m: Option<[f32; 2]>,
) -> Zones {
    let mut z = Zones::default();
    let mut poly: Option<Polygon> = None;
    for seq in 0..list.count() {
        let Some(it) = list.item(seq) else { continue };
        if it.command == cmd::NAV_FENCE_RETURN_POINT {
            z.return_point = Some((it.x, it.y));
            continue;
        }
        let vertex = matches!(
            it.command,
            cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION | cmd::NAV_FENCE_POLYGON_VERTEX_EXCLUSION
        );
        let circle =
            matches!(it.command, cmd::NAV_FENCE_CIRCLE_INCLUSION | cmd::NAV_FENCE_CIRCLE_EXCLUSION);
        if !(vertex || circle) {
            continue;
        }
        z.present = true;
        let (Some(o), Some(pos)) = (origin, pos_ne_m) else { continue };
        let (n, e) = o.to_ne(it.x, it.y);
        let rel = [n - pos[0], e - pos[1]];
        if circle {
            poly = None;
            let exclusion = it.command == cmd::NAV_FENCE_CIRCLE_EXCLUSION;
            let d = f::sqrtf(rel[0] * rel[0] + rel[1] * rel[1]);
            z.breached |= if exclusion { d < it.param1 } else { d > it.param1 };
            continue;
        }
        let exclusion = it.command == cmd::NAV_FENCE_POLYGON_VERTEX_EXCLUSION;
        match &mut poly {
            Some(p) if p.left > 0 && p.exclusion == exclusion => {
                let prev = p.prev;
                p.edge(prev, rel);
                p.prev = rel;
                p.left -= 1;
            }
            _ => {
                // A new polygon (a cut-off one before it is dropped: validation refuses those).
                let count = it.param1 as u8;
                poly = Some(Polygon {
                    exclusion,
                    left: count.saturating_sub(1),
                    first: rel,
                    prev: rel,
                    inside: false,
                });
            }
        }
        if let Some(p) = &mut poly {
            if p.left == 0 {
                let (last, first) = (p.prev, p.first);
                p.edge(last, first);
                z.breached |= p.inside == p.exclusion;
                poly = None;
            }
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::mission_item::MissionItem;

    use crate::fence::test_list::{List, LAT0, LON0};

    fn origin() -> Origin {
        Origin::new(LAT0, LON0, 400.0)
    }

    /// An item at `n`, `e` metres from the origin.
    fn at(command: u16, param1: f32, n: f32, e: f32) -> MissionItem {
        let o = origin();
        let (n1, e1) = o.to_ne(LAT0 + 1_000_000, LON0 + 1_000_000);
        MissionItem {
            command,
            param1,
            x: LAT0 + (n / n1 * 1_000_000.0) as i32,
            y: LON0 + (e / e1 * 1_000_000.0) as i32,
            ..Default::default()
        }
    }

    /// A square of side 2 * `half` m centred on the origin.
    fn square(command: u16, half: f32) -> Vec<MissionItem> {
        [(-half, -half), (half, -half), (half, half), (-half, half)]
            .iter()
            .map(|&(n, e)| at(command, 4.0, n, e))
            .collect()
    }

    fn zones(items: Vec<MissionItem>, pos: [f32; 2]) -> Zones {
        check(&mut List(items), Some(&origin()), Some(pos))
    }

    #[test]
    fn point_in_polygon_concave_and_edges() {
        // An L shape: the notch at north-east is outside.
        let l = [[0.0, 0.0], [0.0, 20.0], [10.0, 20.0], [10.0, 10.0], [20.0, 10.0], [20.0, 0.0]];
        assert!(point_in_polygon([5.0, 5.0], &l));
        assert!(point_in_polygon([15.0, 5.0], &l));
        assert!(point_in_polygon([5.0, 15.0], &l));
        assert!(!point_in_polygon([15.0, 15.0], &l));
        assert!(!point_in_polygon([-1.0, 5.0], &l));
        assert!(!point_in_polygon([5.0, 25.0], &l));
        // On the ray through a vertex: counted once.
        let diamond = [[-10.0, 0.0], [0.0, 10.0], [10.0, 0.0], [0.0, -10.0]];
        assert!(point_in_polygon([0.0, 0.0], &diamond));
        assert!(!point_in_polygon([0.0, -11.0], &diamond));
    }

    #[test]
    fn inclusion_and_exclusion_polygons() {
        use cmd::*;
        let inc = square(NAV_FENCE_POLYGON_VERTEX_INCLUSION, 100.0);
        assert!(!zones(inc.clone(), [0.0, 0.0]).breached);
        assert!(!zones(inc.clone(), [0.0, 99.0]).breached);
        assert!(zones(inc.clone(), [0.0, 101.0]).breached);
        assert!(zones(inc.clone(), [-150.0, 0.0]).breached);
        let exc = square(NAV_FENCE_POLYGON_VERTEX_EXCLUSION, 20.0);
        assert!(zones(exc.clone(), [0.0, 0.0]).breached);
        assert!(!zones(exc.clone(), [0.0, 30.0]).breached);
        // Both: inside the big square but in the hole.
        let both: Vec<_> = inc.iter().chain(&exc).copied().collect();
        assert!(zones(both.clone(), [0.0, 0.0]).breached);
        assert!(!zones(both.clone(), [50.0, 50.0]).breached);
        assert!(zones(both, [50.0, 150.0]).breached);
        // Two inclusion zones: the vehicle must be in both (AC_Fence's default).
        let far: Vec<_> = square(NAV_FENCE_POLYGON_VERTEX_INCLUSION, 10.0)
            .into_iter()
            .map(|mut v| {
                v.x += 100_000;
                v
            })
            .collect();
        let two: Vec<_> = inc.iter().chain(&far).copied().collect();
        assert!(zones(two, [0.0, 0.0]).breached);
    }

    #[test]
    fn circles_return_point_and_no_position() {
        use cmd::*;
        let inc = vec![at(NAV_FENCE_CIRCLE_INCLUSION, 50.0, 10.0, 0.0)];
        assert!(!zones(inc.clone(), [0.0, 0.0]).breached);
        assert!(!zones(inc.clone(), [59.0, 0.0]).breached);
        assert!(zones(inc.clone(), [61.0, 0.0]).breached);
        let exc = vec![at(NAV_FENCE_CIRCLE_EXCLUSION, 20.0, 0.0, 30.0)];
        assert!(zones(exc.clone(), [0.0, 15.0]).breached);
        assert!(!zones(exc.clone(), [0.0, 0.0]).breached);
        assert!(!zones(exc.clone(), [0.0, 9.0]).breached);
        let mut list = vec![at(NAV_FENCE_RETURN_POINT, 0.0, 5.0, 5.0)];
        let rp = (list[0].x, list[0].y);
        list.extend(exc);
        let z = check(&mut List(list.clone()), Some(&origin()), None);
        assert_eq!(z, Zones { present: true, return_point: Some(rp), ..Default::default() });
        let only_return = check(&mut List(list[..1].to_vec()), Some(&origin()), Some([0.0; 2]));
        assert!(!only_return.present && !only_return.breached);
    }
}
