//! Allocations whose size a caller chooses (an environment's lanes and buffers, a batch of
//! frames, a policy's outputs): reserved fallibly, so that a request the machine cannot meet
//! is an error that names it and its size, not an aborted process.

use std::fmt;

/// A request for memory that could not be met: what it was for and how many bytes.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("cannot allocate {} for {what}", Bytes(*.bytes))]
pub struct OutOfMemory {
    pub what: String,
    /// The bytes asked for (more than `usize` can count where the size overflowed).
    pub bytes: u128,
}

/// `len` copies of `value` in a new vector, or [`OutOfMemory`] naming `what`.
pub fn filled<T: Clone>(what: &str, len: usize, value: T) -> Result<Vec<T>, OutOfMemory> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| OutOfMemory { what: what.to_string(), bytes: len as u128 * size_of::<T>() as u128 })?;
    v.resize(len, value);
    Ok(v)
}

/// Whether `bytes` could be had now, for `what`: reserved fallibly and given back at once. A
/// job that will allocate that much piece by piece (a sweep's learner tables) asks first,
/// so that a limit it would meet half-way is an error before any work, not an abort. (Where
/// the system overcommits memory, a reservation is virtual and the probe passes.)
pub fn probe(what: &str, bytes: u128) -> Result<(), OutOfMemory> {
    let fail = || OutOfMemory { what: what.to_string(), bytes };
    let len = usize::try_from(bytes).map_err(|_| fail())?;
    Vec::<u8>::new().try_reserve_exact(len).map_err(|_| fail())
}

/// `value` as JSON in a buffer grown fallibly: [`OutOfMemory`] naming `what` (and the size
/// the buffer was growing to) where the text does not fit.
pub fn json(what: &str, value: &impl serde::Serialize) -> Result<Vec<u8>, OutOfMemory> {
    let mut out = Growing { buf: Vec::new(), wanted: None };
    match serde_json::to_writer(&mut out, value) {
        Ok(()) => Ok(out.buf),
        Err(_) if out.wanted.is_some() => Err(OutOfMemory { what: what.to_string(), bytes: out.wanted.unwrap_or_default() }),
        Err(e) => panic!("{what}: a value that does not serialise ({e})"),
    }
}

/// An `io::Write` into a vector that reserves fallibly: a write it cannot hold fails (and
/// records the size it needed) instead of aborting the process.
struct Growing {
    buf: Vec<u8>,
    wanted: Option<u128>,
}

impl std::io::Write for Growing {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        if self.buf.try_reserve(bytes.len()).is_err() {
            self.wanted = Some(self.buf.len() as u128 + bytes.len() as u128);
            return Err(std::io::ErrorKind::OutOfMemory.into());
        }
        self.buf.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A byte count as people read it: "3.0 GiB (3221225472 bytes)".
struct Bytes(u128);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
        let mut value = self.0 as f64;
        let mut unit = None;
        for u in UNITS {
            if value < 1024.0 {
                break;
            }
            value /= 1024.0;
            unit = Some(u);
        }
        match unit {
            None => write!(f, "{} bytes", self.0),
            Some(u) => write!(f, "{value:.1} {u} ({} bytes)", self.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_beyond_the_address_space_is_an_error_naming_it() {
        // 1 PiB: more than a 47-bit address space holds; 16 EiB: more than `isize` counts.
        for (len, text) in [(1usize << 47, "1.0 PiB (1125899906842624 bytes)"), (usize::MAX / 8, "16.0 EiB")] {
            let e = filled("the test's lanes", len, 0u64).unwrap_err();
            assert_eq!(e.bytes, len as u128 * 8);
            assert!(e.to_string().starts_with(&format!("cannot allocate {text}")), "{e}");
            assert!(e.to_string().ends_with(" for the test's lanes"), "{e}");
        }
        assert_eq!(filled("three", 3, 7u8).unwrap(), [7, 7, 7]);
        assert_eq!(Bytes(512).to_string(), "512 bytes");
        // A probe beyond the address space, and one beyond what u128 → usize converts.
        assert_eq!(
            probe("the tables", 1 << 62).unwrap_err().to_string(),
            "cannot allocate 4.0 EiB (4611686018427387904 bytes) for the tables"
        );
        assert!(probe("the tables", u128::MAX).is_err() && probe("a little", 1 << 20).is_ok());
        assert_eq!(json("three", &[1, 2, 3]).unwrap(), b"[1,2,3]");
        assert_eq!(Bytes(3 << 30).to_string(), "3.0 GiB (3221225472 bytes)");
    }
}
