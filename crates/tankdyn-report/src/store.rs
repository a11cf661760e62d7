//! The float arrays a report carries: one little-endian buffer, embedded as base64 in the
//! page, and references `{blob, offset, length, type}` that the page's script turns into
//! typed arrays; and the decimation of long time series for plotting.

use serde_json::{Value, json};

/// Samples of a channel kept as they are; longer series are decimated (see [`decimate`]).
pub const MAX_SAMPLES: usize = 16_384;
/// Buckets of a decimated series (two points each: its minimum and maximum).
pub const BUCKETS: usize = 8_192;

/// The page's float arrays.
#[derive(Default)]
pub struct Store {
    bytes: Vec<u8>,
}

impl Store {
    fn align(&mut self, to: usize) {
        while self.bytes.len() % to != 0 {
            self.bytes.push(0);
        }
    }

    /// Adds `x` as 32-bit floats (a plot's resolution); gives its reference.
    pub fn f32(&mut self, x: impl IntoIterator<Item = f64>) -> Value {
        self.align(4);
        let offset = self.bytes.len();
        let mut n = 0usize;
        for v in x {
            self.bytes.extend_from_slice(&(v as f32).to_le_bytes());
            n += 1;
        }
        json!({"blob": 0, "offset": offset, "length": n, "type": "f32"})
    }

    /// Adds `x` as 32-bit floats, as they are.
    pub fn f32_raw(&mut self, x: &[f32]) -> Value {
        self.align(4);
        let offset = self.bytes.len();
        for v in x {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        json!({"blob": 0, "offset": offset, "length": x.len(), "type": "f32"})
    }

    /// Adds `x` as 64-bit floats (exact times).
    pub fn f64(&mut self, x: &[f64]) -> Value {
        self.align(8);
        let offset = self.bytes.len();
        for v in x {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        json!({"blob": 0, "offset": offset, "length": x.len(), "type": "f64"})
    }

    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// The buffer in base64, in lines of 76 characters.
    pub fn base64(&self) -> String {
        base64(&self.bytes)
    }
}

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 (RFC 4648, with padding), a line break every 76 characters.
pub fn base64(b: &[u8]) -> String {
    let mut s = String::with_capacity(b.len() * 4 / 3 + b.len() / 57 + 4);
    for (i, c) in b.chunks(3).enumerate() {
        if i > 0 && i % 19 == 0 {
            s.push('\n');
        }
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        s.push(ALPHABET[(n >> 18) as usize & 63] as char);
        s.push(ALPHABET[(n >> 12) as usize & 63] as char);
        s.push(if c.len() > 1 {
            ALPHABET[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        s.push(if c.len() > 2 {
            ALPHABET[n as usize & 63] as char
        } else {
            '='
        });
    }
    s
}

/// A time series as plotted: the sample times and, per channel, the values at them.
pub struct Decimated {
    pub time: Vec<f64>,
    /// Samples per bucket (1: not decimated).
    pub bucket: usize,
}

/// The plotting time base of `n` samples at times `t`: as they are up to [`MAX_SAMPLES`],
/// else [`BUCKETS`] buckets of `bucket` samples each drawn as two points, at the bucket's
/// first sample time and half-way through it ([`envelope`] gives the values).
pub fn decimate(t: &[f64]) -> Decimated {
    if t.len() <= MAX_SAMPLES {
        return Decimated {
            time: t.to_vec(),
            bucket: 1,
        };
    }
    let bucket = t.len().div_ceil(BUCKETS);
    let mut time = Vec::with_capacity(2 * BUCKETS);
    for c in t.chunks(bucket) {
        time.push(c[0]);
        time.push(c[c.len() / 2]);
    }
    Decimated { time, bucket }
}

/// The values of `x` on the time base of [`decimate`] with `bucket` samples a bucket: each
/// bucket's minimum and maximum, in the order they occur (the envelope of the signal, so no
/// peak is lost).
pub fn envelope(x: &[f64], bucket: usize) -> Vec<f64> {
    if bucket <= 1 {
        return x.to_vec();
    }
    let mut out = Vec::with_capacity(2 * x.len() / bucket + 2);
    for c in x.chunks(bucket) {
        let (mut lo, mut hi) = (0usize, 0usize);
        for (i, v) in c.iter().enumerate() {
            if *v < c[lo] {
                lo = i;
            }
            if *v > c[hi] {
                hi = i;
            }
        }
        if lo <= hi {
            out.push(c[lo]);
            out.push(c[hi]);
        } else {
            out.push(c[hi]);
            out.push(c[lo]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_of_rfc4648_vectors() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(raw.as_bytes()), enc);
        }
        // a line break after every 76 characters
        let long = base64(&[0u8; 120]);
        assert_eq!(long.lines().next().unwrap().len(), 76);
        assert_eq!(long.replace('\n', "").len(), 160);
    }

    /// A decimated series keeps every bucket's extremes: its maximum and minimum are the
    /// signal's, and a one-sample spike survives.
    #[test]
    fn the_envelope_keeps_the_peaks() {
        let n = 60_001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let mut x: Vec<f64> = t.iter().map(|t| (7.0 * t).sin()).collect();
        x[12_345] = 5.0;
        x[40_000] = -3.0;
        let d = decimate(&t);
        assert!(d.bucket > 1);
        let y = envelope(&x, d.bucket);
        assert_eq!(y.len(), d.time.len());
        assert!(d.time.len() <= 2 * BUCKETS);
        let max = y.iter().cloned().fold(f64::MIN, f64::max);
        let min = y.iter().cloned().fold(f64::MAX, f64::min);
        assert_eq!((max, min), (5.0, -3.0));
        // a short series is kept as it is
        let short = decimate(&t[..1000]);
        assert_eq!((short.bucket, short.time.len()), (1, 1000));
    }
}
