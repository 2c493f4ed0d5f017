//! One line instead of an abort when memory runs out. The memory estimates refuse what they
//! foresee (WHITTED_MAX_MEMORY), but not a limit they cannot see (`ulimit -v`, a cgroup) nor
//! what they do not count; there Rust's allocator would abort with "memory allocation of N
//! bytes failed" and SIGABRT. [`OneLine`] wraps the system allocator: when an allocation
//! fails, it removes the pending output files, writes one line to stderr and exits with status
//! 1, allocating nothing itself. The binary installs it; a library user keeps their own.

#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator, with a failed allocation turned into one line and exit status 1.
pub struct OneLine;

// SAFETY: every call is passed to System unchanged; only a null result is acted on, and then
// the process ends without returning.
unsafe impl GlobalAlloc for OneLine {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            out_of_memory(new_size);
        }
        p
    }
}

/// Writes `error: out of memory ...` with `size` to stderr, removes the pending outputs and
/// exits with status 1. Nothing here allocates: the line is built in a fixed buffer.
fn out_of_memory(size: usize) -> ! {
    crate::fsio::remove_pending_now();
    let mut line = [0u8; 256];
    let mut n = 0;
    let mut put = |bytes: &[u8]| {
        for &b in bytes {
            if n < line.len() {
                line[n] = b;
                n += 1;
            }
        }
    };
    put(b"error: out of memory: an allocation of ");
    let mut digits = [0u8; 20];
    let mut d = digits.len();
    let mut v = size;
    loop {
        d -= 1;
        digits[d] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    put(&digits[d..]);
    put(
        b" bytes failed (a limit such as ulimit -v, or a scene larger than the memory \
          estimate foresaw: see WHITTED_MAX_MEMORY); no output was written\n",
    );
    // SAFETY: write(2) and _exit(2) on a valid buffer; nothing else runs after them.
    unsafe {
        libc::write(2, line.as_ptr().cast(), n);
        libc::_exit(1)
    }
}
