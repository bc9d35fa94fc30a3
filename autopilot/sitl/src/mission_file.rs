//! Mission files people already have: QGroundControl `.plan` (JSON) and the `QGC WPL 110` text
//! format of MAVProxy and Mission Planner. Both parse to the stored form, `Vec<MissionItem>`
//! with item 0 = home, as ArduPilot numbers a mission.

use std::fmt;

use pacflyer_autopilot::mission_item::MissionItem;

/// `MAV_CMD_NAV_WAYPOINT`, the command of the home item.
const CMD_NAV_WAYPOINT: u16 = 16;
/// `MAV_CMD_DO_JUMP`: QGC stores its target as a `doJumpId`, the vehicle wants a sequence number.
const CMD_DO_JUMP: u16 = 177;

#[derive(Debug, Clone, PartialEq)]
pub enum MissionFileError {
    /// Not a `.plan` and no `QGC WPL 110` header.
    UnknownFormat,
    /// A line or item that does not parse; `at` is the 1-based line or item number.
    Syntax { at: usize, what: String },
    /// Only QGC "SimpleItem"s are supported (surveys etc. must be exported as waypoints).
    UnsupportedItem { at: usize, kind: String },
    /// The file holds no items besides home.
    Empty,
}

impl fmt::Display for MissionFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownFormat => f.write_str("not a QGC .plan file nor a 'QGC WPL 110' file"),
            Self::Syntax { at, what } => write!(f, "item/line {at}: {what}"),
            Self::UnsupportedItem { at, kind } => write!(
                f,
                "item {at}: unsupported item type {kind:?} (export complex items as waypoints)"
            ),
            Self::Empty => f.write_str("the mission has no items besides home"),
        }
    }
}

impl std::error::Error for MissionFileError {}

/// True for the global frames whose x/y are latitude/longitude (x 1e7 on the wire).
pub fn is_global_frame(frame: u8) -> bool {
    // MAV_FRAME_GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_INT, GLOBAL_RELATIVE_ALT_INT,
    // GLOBAL_TERRAIN_ALT, GLOBAL_TERRAIN_ALT_INT.
    matches!(frame, 0 | 3 | 5 | 6 | 10 | 11)
}

/// `MAV_FRAME_MISSION`: x/y are plain command parameters.
const FRAME_MISSION: u8 = 2;

/// An item from the seven parameters both formats list (param1-4, x/lat, y/lon, z/alt).
fn item_of(seq: u16, frame: u8, command: u16, params: &[f64; 7]) -> MissionItem {
    MissionItem {
        seq,
        frame,
        command,
        current: false,
        autocontinue: true,
        param1: params[0] as f32,
        param2: params[1] as f32,
        param3: params[2] as f32,
        param4: params[3] as f32,
        x: encode_xy(frame, params[4]),
        y: encode_xy(frame, params[5]),
        z: params[6] as f32,
    }
}

