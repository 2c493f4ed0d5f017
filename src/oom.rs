//! One line instead of an abort when memory runs out. The memory estimates refuse what they
//! foresee (WHITTED_MAX_MEMORY), but not a limit they cannot see (`ulimit -v`, a cgroup) nor
//! what they do not count; there Rust's allocator would abort with "memory allocation of N
//! bytes failed" and SIGABRT. [`OneLine`] wraps the system allocator: when an allocation
//! fails, it removes the pending output files, writes one line to stderr and exits with status
//! 1, allocating nothing itself. The binary installs it; a library user keeps their own.

#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};

/// The scene a batch is rendering, for the line an allocation failure writes (set by the
/// binary before each scene; read without allocating): its label's bytes, their count, its
/// place in the batch (1-based) and the batch's size, and the outputs written before it.
static TASK: [AtomicU8; 160] = [const { AtomicU8::new(0) }; 160];
static TASK_LEN: AtomicUsize = AtomicUsize::new(0);
static TASK_INDEX: AtomicUsize = AtomicUsize::new(0);
static TASK_TOTAL: AtomicUsize = AtomicUsize::new(0);
static TASK_WRITTEN: AtomicUsize = AtomicUsize::new(0);

/// Names the scene `index` (1-based) of `total` a batch renders next, as `label` (already
/// escaped; cut at 160 bytes), with `written` outputs written before it: a failed allocation
/// then says which scene ran out and that those outputs are kept.
pub fn set_task(label: &str, index: usize, total: usize, written: usize) {
    let bytes = label.as_bytes();
    let n = bytes.len().min(TASK.len());
    for (slot, &b) in TASK.iter().zip(&bytes[..n]) {
        slot.store(b, Ordering::Relaxed);
    }
    TASK_LEN.store(n, Ordering::Relaxed);
    TASK_INDEX.store(index, Ordering::Relaxed);
    TASK_TOTAL.store(total, Ordering::Relaxed);
    TASK_WRITTEN.store(written, Ordering::Release);
}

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
    let mut line = [0u8; 512];
    let mut n = 0;
    let mut put = |bytes: &[u8]| {
        for &b in bytes {
            if n < line.len() {
                line[n] = b;
                n += 1;
            }
        }
    };
    let total = TASK_TOTAL.load(Ordering::Acquire);
    fn number(v: usize, put: &mut dyn FnMut(&[u8])) {
        let mut digits = [0u8; 20];
        let mut d = digits.len();
        let mut v = v;
        loop {
            d -= 1;
            digits[d] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        put(&digits[d..]);
    }
    if total > 1 {
        put(b"error: out of memory while rendering scene ");
        number(TASK_INDEX.load(Ordering::Relaxed), &mut put);
        put(b" of ");
        number(total, &mut put);
        put(b" (");
        let len = TASK_LEN.load(Ordering::Relaxed);
        for slot in &TASK[..len.min(TASK.len())] {
            put(&[slot.load(Ordering::Relaxed)]);
        }
        put(b"): an allocation of ");
    } else {
        put(b"error: out of memory: an allocation of ");
    }
    number(size, &mut put);
    put(
        b" bytes failed (a limit such as ulimit -v, or a scene larger than the memory \
          estimate foresaw: see WHITTED_MAX_MEMORY); ",
    );
    if total > 1 {
        put(b"its output was not written, the ");
        number(TASK_WRITTEN.load(Ordering::Relaxed), &mut put);
        put(b" written before it are kept, the scenes after it were not rendered\n");
    } else {
        put(b"no output was written\n");
    }
    // SAFETY: write(2) and _exit(2) on a valid buffer; nothing else runs after them.
    unsafe {
        libc::write(2, line.as_ptr().cast(), n);
        libc::_exit(1)
    }
}
