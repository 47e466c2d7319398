//! Large result arrays on huge pages where the system has them.
//!
//! A CSR batch's visit array is fresh memory of up to gigabytes, and each 4 KiB page of it
//! costs a page fault (and the page's zeroing) on its first write: for the seed workload's
//! 1.3 GB, most of the batch's time. Asking the system for transparent huge pages over the
//! array before it is written takes 512 times fewer faults.

use crate::voxel::Visit;

/// Asks for huge pages over `visits`' buffer (Linux; elsewhere, and where the system
/// declines, nothing changes). Call before the buffer is first written.
pub(crate) fn prefer_huge_pages(visits: &mut [Visit]) {
    advise(visits.as_mut_ptr() as usize, std::mem::size_of_val(visits));
}

/// Asks for huge pages over the bytes `start..start + bytes` of memory this process owns.
fn advise(start: usize, bytes: usize) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        if bytes < 2 * HUGE {
            return;
        }
        let (lo, hi) = (start.next_multiple_of(HUGE), (start + bytes) / HUGE * HUGE);
        if hi > lo {
            // SAFETY: `madvise` with `MADV_HUGEPAGE` is advice about how the range is backed;
            // it never changes the memory's contents or validity. The range lies within
            // `visits`' own buffer (rounded inward to whole huge pages), which this function
            // borrows mutably, so no other reference sees it change backing. An error (the
            // system has no transparent huge pages) leaves the pages as they were.
            #[allow(unsafe_code)]
            unsafe {
                libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (start, bytes);
}
