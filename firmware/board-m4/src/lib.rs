//! What the emulated board's two programs share: the heap behind the C runtime's `malloc`,
//! `calloc` and `free` that the library calls, its `antisway_panic`, and the shipped controller
//! files compiled in. `src/main.rs` steps them through the C test's measurements;
//! `src/bin/pil.rs` runs one in the loop with the host's simulator (`antisway pil`).
#![no_std]

use core::alloc::{GlobalAlloc, Layout};
use core::mem::MaybeUninit;

use cortex_m_semihosting::{debug, hprintln};
use embedded_alloc::LlffHeap as Heap;

/// The firmware's heap, behind the C runtime's `malloc`/`free` that the library calls.
static HEAP: Heap = Heap::empty();
/// Enough for the TOML parse and the fuzzy engine's tables (the largest case uses ~100 KB).
pub const HEAP_BYTES: usize = 1024 * 1024;

/// The texts a desktop run reads from files, NUL-terminated as the C ABI takes them.
#[macro_export]
macro_rules! text {
    ($path:literal) => {
        concat!(include_str!(concat!("../../../", $path)), "\0")
    };
}

/// (label, controller TOML, robot TOML, fuzzy text): the cases of tests/c_api.rs, and the
/// two fuzzy controllers on their tables.
pub const CASES: [(&str, &str, Option<&str>, Option<&str>); 8] = [
    (
        "paper_pid.toml",
        text!("controllers/paper_pid.toml"),
        None,
        None,
    ),
    (
        "paper_fuzzy_pid.toml",
        text!("controllers/paper_fuzzy_pid.toml"),
        None,
        None,
    ),
    (
        "paper_fuzzy_pid.toml+fis",
        text!("controllers/paper_fuzzy_pid.toml"),
        None,
        Some(text!("controllers/paper_fuzzy_pid.fis")),
    ),
    (
        "feedforward_fuzzy_pid.toml",
        text!("controllers/feedforward_fuzzy_pid.toml"),
        Some(text!("robots/paper.toml")),
        None,
    ),
    (
        "paper_fuzzy_pid_table.toml",
        text!("controllers/paper_fuzzy_pid_table.toml"),
        None,
        None,
    ),
    (
        "feedforward_fuzzy_pid_table.toml",
        text!("controllers/feedforward_fuzzy_pid_table.toml"),
        Some(text!("robots/paper.toml")),
        None,
    ),
    ("adrc.toml", text!("controllers/adrc.toml"), None, None),
    ("none.toml", text!("controllers/none.toml"), None, None),
];

/// Gives the heap its memory; call once, first.
pub fn init_heap() {
    static mut MEMORY: [MaybeUninit<u8>; HEAP_BYTES] = [MaybeUninit::uninit(); HEAP_BYTES];
    // SAFETY: called once, before any allocation; the memory is the heap's alone.
    unsafe { HEAP.init(core::ptr::addr_of_mut!(MEMORY) as usize, HEAP_BYTES) }
}

/// The case of `label` in [`CASES`].
pub fn case(
    label: &str,
) -> Option<(
    &'static str,
    &'static str,
    Option<&'static str>,
    Option<&'static str>,
)> {
    CASES.iter().copied().find(|c| c.0 == label)
}

/// After the semihosting exit (QEMU has ended by then): wait for ever.
pub fn stop() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

/// Bytes in front of each `malloc` block: its size, which `free` needs to give it back
/// (8, so the block stays aligned to 8 as C's malloc is on the ARM EABI).
const HEADER: usize = 8;

/// A block of `size` bytes from the heap behind a size header (8-byte aligned, NULL when
/// the heap is full).
unsafe fn allocate(size: usize) -> *mut u8 {
    let Ok(layout) = Layout::from_size_align(size + HEADER, 8) else {
        return core::ptr::null_mut();
    };
    let p = HEAP.alloc(layout);
    if p.is_null() {
        return p;
    }
    p.cast::<usize>().write(size);
    p.add(HEADER)
}

/// C's `malloc` over the firmware's heap.
///
/// # Safety
/// As C's: the block is freed once, by `free`.
#[no_mangle]
pub unsafe extern "C" fn malloc(size: usize) -> *mut u8 {
    allocate(size)
}

/// C's `calloc`: `count` × `size` zeroed bytes.
///
/// # Safety
/// As C's: the block is freed once, by `free`.
#[no_mangle]
pub unsafe extern "C" fn calloc(count: usize, size: usize) -> *mut u8 {
    let Some(bytes) = count.checked_mul(size) else {
        return core::ptr::null_mut();
    };
    // Not through `malloc`: LLVM would fold malloc + zeroing back into a call of calloc.
    let p = allocate(bytes);
    if !p.is_null() {
        core::ptr::write_bytes(p, 0, bytes);
    }
    p
}

/// C's `free`.
///
/// # Safety
/// `p` is NULL or a block from `malloc`/`calloc` not yet freed.
#[no_mangle]
pub unsafe extern "C" fn free(p: *mut u8) {
    if p.is_null() {
        return;
    }
    let block = p.sub(HEADER);
    let size = block.cast::<usize>().read();
    HEAP.dealloc(block, Layout::from_size_align_unchecked(size + HEADER, 8));
}

/// Called by the library on a bug in it (include/antisway.h): report and stop.
#[no_mangle]
pub extern "C" fn antisway_panic() -> ! {
    hprintln!("panic in the antisway library");
    debug::exit(debug::EXIT_FAILURE);
    stop()
}