/// Encode param5/param6 as `MISSION_ITEM_INT` x/y for `frame`.
pub fn encode_xy(frame: u8, v: f64) -> i32 {
    if v.is_nan() {
        return 0;
    }
    let scaled = if is_global_frame(frame) {
        v * 1e7
    } else if frame == FRAME_MISSION {
        v
    } else {
        v * 1e4 // local frames: metres x 1e4
    };
    scaled.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

/// Inverse of [`encode_xy`].
pub fn decode_xy(frame: u8, v: i32) -> f64 {
    if is_global_frame(frame) {
        v as f64 * 1e-7
    } else if frame == FRAME_MISSION {
        v as f64
    } else {
        v as f64 * 1e-4
    }
}

/// Parse either format, told apart by content.
pub fn parse(text: &str) -> Result<Vec<MissionItem>, MissionFileError> {
    let t = text.trim_start();
    if t.starts_with('{') {
        parse_plan(text)
    } else if t.starts_with("QGC WPL 110") {
        parse_wpl(text)
    } else {
        Err(MissionFileError::UnknownFormat)
    }
}

/// `QGC WPL 110`: a header line, then per item
/// `seq current frame command p1 p2 p3 p4 x y z autocontinue` (tab or space separated).
pub fn parse_wpl(text: &str) -> Result<Vec<MissionItem>, MissionFileError> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l.trim() == "QGC WPL 110" => {}
        _ => return Err(MissionFileError::UnknownFormat),
    }
    let mut items = Vec::new();
    for (i, line) in lines {
        let at = i + 1; // 1-based line number in the file
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != 12 {
            return Err(syntax(at, format!("expected 12 fields, found {}", f.len())));
        }
        let num = |k: usize| -> Result<f64, MissionFileError> {
            f[k].parse::<f64>()
                .map_err(|_| syntax(at, format!("field {} {:?} is not a number", k + 1, f[k])))
        };
        let int = |k: usize, max: f64| -> Result<f64, MissionFileError> {
            let v = num(k)?;
            if v.fract() != 0.0 || v < 0.0 || v > max {
                return Err(syntax(
                    at,
                    format!("field {} {:?} is not an integer in 0..={max}", k + 1, f[k]),
                ));
            }
            Ok(v)
        };
        let frame = int(2, 255.0)? as u8;
        let seq = items.len() as u16;
        if int(0, 65535.0)? as u16 != seq {
            return Err(syntax(at, format!("sequence {} out of order (expected {seq})", f[0])));
        }
        let mut params = [0.0; 7];
        for (k, v) in params.iter_mut().enumerate() {
            *v = num(4 + k)?;
        }
        let mut item = item_of(seq, frame, int(3, 65535.0)? as u16, &params);
        item.current = int(1, 1.0)? == 1.0;
        item.autocontinue = int(11, 1.0)? == 1.0;
        items.push(item);
    }
    check_not_empty(items)
}

/// Write `QGC WPL 110` (what `wp save` in MAVProxy writes).
pub fn to_wpl(items: &[MissionItem]) -> String {
    let mut s = String::from("QGC WPL 110\n");
    for it in items {
        s.push_str(&format!(
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{:.7}\t{:.7}\t{}\t{}\n",
            it.seq,
            it.current as u8,
            it.frame,
            it.command,
            it.param1,
            it.param2,
            it.param3,
            it.param4,
            decode_xy(it.frame, it.x),
            decode_xy(it.frame, it.y),
            it.z,
            it.autocontinue as u8
        ));
    }
    s
}

