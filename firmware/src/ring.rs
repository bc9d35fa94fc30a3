//! Single-producer single-consumer byte ring shared between an interrupt handler and the main
//! loop, without disabling interrupts.
//!
//! The head and tail are free-running `u8` counters (one byte: loads and stores are atomic on
//! the AVR), the slot is `counter % N`. With `N` a power of two of at most 128 the fill level
//! `head - tail` (wrapping) is always exact, so all `N` slots are usable.

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicU8, Ordering};

pub struct Ring<const N: usize> {
    buf: UnsafeCell<[u8; N]>,
    /// Written only by the producer.
    head: AtomicU8,
    /// Written only by the consumer.
    tail: AtomicU8,
}

// SAFETY: one producer and one consumer (an ISR and the main loop); each slot is written by
// the producer before `head` publishes it and read by the consumer before `tail` frees it.
unsafe impl<const N: usize> Sync for Ring<N> {}

impl<const N: usize> Ring<N> {
    const MASK: u8 = {
        assert!(N.is_power_of_two() && N <= 128, "N must be a power of two <= 128");
        (N - 1) as u8
    };

    pub const fn new() -> Self {
        Self { buf: UnsafeCell::new([0; N]), head: AtomicU8::new(0), tail: AtomicU8::new(0) }
    }

    /// Bytes waiting.
    #[inline]
    pub fn len(&self) -> usize {
        self.head.load(Ordering::Acquire).wrapping_sub(self.tail.load(Ordering::Acquire)) as usize
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Free slots.
    #[inline]
    pub fn free(&self) -> usize {
        N - self.len()
    }

    /// Producer side. Returns `false` (byte dropped) when full.
    #[inline]
    pub fn push(&self, byte: u8) -> bool {
        let head = self.head.load(Ordering::Relaxed);
        if head.wrapping_sub(self.tail.load(Ordering::Acquire)) as usize >= N {
            return false;
        }
        // SAFETY: slot `head` is not visible to the consumer until `head` is advanced.
        unsafe { (*self.buf.get())[(head & Self::MASK) as usize] = byte };
        self.head.store(head.wrapping_add(1), Ordering::Release);
        true
    }

    /// Consumer side.
    #[inline]
    pub fn pop(&self) -> Option<u8> {
        let tail = self.tail.load(Ordering::Relaxed);
        if self.head.load(Ordering::Acquire) == tail {
            return None;
        }
        // SAFETY: slot `tail` was published by the producer and is not reused until `tail`
        // is advanced.
        let byte = unsafe { (*self.buf.get())[(tail & Self::MASK) as usize] };
        self.tail.store(tail.wrapping_add(1), Ordering::Release);
        Some(byte)
    }
}

impl<const N: usize> Default for Ring<N> {
    fn default() -> Self {
        Self::new()
    }
}
