//! The MAVLink parameter protocol.
//!
//! - PARAM_REQUEST_LIST streams every PARAM_VALUE on the asking link, paced
//!   (`link::PARAM_INTERVAL_US`), interleaved with replies and streams.
//! - PARAM_REQUEST_READ by index (`param_index >= 0`) or by name; an unknown one gets no answer
//!   (as ArduPilot; the client times out).
//! - PARAM_SET is bounds-checked by the table; the answer is a PARAM_VALUE on every link with
//!   the value now in force, i.e. the unchanged old value when the set was rejected, plus a
//!   STATUSTEXT saying why. Accepted values are persisted by the host (`Params::save_one`).
//!
//! Names are compared exactly (MAVLink: at most 16 characters, NUL-padded when shorter).

use crate::mavlink::consts::severity;
use crate::mavlink::messages::{PARAM_REQUEST_READ_DATA, PARAM_SET_DATA};
use crate::params::{self, COUNT};
use crate::texts;
use crate::types::time::Micros;

use super::host::{GcsHost, SetParamError};
use super::link::LinkId;
use super::reply::Reply;
use super::text::Text;
use super::Gcs;

/// Index of the parameter named in the 16-byte `param_id` `id` (up to the first NUL).
/// Compared as bytes: no UTF-8 check needed (a name in the table is ASCII), and none linked;
/// in the zero-padded wire form, which a name in the table has (no length to find per row).
fn find(id: &[u8; 16]) -> Option<usize> {
    let end = id.iter().position(|&b| b == 0).unwrap_or(16);
    let mut key = [0u8; 16];
    key[..end].copy_from_slice(&id[..end]);
    params::defs().position(|d| d.name.wire() == key)
}

impl Gcs {
    pub(super) fn handle_param_read(&mut self, link: LinkId, m: &PARAM_REQUEST_READ_DATA) {
        let index = if m.param_index >= 0 {
            Some(m.param_index as usize).filter(|&i| i < COUNT)
        } else {
            find(&m.param_id)
        };
        if let Some(i) = index {
            self.links[link as usize].queue.push(Reply::ParamValue { index: i as u16 });
        }
    }

    // Not inlined into the dispatcher: each handler's locals then share one stack slot
    // range instead of adding up (AVR stack).
    #[inline(never)]
    pub(super) fn handle_param_set<H: GcsHost>(
        &mut self,
        now: Micros,
        m: &PARAM_SET_DATA,
        host: &mut H,
    ) {
        // An unknown name gets no answer, as on ArduPilot.
        let Some(index) = find(&m.param_id) else { return };
        let Some(def) = params::def(index) else { return };
        match host.set_param(now, index, m.param_value) {
            Ok(()) => {
                if Some(index) == self.sysid_param || Some(index) == self.mygcs_param {
                    self.refresh_system_id(host.params());
                }
            }
            Err(e) => {
                // No float formatting: on the AVR it would cost kilobytes of flash.
                let why = match e {
                    SetParamError::Rejected(_) => texts::PARAM_OUT_OF_RANGE,
                    SetParamError::NotSaved => texts::PARAM_NOT_SAVED,
                };
                let mut t = Text::new(def.name.as_str());
                t.push_flash(why);
                self.texts.push(severity::WARNING, t);
            }
        }
        // Every link learns the value now in force (ArduPilot does the same).
        self.broadcast(Reply::ParamValue { index: index as u16 });
    }
}