/// QGroundControl `.plan`: `mission.plannedHomePosition` becomes item 0, each `SimpleItem`
/// one item; `DO_JUMP` targets given as `doJumpId` are rewritten to sequence numbers.
pub fn parse_plan(text: &str) -> Result<Vec<MissionItem>, MissionFileError> {
    use serde_json::Value;
    let v: Value = serde_json::from_str(text).map_err(|e| syntax(e.line(), e.to_string()))?;
    if v.get("fileType").and_then(Value::as_str) != Some("Plan") {
        return Err(MissionFileError::UnknownFormat);
    }
    let mission = v.get("mission").ok_or_else(|| syntax(0, "no \"mission\" object".into()))?;
    let home = mission
        .get("plannedHomePosition")
        .and_then(Value::as_array)
        .filter(|a| a.len() == 3)
        .ok_or_else(|| syntax(0, "no plannedHomePosition [lat, lon, alt]".into()))?;
    let hnum = |k: usize| {
        home[k].as_f64().ok_or_else(|| syntax(0, "plannedHomePosition is not numeric".into()))
    };
    let mut items = vec![MissionItem {
        seq: 0,
        frame: 0,
        command: CMD_NAV_WAYPOINT,
        current: false,
        autocontinue: true,
        x: encode_xy(0, hnum(0)?),
        y: encode_xy(0, hnum(1)?),
        z: hnum(2)? as f32,
        ..MissionItem::default()
    }];
    let list = mission
        .get("items")
        .and_then(Value::as_array)
        .ok_or_else(|| syntax(0, "mission.items is not a list".into()))?;
    let mut jump_ids = Vec::new();
    for (k, it) in list.iter().enumerate() {
        let at = k + 1;
        let kind = it.get("type").and_then(Value::as_str).unwrap_or("");
        if kind != "SimpleItem" {
            return Err(MissionFileError::UnsupportedItem { at, kind: kind.to_string() });
        }
        let get_u = |key: &str, max: u64| -> Result<u64, MissionFileError> {
            it.get(key)
                .and_then(Value::as_u64)
                .filter(|&x| x <= max)
                .ok_or_else(|| syntax(at, format!("{key} missing or not an integer in 0..={max}")))
        };
        let params = it
            .get("params")
            .and_then(Value::as_array)
            .filter(|p| p.len() == 7)
            .ok_or_else(|| syntax(at, "params is not a list of 7".into()))?;
        // QGC writes NaN ("use the vehicle's default") as null.
        let p = |i: usize| -> Result<f64, MissionFileError> {
            match &params[i] {
                Value::Null => Ok(f64::NAN),
                x => {
                    x.as_f64().ok_or_else(|| syntax(at, format!("param{} is not a number", i + 1)))
                }
            }
        };
        let frame = get_u("frame", 255)? as u8;
        jump_ids.push(it.get("doJumpId").and_then(Value::as_u64));
        let mut values = [0.0; 7];
        for (k, v) in values.iter_mut().enumerate() {
            *v = p(k)?;
        }
        let mut item = item_of(items.len() as u16, frame, get_u("command", 65535)? as u16, &values);
        item.autocontinue = it.get("autoContinue").and_then(Value::as_bool).unwrap_or(true);
        items.push(item);
    }
    for (k, it) in items.iter_mut().enumerate().skip(1) {
        if it.command == CMD_DO_JUMP {
            let target = it.param1 as u64;
            let seq = jump_ids
                .iter()
                .position(|id| *id == Some(target))
                .ok_or_else(|| syntax(k, format!("DO_JUMP to unknown doJumpId {target}")))?;
            it.param1 = (seq + 1) as f32;
        }
    }
    check_not_empty(items)
}

fn check_not_empty(items: Vec<MissionItem>) -> Result<Vec<MissionItem>, MissionFileError> {
    if items.len() < 2 {
        return Err(MissionFileError::Empty);
    }
    Ok(items)
}

