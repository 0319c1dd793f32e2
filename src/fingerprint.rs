//! The one key function of every cache and database: a 64-bit FNV-1a fingerprint, stable
//! across runs, platforms and thread counts. Records keyed by it (calibration runs, ensemble
//! members, study references) are reused only when everything that went into the key is the
//! same; the model revision goes into each key, so results of an older model are never
//! reused.

/// A running FNV-1a fingerprint.
#[derive(Debug, Clone, Copy)]
pub struct Fingerprint(u64);

impl Default for Fingerprint {
    fn default() -> Self {
        Self::new()
    }
}

impl Fingerprint {
    /// The empty fingerprint (FNV-1a offset basis).
    pub fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    /// Adds bytes.
    pub fn bytes(mut self, b: impl IntoIterator<Item = u8>) -> Self {
        for x in b {
            self.0 = (self.0 ^ u64::from(x)).wrapping_mul(0x0100_0000_01b3);
        }
        self
    }

    /// Adds the UTF-8 bytes of a text.
    pub fn text(self, s: &str) -> Self {
        self.bytes(s.bytes())
    }

    /// Adds the bits of each number (little-endian).
    pub fn f64s(self, v: &[f64]) -> Self {
        v.iter()
            .fold(self, |h, x| h.bytes(x.to_bits().to_le_bytes()))
    }

    /// Adds each integer (little-endian).
    pub fn u64s(self, v: &[u64]) -> Self {
        v.iter().fold(self, |h, x| h.bytes(x.to_le_bytes()))
    }

    /// The fingerprint.
    pub fn value(self) -> u64 {
        self.0
    }

    /// The fingerprint as 16 hexadecimal digits.
    pub fn hex(self) -> String {
        format!("{:016x}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_fnv1a_values() {
        // FNV-1a test vectors.
        assert_eq!(Fingerprint::new().value(), 0xcbf2_9ce4_8422_2325);
        assert_eq!(Fingerprint::new().text("a").value(), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(
            Fingerprint::new().text("foobar").value(),
            0x8594_4171_f739_67e8
        );
        assert_eq!(
            Fingerprint::new().text("ab").hex(),
            Fingerprint::new().text("a").text("b").hex()
        );
    }
}
