//! NumPy `.npy` files (format version 1.0), written and read without extra crates.
//!
//! Layout: the magic `\x93NUMPY`, version 1.0, a little-endian u16 header length, an ASCII
//! dict `{'descr': .., 'fortran_order': False, 'shape': (..), }` padded with spaces and a
//! newline to a multiple of 64 bytes, then the data in C order, little-endian.

use radar_model::Complex32;
use std::io::{self, Read, Write};
use std::path::Path;

/// An element type that `.npy` can hold.
pub trait NpyElement: Copy {
    /// NumPy type string, e.g. `<f4`.
    const DESCR: &'static str;
    /// Size in bytes.
    const SIZE: usize;
    /// Append the little-endian bytes.
    fn put(&self, out: &mut Vec<u8>);
    /// Read from little-endian bytes (`SIZE` of them).
    fn get(b: &[u8]) -> Self;
}

impl NpyElement for f32 {
    const DESCR: &'static str = "<f4";
    const SIZE: usize = 4;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}

impl NpyElement for f64 {
    const DESCR: &'static str = "<f8";
    const SIZE: usize = 8;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        let mut a = [0u8; 8];
        a.copy_from_slice(&b[..8]);
        f64::from_le_bytes(a)
    }
}

impl NpyElement for Complex32 {
    const DESCR: &'static str = "<c8";
    const SIZE: usize = 8;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.re.to_le_bytes());
        out.extend_from_slice(&self.im.to_le_bytes());
    }
    fn get(b: &[u8]) -> Self {
        Complex32::new(f32::get(&b[..4]), f32::get(&b[4..8]))
    }
}

fn header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_s = if shape.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_s}, }}");
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Write `data` with `shape` (C order) to `path`.
pub fn write<T: NpyElement>(path: &Path, shape: &[usize], data: &[T]) -> io::Result<()> {
    let n: usize = shape.iter().product();
    if n != data.len() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("shape {shape:?} holds {n} values, got {}", data.len()),
        ));
    }
    let mut buf = header(T::DESCR, shape);
    buf.reserve(n * T::SIZE);
    for v in data {
        v.put(&mut buf);
    }
    let mut f = std::fs::File::create(path)?;
    f.write_all(&buf)?;
    f.sync_all()
}

/// Read an `.npy` file of element type `T`: (shape, data).
pub fn read<T: NpyElement>(path: &Path) -> io::Result<(Vec<usize>, Vec<T>)> {
    let bad = |m: String| io::Error::new(io::ErrorKind::InvalidData, m);
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.read_to_end(&mut bytes)?;
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("not an .npy file".into()));
    }
    let hlen = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let head = std::str::from_utf8(
        bytes
            .get(10..10 + hlen)
            .ok_or_else(|| bad("short".into()))?,
    )
    .map_err(|e| bad(e.to_string()))?;
    if !head.contains(&format!("'descr': '{}'", T::DESCR)) {
        return Err(bad(format!("expected dtype {}, header {head}", T::DESCR)));
    }
    let s = head
        .split("'shape': (")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .ok_or_else(|| bad("no shape".into()))?;
    let shape: Vec<usize> = s
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().map_err(|_| bad(format!("bad dim {t}"))))
        .collect::<io::Result<_>>()?;
    let n: usize = shape.iter().product();
    let data = &bytes[10 + hlen..];
    if data.len() != n * T::SIZE {
        return Err(bad(format!("{} data bytes for {n} values", data.len())));
    }
    Ok((shape, data.chunks_exact(T::SIZE).map(T::get).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_aligned_header() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.npy");
        let v: Vec<Complex32> = (0..6)
            .map(|i| Complex32::new(i as f32, -(i as f32)))
            .collect();
        write(&p, &[2, 3], &v).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!((bytes.len() - 6 * 8) % 64, 0);
        let (shape, back) = read::<Complex32>(&p).unwrap();
        assert_eq!(shape, vec![2, 3]);
        assert_eq!(back, v);
        assert!(write(&p, &[4], &v).is_err());
        assert!(read::<f32>(&p).is_err());
    }
}