fn syntax(at: usize, what: String) -> MissionFileError {
    MissionFileError::Syntax { at, what }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WPL: &str = "QGC WPL 110\n\
        0\t1\t0\t16\t0\t0\t0\t0\t47.3977419\t8.5455938\t488.0\t1\n\
        1 0 3 84 0 0 0 0 47.3977419 8.5455938 20 1\n\
        2\t0\t3\t16\t0\t5\t0\t0\t47.3987419\t8.5455938\t20\t1\n\
        3\t0\t3\t85\t0\t0\t0\t0\t47.3987419\t8.5455938\t0\t1\n";

    #[test]
    fn wpl_parses_and_round_trips() {
        let items = parse(WPL).unwrap();
        assert_eq!(items.len(), 4);
        assert_eq!(items[0].command, 16);
        assert!(items[0].current);
        assert_eq!(items[1].command, 84);
        assert_eq!(items[1].frame, 3);
        assert_eq!(items[2].x, 473_987_419);
        assert_eq!(items[2].y, 85_455_938);
        assert_eq!(items[2].param2, 5.0);
        assert_eq!(items[3].z, 0.0);
        assert_eq!(parse(&to_wpl(&items)).unwrap(), items);
    }

    #[test]
    fn wpl_rejects_bad_lines_with_the_line_number() {
        let bad = WPL.replace("2\t0\t3\t16", "2\t0\t3\tX");
        assert!(matches!(parse(&bad), Err(MissionFileError::Syntax { at: 4, .. })));
        let short = "QGC WPL 110\n0 1 0 16 0 0 0\n";
        assert!(matches!(parse(short), Err(MissionFileError::Syntax { at: 2, .. })));
        let gap = WPL.replace("\n3\t0", "\n7\t0");
        assert!(matches!(parse(&gap), Err(MissionFileError::Syntax { at: 5, .. })));
        assert_eq!(parse("QGC WPL 110\n0 1 0 16 0 0 0 0 1 2 3 1\n"), Err(MissionFileError::Empty));
        assert_eq!(parse("hello"), Err(MissionFileError::UnknownFormat));
    }

    const PLAN: &str = r#"{
      "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
      "geoFence": {"circles": [], "polygons": [], "version": 2},
      "rallyPoints": {"points": [], "version": 2},
      "mission": {
        "cruiseSpeed": 15, "firmwareType": 3, "hoverSpeed": 5, "vehicleType": 20, "version": 2,
        "plannedHomePosition": [47.3977419, 8.5455938, 488],
        "items": [
          {"autoContinue": true, "command": 84, "doJumpId": 1, "frame": 3,
           "params": [0, 0, 0, null, 47.3977419, 8.5455938, 20], "type": "SimpleItem"},
          {"autoContinue": true, "command": 16, "doJumpId": 2, "frame": 3,
           "params": [0, 0, 0, null, 47.3987419, 8.5465938, 25], "type": "SimpleItem"},
          {"autoContinue": true, "command": 177, "doJumpId": 3, "frame": 2,
           "params": [2, 1, 0, 0, 0, 0, 0], "type": "SimpleItem"},
          {"autoContinue": true, "command": 85, "doJumpId": 4, "frame": 3,
           "params": [0, 0, 0, null, 47.3977419, 8.5455938, 0], "type": "SimpleItem"}
        ]
      }
    }"#;

    #[test]
    fn plan_parses_with_home_first_and_jump_targets_as_seq() {
        let items = parse(PLAN).unwrap();
        assert_eq!(items.len(), 5);
        assert_eq!((items[0].command, items[0].frame, items[0].z), (16, 0, 488.0));
        assert_eq!(items[0].x, 473_977_419);
        assert_eq!(items[1].command, 84);
        assert!(items[1].param4.is_nan(), "null is NaN");
        assert_eq!(items[2].y, 85_465_938);
        assert_eq!(items[3].command, 177);
        assert_eq!(items[3].param1, 2.0, "doJumpId 2 is seq 2");
        assert_eq!(items[3].param2, 1.0);
        assert_eq!(items.iter().map(|i| i.seq).collect::<Vec<_>>(), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn plan_rejects_complex_items_and_garbage() {
        let survey = PLAN.replacen("\"type\": \"SimpleItem\"", "\"type\": \"ComplexItem\"", 1);
        assert!(matches!(parse(&survey), Err(MissionFileError::UnsupportedItem { at: 1, .. })));
        assert!(matches!(parse("{ not json"), Err(MissionFileError::Syntax { .. })));
        assert_eq!(parse("{\"fileType\": \"Fence\"}"), Err(MissionFileError::UnknownFormat));
        let bad_jump = PLAN.replace("[2, 1, 0, 0, 0, 0, 0]", "[9, 1, 0, 0, 0, 0, 0]");
        assert!(matches!(parse(&bad_jump), Err(MissionFileError::Syntax { at: 3, .. })));
    }

    #[test]
    fn the_shipped_example_missions_parse() {
        let files = [
            include_str!("../../../gcs-scripts/missions/hover-box.plan"),
            include_str!("../../../gcs-scripts/missions/hover-box.waypoints"),
            include_str!("../../../gcs-scripts/missions/hover-10s.plan"),
            include_str!("../../../gcs-scripts/missions/hover-5min.plan"),
        ];
        let parsed: Vec<_> = files.iter().map(|f| parse(f).unwrap()).collect();
        // The .plan and the WPL file of the box are the same mission.
        let (plan, wpl) = (&parsed[0], &parsed[1]);
        assert_eq!(plan.len(), 8);
        for (a, b) in plan.iter().zip(wpl.iter()).skip(1) {
            assert_eq!((a.command, a.frame, a.x, a.y, a.z), (b.command, b.frame, b.x, b.y, b.z));
        }
        // Home, DO_VTOL_TRANSITION to MC (the items fly in hover), take-off, loiter.
        assert_eq!((parsed[3][1].command, parsed[3][1].param1), (3000, 3.0), "VTOL mode");
        assert_eq!(parsed[3][3].command, 19, "loiter time");
        assert_eq!(parsed[3][3].param1, 300.0, "5 minutes");
    }
}
