//! The PPM sum the APM 2.5's ATmega32U2 sends to the ATmega2560's input-capture pin.
//!
//! Each channel is one slot from a rising edge to the next: the line goes high for
//! [`MARK_US`] at the start of the slot and stays low for the rest, so both edges of a slot
//! are the channel's width apart whichever edge a decoder times. After the last channel a
//! final mark ends it, and the line stays low until the frame period is up (the sync gap,
//! at least [`MIN_SYNC_US`]).

/// Channels in a frame (the 32U2 encodes 8).
pub const CHANNELS: usize = 8;
/// Width of the high mark that starts every slot, microseconds.
pub const MARK_US: u32 = 400;
/// Frame period, microseconds (the 32U2's 50 Hz frame at 8 channels of up to 2 ms: 22.5 ms
/// leaves a sync gap of at least 6.5 ms).
pub const FRAME_US: u32 = 22_500;
/// Shortest sync gap a frame can have.
pub const MIN_SYNC_US: u32 = 3_000;
/// Pulse widths the encoder passes on; outside, they are clamped (the 32U2 does the same
/// to the receiver's pulses).
pub const MIN_US: u16 = 800;
pub const MAX_US: u16 = 2_200;

/// The edges of one frame: (offset from the frame start in us, new level).
pub fn frame_edges(channels_us: &[u16; CHANNELS]) -> Vec<(u32, bool)> {
    let mut edges = Vec::with_capacity(2 * CHANNELS + 2);
    let mut t = 0u32;
    for &c in channels_us {
        edges.push((t, true));
        edges.push((t + MARK_US, false));
        t += c.clamp(MIN_US, MAX_US) as u32;
    }
    edges.push((t, true));
    edges.push((t + MARK_US, false));
    edges
}

/// Frame period for these channels: [`FRAME_US`], stretched if the gap would be too short.
pub fn frame_period_us(channels_us: &[u16; CHANNELS]) -> u32 {
    let busy: u32 = channels_us.iter().map(|&c| c.clamp(MIN_US, MAX_US) as u32).sum();
    FRAME_US.max(busy + MIN_SYNC_US)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rising_edges_are_the_channel_widths_apart_and_the_gap_syncs() {
        let ch = [1500, 1100, 1900, 1000, 2000, 1500, 1500, 700];
        let e = frame_edges(&ch);
        let rises: Vec<u32> = e.iter().filter(|x| x.1).map(|x| x.0).collect();
        let widths: Vec<u32> = rises.windows(2).map(|w| w[1] - w[0]).collect();
        assert_eq!(widths, vec![1500, 1100, 1900, 1000, 2000, 1500, 1500, 800], "clamped low");
        let falls: Vec<u32> = e.iter().filter(|x| !x.1).map(|x| x.0).collect();
        assert_eq!(falls[1] - falls[0], 1500);
        let period = frame_period_us(&ch);
        assert_eq!(period, FRAME_US);
        assert!(period - rises[8] >= MIN_SYNC_US);
        let longest = [MAX_US; 8];
        let last_rise = frame_edges(&longest).iter().rfind(|x| x.1).unwrap().0;
        assert!(frame_period_us(&longest) - last_rise >= MIN_SYNC_US);
    }
}
