//! Huge pages under large buffers that are written once from fresh memory (a map's positions):
//! on Linux, with transparent huge pages in `madvise` mode (the default of most distributions),
//! the kernel then backs each 2 MiB with one page, so that the first writes take one page fault
//! per 2 MiB instead of 512. At 12 MP a map's 72 MB of positions took about 18,000 faults, a
//! quarter of its time (BENCHMARKS.md, "Against OpenCV"). The advice changes how the memory is
//! backed, never what it holds; where the kernel has no huge pages it is refused and nothing
//! changes. This is `unsafe` (a system call on a raw address range) and kept to this module.
#![allow(unsafe_code)]

/// The size of a transparent huge page on x86-64 and aarch64 Linux.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// Asks for huge pages under the whole 2 MiB pages inside `buffer`, if it spans at least two;
/// call it before the buffer's pages are first written. Does nothing on other systems.
pub(crate) fn advise<T>(buffer: &mut [T]) {
    #[cfg(target_os = "linux")]
    {
        let start = buffer.as_mut_ptr() as usize;
        let end = start + std::mem::size_of_val(buffer);
        let (lo, hi) = (
            start.next_multiple_of(HUGE_PAGE),
            end / HUGE_PAGE * HUGE_PAGE,
        );
        if hi >= lo + 2 * HUGE_PAGE {
            // SAFETY: [lo, hi) is page-aligned and lies inside `buffer`, which is borrowed
            // mutably here; MADV_HUGEPAGE changes neither its contents nor its mapping's
            // permissions, only the size of the pages that back it. An error (no transparent
            // huge pages in this kernel) leaves the memory as it was, so it is ignored.
            unsafe {
                libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = buffer;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advised_memory_holds_what_it_held_and_what_is_written() {
        // 9 MiB, not aligned to anything in particular, with values already in it.
        let mut buffer: Vec<[f32; 2]> = (0..9 << 17).map(|i| [i as f32, -(i as f32)]).collect();
        let before = buffer.clone();
        advise(&mut buffer);
        assert_eq!(buffer, before);
        for (i, v) in buffer.iter_mut().enumerate().step_by(1001) {
            *v = [0.5, i as f32];
        }
        for (i, v) in buffer.iter().enumerate() {
            let want = if i % 1001 == 0 {
                [0.5, i as f32]
            } else {
                before[i]
            };
            assert_eq!(*v, want, "{i}");
        }
        // And on a buffer too small to hold a huge page, and an empty one.
        let mut small = vec![1u8; 4096];
        advise(&mut small);
        assert!(small.iter().all(|&b| b == 1));
        advise(&mut Vec::<u64>::new());
    }
}
