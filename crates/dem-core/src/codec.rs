//! The checkpoint byte codec: little-endian primitives, and sections — each owner of state
//! writes and reads its own section (`tag`, format version, length, payload), so a section can
//! change its format without touching the others. Readers range-check everything: a short,
//! long or malformed payload is a `DemError::Checkpoint`, never a panic.

use crate::error::{DemError, Result};
use crate::geometry::Vec2;

/// A checkpoint error with its reason.
pub fn corrupt(what: impl Into<String>) -> DemError {
    DemError::Checkpoint(what.into())
}

/// 64-bit FNV-1a of `data` (a corruption check, not a cryptographic hash).
pub fn checksum(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Bytes being written.
#[derive(Default)]
pub struct Writer(pub Vec<u8>);

impl Writer {
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    pub fn bool(&mut self, v: bool) {
        self.0.push(v as u8);
    }
    pub fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    pub fn vec2(&mut self, v: Vec2) {
        self.f64(v.x);
        self.f64(v.y);
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    pub fn vec2s(&mut self, v: &[Vec2]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.vec2(x));
    }
    pub fn bools(&mut self, v: &[bool]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.bool(x));
    }
    /// A section: its tag, its format version, the payload's length, the payload.
    pub fn section(&mut self, tag: &[u8; 8], version: u64, payload: impl FnOnce(&mut Writer)) {
        let mut inner = Writer::default();
        payload(&mut inner);
        self.0.extend_from_slice(tag);
        self.u64(version);
        self.u64(inner.0.len() as u64);
        self.0.extend_from_slice(&inner.0);
    }
}

/// Bytes being read, with the position.
pub struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    pub fn new(data: &'a [u8], at: usize) -> Self {
        Reader { data, at }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let end = end.ok_or_else(|| corrupt("truncated data"))?;
        let out = &self.data[self.at..end];
        self.at = end;
        Ok(out)
    }
    pub fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    /// A count of elements: every element takes at least one byte, so a longer count is damage.
    pub fn len(&mut self) -> Result<usize> {
        let n = self.u64()?;
        if n > (self.data.len() - self.at) as u64 {
            return Err(corrupt(format!("length {n} longer than the remaining data")));
        }
        Ok(n as usize)
    }
    pub fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub fn bool(&mut self) -> Result<bool> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(corrupt(format!("bad flag byte {b} at offset {}", self.at - 1))),
        }
    }
    /// An index that must be below `n`.
    pub fn index(&mut self, n: usize, what: &str) -> Result<usize> {
        let i = self.u64()?;
        if i >= n as u64 {
            return Err(corrupt(format!("{what} {i} out of range (0..{n})")));
        }
        Ok(i as usize)
    }
    pub fn str(&mut self) -> Result<String> {
        let n = self.len()?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| corrupt("bad text"))
    }
    pub fn vec2(&mut self) -> Result<Vec2> {
        Ok(Vec2::new(self.f64()?, self.f64()?))
    }
    pub fn f64s(&mut self) -> Result<Vec<f64>> {
        (0..self.len()?).map(|_| self.f64()).collect()
    }
    pub fn vec2s(&mut self) -> Result<Vec<Vec2>> {
        (0..self.len()?).map(|_| self.vec2()).collect()
    }
    pub fn bools(&mut self) -> Result<Vec<bool>> {
        (0..self.len()?).map(|_| self.bool()).collect()
    }
    /// A vector of exactly `n` entries (`what` names it in the error).
    pub fn exactly<T>(&mut self, n: usize, what: &str, read: impl FnOnce(&mut Self) -> Result<Vec<T>>) -> Result<Vec<T>> {
        let v = read(self)?;
        if v.len() != n {
            return Err(corrupt(format!("{what}: {} entries for {n}", v.len())));
        }
        Ok(v)
    }
    /// True when everything was read.
    pub fn is_done(&self) -> bool {
        self.at == self.data.len()
    }
    /// The next section, which must be `tag` with a version in `versions`: its version and a
    /// reader over exactly its payload.
    pub fn section(&mut self, tag: &[u8; 8], versions: std::ops::RangeInclusive<u64>) -> Result<(u64, Reader<'a>)> {
        let name = String::from_utf8_lossy(tag).trim_end_matches('\0').to_string();
        let found = self.take(8).map_err(|_| corrupt(format!("section {name} missing (truncated data)")))?;
        if found != tag {
            return Err(corrupt(format!("expected section {name}, found {:?}", String::from_utf8_lossy(found))));
        }
        let version = self.u64()?;
        if !versions.contains(&version) {
            return Err(corrupt(format!(
                "section {name} has format version {version}; this build reads {}..={}",
                versions.start(),
                versions.end()
            )));
        }
        let n = self.len()?;
        Ok((version, Reader::new(self.take(n)?, 0)))
    }
    /// Ends a section: nothing may be left unread in it.
    pub fn finish(self, what: &str) -> Result<()> {
        if self.is_done() {
            Ok(())
        } else {
            Err(corrupt(format!("section {what}: {} bytes of unexpected trailing data", self.data.len() - self.at)))
        }
    }
}
