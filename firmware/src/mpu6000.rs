//! MPU-6000 on SPI0 with its data-ready line on INT6 (PE6): set-up, and the interrupt that
//! reads each sample (200 Hz) and sums it until the main loop takes the sum before a fast-loop
//! step. Register values and axes: BOARD.md and `pacflyer_drivers::mpu6000`.

use crate::ftext::{push_hex, Describe};
use crate::spi::{self, Device};
use crate::{critical, delay};
use avr_device::atmega2560::EXINT;
use core::cell::UnsafeCell;
use pacflyer_autopilot::flash_str;
use pacflyer_autopilot::gcs::text::Text;
use pacflyer_autopilot::sensors::ImuSample;
use pacflyer_drivers::mpu6000::{self as mpu, reg, value, ImuSum};

/// Why the MPU-6000 is not used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpuError {
    /// No answer on the bus (no SPI unit, or the transfer timed out).
    NoBus,
    /// The part did not come out of reset with the clock selected (PWR_MGMT_1 read back).
    NoWake { pwr_mgmt_1: u8 },
    /// WHO_AM_I is not the MPU-6000's.
    WrongId { who_am_i: u8 },
}

impl Describe for MpuError {
    fn describe(&self, t: &mut Text) {
        match *self {
            MpuError::NoBus => t.push_flash(flash_str!("MPU6000 missing: no SPI answer")),
            MpuError::NoWake { pwr_mgmt_1 } => {
                t.push_flash(flash_str!("MPU6000 missing: no wake-up, PWR_MGMT_1 "));
                push_hex(t, pwr_mgmt_1);
            }
            MpuError::WrongId { who_am_i } => {
                t.push_flash(flash_str!("MPU6000 wrong ID: WHO_AM_I "));
                push_hex(t, who_am_i);
                t.push_flash(flash_str!(", not 0x68"));
            }
        }
    }
}

struct Sum(UnsafeCell<ImuSum>);
// SAFETY: the INT6 handler adds; the main loop takes with interrupts off.
unsafe impl Sync for Sum {}
static SUM: Sum = Sum(UnsafeCell::new(ImuSum::new()));

fn write(r: u8, v: u8) -> Result<(), MpuError> {
    spi::transaction(Device::Mpu6000, &mut [r, v]).map_err(|_| MpuError::NoBus)
}

fn read(r: u8) -> Result<u8, MpuError> {
    let mut b = [r | reg::READ, 0];
    spi::transaction(Device::Mpu6000, &mut b).map_err(|_| MpuError::NoBus)?;
    Ok(b[1])
}

/// Reset and configure the part (SPI at its slow set-up clock). Does not enable the
/// data-ready interrupt: [`start`] does, once the bus is fast.
pub fn init() -> Result<(), MpuError> {
    if !spi::present() {
        return Err(MpuError::NoBus);
    }
    let mut pwr = 0;
    let mut awake = false;
    for _ in 0..5 {
        write(reg::PWR_MGMT_1, value::DEVICE_RESET)?;
        delay::ms(100);
        write(reg::PWR_MGMT_1, value::CLK_ZGYRO)?;
        delay::ms(5);
        pwr = read(reg::PWR_MGMT_1)?;
        if pwr == value::CLK_ZGYRO {
            awake = true;
            break;
        }
    }
    let who_am_i = read(reg::WHO_AM_I)?;
    if who_am_i != mpu::WHO_AM_I_MPU6000 {
        return Err(MpuError::WrongId { who_am_i });
    }
    if !awake {
        return Err(MpuError::NoWake { pwr_mgmt_1: pwr });
    }
    let product_id = read(reg::PRODUCT_ID)?;
    for (r, v) in [
        (reg::PWR_MGMT_2, 0),
        (reg::USER_CTRL, value::I2C_IF_DIS),
        (reg::CONFIG, value::DLPF_42HZ),
        (reg::SMPLRT_DIV, value::SMPLRT_200HZ),
        (reg::GYRO_CONFIG, value::GYRO_1000DPS),
        (reg::ACCEL_CONFIG, mpu::accel_config(product_id)),
        (reg::INT_ENABLE, value::RAW_RDY_EN),
        (reg::INT_PIN_CFG, value::INT_LATCH_ANY_READ_CLEAR),
    ] {
        write(r, v)?;
        delay::ms(1);
    }
    Ok(())
}

/// ISC6 = 11: INT6 on the rising edge.
const ISC6_RISING: u8 = 0b11;
/// INT6 in EIMSK / EIFR, whose one field `int` / `intf` holds INT7:0.
const INT6: u8 = 1 << 6;

/// Enable the data-ready interrupt (INT6, rising edge). A sample already latched (the line is
/// high) is read once so that the line falls and the next sample makes an edge.
pub fn start(exint: &EXINT) {
    exint.eicrb().modify(|_, w| w.isc6().set(ISC6_RISING));
    // Writing the flag clears it.
    exint.eifr().write(|w| w.intf().set(INT6));
    exint.eimsk().modify(|r, w| w.int().set(r.int().bits() | INT6));
    critical::free(|_| read_sample());
}

/// The mean of the samples since the last call, in the body frame; `None` if none arrived.
pub fn take() -> Option<ImuSample> {
    let sum = critical::free(|_| {
        // SAFETY: interrupts are off; the handler is the only other user.
        let s = unsafe { &mut *SUM.0.get() };
        let taken = *s;
        *s = ImuSum { bad: s.bad, ..ImuSum::new() };
        taken
    });
    sum.mean()
}

/// Bursts that read as all zero since boot (bus faults).
pub fn bad_bursts() -> u16 {
    // SAFETY: a two-byte read the handler may tear is only a statistic.
    critical::free(|_| unsafe { (*SUM.0.get()).bad })
}

/// One burst: INT_STATUS and the 14 data bytes; reading clears the latched data-ready line.
fn read_sample() {
    let mut b = [0u8; 16];
    b[0] = reg::INT_STATUS | reg::READ;
    if spi::exchange(Device::Mpu6000, &mut b).is_ok() {
        // The 14 data bytes in place (no copy on the interrupt's stack).
        if let Some(d) = b.last_chunk::<14>() {
            // SAFETY: called with interrupts off (handler, or `start`).
            unsafe { (*SUM.0.get()).add(d) };
        }
    }
}

#[avr_device::interrupt(atmega2560)]
fn INT6() {
    crate::idle::woke();
    read_sample();
}
