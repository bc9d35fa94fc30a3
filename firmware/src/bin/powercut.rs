//! Watchdog resets in the middle of parameter saves, on the real EEPROM driver, for simavr:
//! `simavr -m atmega2560 -f 16000000 powercut.elf`.
//!
//! Boot 1 (erased EEPROM) stores the whole parameter block and times one PARAM_SET-path save
//! of one parameter (simavr: about 360 us, as it programs an EEPROM byte at once; a board:
//! about 40 ms, 3.4 ms per changed byte). Every later boot is one trial: the watchdog is armed
//! (64 ms), and the same save of a new value starts so that the reset falls `cut_us` into it,
//! a cut point that moves by 1/[`TRIALS`] of 1.25 times the save's time from trial to trial
//! plus a pseudo-random part of one step, across the whole save and past its end. The next boot checks what the core loaded: the parameter must be its value before
//! the save or the one being saved (never a mix of their bytes), every other parameter its
//! default, and the block whole. Prints one `trial=` line per boot, then `PASS` or `FAIL`, and
//! halts. firmware/tests/test_firmware_simavr.py runs it.
//!
//! The trial's state (number, old and new value, outcomes so far) is kept in EEPROM bytes of
//! the mission region, which this test never uses, and written before the watchdog is armed.
#![no_std]
#![no_main]

use pacflyer_autopilot::params::{self, ParamId, COUNT};
use pacflyer_autopilot::storage::Storage;
use pacflyer_firmware::{clock, eeprom::Eeprom, halt, shell, text, usart0, watchdog};

/// Trials (boots with a reset during a save).
const TRIALS: u8 = 96;
/// Where the test's own state lives: inside the mission slots (the mission header, at
/// `MISSION_OFFSET`, stays erased, so the core sees no mission).
const STATE_AT: usize = 3000;
const STATE_MAGIC: u8 = b'C';
/// The watchdog's timeout with WDP = 0b0010: 8 K cycles of its 128 kHz oscillator.
const WDT_TIMEOUT_US: u64 = 64_000;

