//! Per-thread reuse of the identification's large temporaries.
//!
//! One report-size identification frees about 200 kB of temporaries (the interleaved
//! samples, the extended Gram, which the Gram path factors in place or gathers from, and
//! the refinement's vectors). Freed together at the top of the heap they exceed glibc's
//! trim threshold (128 kB), so the allocator hands the pages back to the kernel and the
//! next call faults them in again: measured, that churn cost about 30 µs of a 115 µs
//! identification in a loop. Keeping the largest buffers for the next call on the same
//! thread removes it. Buffers above `KEEP_MAX` entries are
//! not kept: large problems are dominated by their arithmetic, and holding their memory
//! would only waste it.

use std::cell::RefCell;

/// Largest buffer kept, in `f64` entries (8 MB).
const KEEP_MAX: usize = 1 << 20;
/// Buffers kept per thread.
const KEEP_COUNT: usize = 4;

thread_local! {
    static FREE: RefCell<Vec<Vec<f64>>> = const { RefCell::new(Vec::new()) };
}

/// A buffer of `len` entries for the caller to overwrite entirely, reusing a kept one when
/// there is one. Its contents are unspecified: zeroing the three buffers (about 200 kB)
/// was a twentieth of a report-size identification, and every caller writes each entry.
/// Debug builds fill it with NaN, so a missed entry shows in every test's result.
pub(crate) fn take(len: usize) -> Vec<f64> {
    let kept = FREE.with(|free| {
        let mut free = free.borrow_mut();
        // The smallest kept buffer that fits, else the largest (it grows once).
        let best = (0..free.len())
            .filter(|&i| free[i].capacity() >= len)
            .min_by_key(|&i| free[i].capacity())
            .or_else(|| (0..free.len()).max_by_key(|&i| free[i].capacity()));
        best.map(|i| free.swap_remove(i))
    });
    let mut v = kept.unwrap_or_default();
    v.truncate(len);
    if cfg!(debug_assertions) {
        v.fill(f64::NAN);
    }
    v.resize(len, f64::NAN);
    v
}

/// Returns a buffer for a later [`take`] on this thread.
pub(crate) fn give(v: Vec<f64>) {
    if v.capacity() == 0 || v.capacity() > KEEP_MAX {
        return;
    }
    FREE.with(|free| {
        let mut free = free.borrow_mut();
        if free.len() < KEEP_COUNT {
            free.push(v);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_are_reused() {
        let mut a = take(1000);
        a.iter_mut().for_each(|v| *v = 7.0);
        let ptr = a.as_ptr();
        give(a);
        let b = take(500);
        assert_eq!(b.as_ptr(), ptr, "the kept buffer is reused");
        assert_eq!(b.len(), 500);
        if cfg!(debug_assertions) {
            assert!(b.iter().all(|v| v.is_nan()), "stale entries are marked");
        }
        give(b);
        // Too large to keep: dropped.
        give(vec![0.0; KEEP_MAX + 1]);
        let c = take(10);
        assert_eq!(c.as_ptr(), ptr);
    }
}
