//! A fixed-length array of plain values in a mapping of its own, aligned to 2 MB and rounded
//! up to whole 2 MB pages, which Linux is asked to back by huge pages before the first touch
//! (its transparent huge pages in `madvise` mode need the ask; in `always` mode it is
//! redundant). The weight tables live here: they are read at random, and in 4 KB pages
//! nearly every line missed is also a TLB miss and a page walk, under a hypervisor a walk of
//! two page tables. A `Vec` cannot give this: the allocator does not align an 8 MB block to
//! 2 MB, and a block it recycles has been touched already, so only part of a table would be
//! covered. Only a hint to the kernel: the contents are the same either way.

use std::ops::{Deref, DerefMut};
use std::ptr::NonNull;

/// The huge page size asked for (x86-64 and AArch64 with 4 KB base pages).
const HUGE: usize = 2 << 20;

/// `len` values of a plain type (no drop glue) in 2 MB-aligned memory of their own.
pub struct Pages<T: Copy> {
    ptr: NonNull<T>,
    len: usize,
    /// Bytes mapped: `len` values rounded up to whole 2 MB pages (0 for an empty array).
    bytes: usize,
}

// SAFETY: `Pages` owns its memory outright (like a `Box<[T]>`), so it may move to and be
// shared between threads whenever `T` may.
unsafe impl<T: Copy + Send> Send for Pages<T> {}
unsafe impl<T: Copy + Sync> Sync for Pages<T> {}

impl<T: Copy> Pages<T> {
    /// The array whose value `i` is `f(i)`, written in order (the first touch of each page).
    pub fn from_fn(len: usize, mut f: impl FnMut(usize) -> T) -> Self {
        let size = len.checked_mul(std::mem::size_of::<T>()).expect("a table that fits the address space");
        assert!(std::mem::align_of::<T>() <= HUGE);
        let mut pages =
            if size == 0 { Self { ptr: NonNull::dangling(), len: 0, bytes: 0 } } else { Self::map(size.next_multiple_of(HUGE)) };
        for i in 0..len {
            // SAFETY: `i < len` values fit the mapping, which is aligned to 2 MB, so to `T`;
            // `len` is raised only after the write, so a panic in `f` leaves a valid prefix.
            unsafe { pages.ptr.as_ptr().add(i).write(f(i)) };
            pages.len = i + 1;
        }
        pages
    }

    /// Fresh zeroed memory of `bytes` (a multiple of 2 MB) at a 2 MB boundary: `bytes` + 2 MB
    /// mapped, the unaligned head and tail unmapped, the rest marked for huge pages.
    #[cfg(target_os = "linux")]
    fn map(bytes: usize) -> Self {
        let over = bytes + HUGE;
        // SAFETY: an anonymous private mapping at an address the kernel chooses touches no
        // existing memory.
        let base = unsafe {
            libc::mmap(std::ptr::null_mut(), over, libc::PROT_READ | libc::PROT_WRITE, libc::MAP_PRIVATE | libc::MAP_ANONYMOUS, -1, 0)
        };
        if base == libc::MAP_FAILED {
            std::alloc::handle_alloc_error(std::alloc::Layout::from_size_align(over, HUGE).expect("a valid layout"));
        }
        let start = (base as usize).next_multiple_of(HUGE);
        let (head, tail) = (start - base as usize, base as usize + over - (start + bytes));
        // SAFETY: the head and the tail are the parts of the mapping just made that lie
        // outside [start, start + bytes); unmapping them leaves that range mapped. MADV_HUGEPAGE
        // changes only how the kernel backs the range, and its failure (a kernel without THP)
        // leaves ordinary pages.
        unsafe {
            if head > 0 {
                libc::munmap(base, head);
            }
            if tail > 0 {
                libc::munmap((start + bytes) as *mut libc::c_void, tail);
            }
            libc::madvise(start as *mut libc::c_void, bytes, libc::MADV_HUGEPAGE);
        }
        Self { ptr: NonNull::new(start as *mut T).expect("mmap gives a non-null address"), len: 0, bytes }
    }

    /// Memory of `bytes` at a 2 MB boundary from the global allocator (no huge pages asked).
    #[cfg(not(target_os = "linux"))]
    fn map(bytes: usize) -> Self {
        let layout = std::alloc::Layout::from_size_align(bytes, HUGE).expect("a valid layout");
        // SAFETY: `layout` has a non-zero size.
        let p = unsafe { std::alloc::alloc(layout) } as *mut T;
        let Some(ptr) = NonNull::new(p) else { std::alloc::handle_alloc_error(layout) };
        Self { ptr, len: 0, bytes }
    }
}

impl<T: Copy> Drop for Pages<T> {
    fn drop(&mut self) {
        if self.bytes == 0 {
            return;
        }
        // SAFETY: `ptr` and `bytes` are those `map` made, released once; `T` has no drop glue.
        #[cfg(target_os = "linux")]
        unsafe {
            libc::munmap(self.ptr.as_ptr() as *mut libc::c_void, self.bytes);
        }
        #[cfg(not(target_os = "linux"))]
        unsafe {
            std::alloc::dealloc(
                self.ptr.as_ptr() as *mut u8,
                std::alloc::Layout::from_size_align(self.bytes, HUGE).expect("a valid layout"),
            );
        }
    }
}

impl<T: Copy> Deref for Pages<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: the first `len` values are initialised, aligned and owned by `self`.
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> DerefMut for Pages<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        // SAFETY: as in `deref`, and `&mut self` makes the borrow unique.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> Clone for Pages<T> {
    fn clone(&self) -> Self {
        Self::from_fn(self.len, |i| self[i])
    }
}

impl<T: Copy + std::fmt::Debug> std::fmt::Debug for Pages<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl<T: Copy + PartialEq> PartialEq for Pages<T> {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_what_it_was_given_at_a_2_mb_boundary() {
        for len in [0usize, 1, 1000, (HUGE / 8) + 3] {
            let p = Pages::from_fn(len, |i| i as u64 * 3);
            assert_eq!(p.len(), len);
            assert!(p.iter().enumerate().all(|(i, &v)| v == i as u64 * 3));
            if len > 0 {
                assert_eq!(p.as_ptr() as usize % HUGE, 0);
            }
            let mut q = p.clone();
            assert_eq!(q, p);
            if len > 0 {
                q[len - 1] = 7;
                assert_ne!(q, p);
                assert_eq!(p[len - 1], (len as u64 - 1) * 3);
            }
        }
    }
}