#[avr_device::entry]
fn main() -> ! {
    let dp = match avr_device::atmega2560::Peripherals::take() {
        Some(dp) => dp,
        None => halt(),
    };
    watchdog::take_reset_flags(&dp.CPU);
    watchdog::disable(&dp.WDT);
    clock::init(&dp.TC1, clock::Mode::ClockOnly);
    usart0::init(&dp.USART0);
    // SAFETY: drivers initialised.
    unsafe { avr_device::interrupt::enable() };

    // The test's own EEPROM access, used only while the core writes nothing.
    // SAFETY: the same registers as the core's driver, never used at the same time.
    let mut mine = Eeprom::new(unsafe { avr_device::atmega2560::Peripherals::steal() }.EEPROM);
    let mut st = [0u8; 16];
    if mine.read(STATE_AT, &mut st).is_err() {
        text::verdict(false, "state unreadable");
    }
    // SAFETY: the only call. In its static, as the firmware's: no room for it on the stack.
    let ap = unsafe { shell::start(Eeprom::new(dp.EEPROM), clock::now()) };
    let index = ParamId::Q_A_RAT_RLL_P as usize;
    let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    let (mut trial, mut kept_old, mut kept_new, save_us);
    if st[0] != STATE_MAGIC {
        if ap.loaded_params() != 0 {
            text::verdict(false, "EEPROM not erased at first boot");
        }
        if ap.save_params().is_err() {
            text::verdict(false, "first save failed");
        }
        // The save the trials cut, timed whole once.
        let before = ap.params().get_index(index).unwrap_or(0.0);
        let t0 = clock::now().0;
        if ap.set_param(index, value_unlike(before, 200)).is_err() {
            text::verdict(false, "set refused");
        }
        save_us = (clock::now().0 - t0) as u32;
        text::put_u32("save_us=", save_us);
        text::put("\n");
        trial = 0;
        kept_old = 0u8;
        kept_new = 0u8;
    } else {
        trial = st[1];
        save_us = u32::from_le_bytes([st[12], st[13], st[14], st[15]]);
        let (was, set) = (f(&st[2..6]), f(&st[6..10]));
        (kept_old, kept_new) = (st[10], st[11]);
        if ap.loaded_params() != COUNT {
            text::verdict(false, "parameter block not whole after the reset");
        }
        for (i, d) in params::defs().enumerate() {
            let v = ap.params().get_index(i).unwrap_or(f32::NAN);
            if i != index && v != d.default {
                text::verdict(false, "another parameter changed");
            }
        }
        let got = ap.params().get_index(index).unwrap_or(f32::NAN);
        text::put_u32("trial=", u32::from(trial));
        text::put_u32(" cut_us=", cut_us(trial, save_us) as u32);
        if got == set {
            kept_new += 1;
            text::put(" kept=new\n");
        } else if got == was {
            kept_old += 1;
            text::put(" kept=old\n");
        } else {
            text::put_u32(" bits=", got.to_bits());
            text::put("\n");
            text::verdict(false, "neither the old nor the new value");
        }
        trial += 1;
        if trial == TRIALS {
            text::put_u32("cuts=", u32::from(TRIALS));
            text::put_u32(" old=", u32::from(kept_old));
            text::put_u32(" new=", u32::from(kept_new));
            text::put("\n");
            text::verdict(kept_old > 0 && kept_new > 0, "the cut points missed the save");
        }
    }
    let old = ap.params().get_index(index).unwrap_or(0.0);
    let new = value_unlike(old, trial);
    st[0] = STATE_MAGIC;
    st[1] = trial;
    st[2..6].copy_from_slice(&old.to_le_bytes());
    st[6..10].copy_from_slice(&new.to_le_bytes());
    (st[10], st[11]) = (kept_old, kept_new);
    st[12..16].copy_from_slice(&save_us.to_le_bytes());
    if mine.write(STATE_AT, &st).is_err() {
        text::verdict(false, "state not written");
    }
    usart0::flush();

    // The reset falls `cut_us` after the save starts.
    arm_watchdog(&dp.WDT);
    let start = clock::now().0 + (WDT_TIMEOUT_US - cut_us(trial, save_us).min(WDT_TIMEOUT_US));
    while clock::now().0 < start {}
    let _ = ap.set_param(index, new);
    loop {
        avr_device::asm::nop();
    }
}

/// Microseconds into a save of `save_us` at which trial `t` is reset: `t` steps of
/// 1.25 `save_us` / [`TRIALS`], plus up to one step more, pseudo-random (a fixed LCG, so a run
/// replays).
fn cut_us(t: u8, save_us: u32) -> u64 {
    let step = (u64::from(save_us) * 5 / 4 / u64::from(TRIALS)).max(1);
    let x = (u32::from(t) + 1).wrapping_mul(1_103_515_245).wrapping_add(12_345);
    u64::from(t) * step + u64::from(x >> 16) % step
}

/// A value for trial `t` whose four bytes all differ from `old`'s, in the parameter's range.
fn value_unlike(old: f32, t: u8) -> f32 {
    let ob = old.to_le_bytes();
    let mut x = u32::from(t).wrapping_mul(2_654_435_761).wrapping_add(1);
    loop {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        let v = 1.0 + ((x >> 8) % 9_000) as f32 / 100.0;
        if v.to_le_bytes().iter().zip(&ob).all(|(a, b)| a != b) {
            return v;
        }
    }
}

/// The watchdog in reset mode with a 64 ms timeout, counting from now.
fn arm_watchdog(wdt: &avr_device::atmega2560::WDT) {
    pacflyer_firmware::critical::free(|_| {
        avr_device::asm::wdr();
        // Timed sequence: WDCE and WDE, then within 4 cycles WDE with the prescaler (WDP1).
        wdt.wdtcsr().write(|w| w.wdce().set_bit().wde().set_bit());
        wdt.wdtcsr().write(|w| unsafe { w.bits(0b0000_1010) });
    });
}
