//! NumPy `.npy` files (format version 1.0), written and read with the `npyz` crate.
//!
//! Layout: the magic `\x93NUMPY`, version 1.0, a little-endian u16 header length, an ASCII
//! dict `{'descr': .., 'fortran_order': False, 'shape': (..), }` padded with spaces and a
//! newline to a multiple of 64 bytes, then the data in C order, little-endian. `npyz`
//! writes the shape as `(2, 3, )` where NumPy writes `(2, 3)`: the same Python tuple, so
//! NumPy reads both alike.

use npyz::WriterBuilder;
use radar_model::Complex32;
use std::fs::File;
use std::io::{self, BufReader, BufWriter};
use std::path::Path;

/// An element type of our `.npy` files: `f32` (`<f4`), `f64` (`<f8`) and [`Complex32`]
/// (`<c8`, NumPy's complex64).
pub trait NpyElement: npyz::AutoSerialize + npyz::Deserialize + Copy {}

impl NpyElement for f32 {}
impl NpyElement for f64 {}
impl NpyElement for Complex32 {}

fn invalid(kind: io::ErrorKind, m: impl Into<String>) -> io::Error {
    io::Error::new(kind, m.into())
}

/// Write `data` with `shape` (C order) to `path`, streaming it through a buffer; the file
/// is synced to disk before this returns.
pub fn write<T: NpyElement>(path: &Path, shape: &[usize], data: &[T]) -> io::Result<()> {
    let n = shape.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    if n != Some(data.len()) {
        return Err(invalid(
            io::ErrorKind::InvalidInput,
            format!("shape {shape:?} holds {n:?} values, got {}", data.len()),
        ));
    }
    let dims: Vec<u64> = shape.iter().map(|&d| d as u64).collect();
    let mut out = BufWriter::new(File::create(path)?);
    let mut w = npyz::WriteOptions::new()
        .default_dtype()
        .shape(&dims)
        .writer(&mut out)
        .begin_nd()?;
    w.extend(data.iter().copied())?;
    w.finish()?;
    out.into_inner()
        .map_err(io::IntoInnerError::into_error)?
        .sync_all()
}

/// Read an `.npy` file of element type `T` (C order): (shape, data).
pub fn read<T: NpyElement>(path: &Path) -> io::Result<(Vec<usize>, Vec<T>)> {
    let npy = npyz::NpyFile::new(BufReader::new(File::open(path)?))?;
    if npy.order() != npyz::Order::C {
        return Err(invalid(
            io::ErrorKind::InvalidData,
            "Fortran-order .npy file",
        ));
    }
    let shape = npy
        .shape()
        .iter()
        .map(|&d| usize::try_from(d))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| invalid(io::ErrorKind::InvalidData, e.to_string()))?;
    let data = npy.into_vec::<T>()?;
    Ok((shape, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `np.save` of `[[1.5, -2.0, 3.25], [0.0, 0.001, -7.0]]` (dtype `<f4`), numpy 2.4.6.
    const NUMPY_F4: &[u8] = b"\x93NUMPY\x01\x00v\x00{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }                                                          \x0a\
        \x00\x00\xc0\x3f\x00\x00\x00\xc0\x00\x00\x50\x40\x00\x00\x00\x00\x6f\x12\x83\x3a\x00\x00\xe0\xc0";
    /// `np.save` of `[0.1, -2.5, 1e300]` (dtype `<f8`), numpy 2.4.6.
    const NUMPY_F8: &[u8] = b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }                                                            \x0a\
        \x9a\x99\x99\x99\x99\x99\xb9\x3f\x00\x00\x00\x00\x00\x00\x04\xc0\x9c\x75\x00\x88\x3c\xe4\x37\x7e";
    /// `np.save` of `[[1+2j, -3.5+0.25j], [-1j, 0.001+7j]]` (dtype `<c8`), numpy 2.4.6.
    const NUMPY_C8: &[u8] = b"\x93NUMPY\x01\x00v\x00{'descr': '<c8', 'fortran_order': False, 'shape': (2, 2), }                                                          \x0a\
        \x00\x00\x80\x3f\x00\x00\x00\x40\x00\x00\x60\xc0\x00\x00\x80\x3e\x00\x00\x00\x80\x00\x00\x80\xbf\
        \x6f\x12\x83\x3a\x00\x00\xe0\x40";

    /// The header as npyz parses it, the raw header text, and the data bytes.
    fn header(bytes: &[u8]) -> (npyz::NpyHeader, String, &[u8]) {
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00", "magic and version 1.0");
        let end = 10 + usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
        assert_eq!(end % 64, 0, "data aligned to 64 bytes");
        assert_eq!(bytes[end - 1], b'\n');
        let text = String::from_utf8(bytes[10..end].to_vec()).unwrap();
        (
            npyz::NpyHeader::from_reader(bytes).unwrap(),
            text,
            &bytes[end..],
        )
    }

    /// Write with `write`, check the header, read back with npyz and with `read`.
    fn round_trip<T: NpyElement + PartialEq + std::fmt::Debug>(
        shape: &[usize],
        v: &[T],
        descr: &str,
        item: usize,
    ) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.npy");
        write(&p, shape, v).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let (h, text, data) = header(&bytes);
        assert!(text.starts_with(&format!("{{'descr': '{descr}', 'fortran_order': False, ")));
        assert_eq!(h.dtype().descr(), format!("'{descr}'"));
        let shape64: Vec<u64> = shape.iter().map(|&d| d as u64).collect();
        assert_eq!(h.shape(), shape64.as_slice());
        assert_eq!(h.order(), npyz::Order::C);
        assert_eq!(data.len(), v.len() * item);
        let back: Vec<T> = npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap();
        assert_eq!(back, v);
        assert_eq!(read::<T>(&p).unwrap(), (shape.to_vec(), v.to_vec()));
    }

    #[test]
    fn round_trip_f32_f64_c64() {
        let f: Vec<f32> = (0..24).map(|i| i as f32 * 0.37 - 3.0).collect();
        round_trip(&[2, 3, 4], &f, "<f4", 4);
        round_trip(&[24], &f, "<f4", 4);
        let d: Vec<f64> = (0..12).map(|i| (i as f64).sin() * 1e-300).collect();
        round_trip(&[4, 3], &d, "<f8", 8);
        let c: Vec<Complex32> = (0..6)
            .map(|i| Complex32::new(i as f32, -(i as f32) * 0.5))
            .collect();
        round_trip(&[2, 3], &c, "<c8", 8);
        round_trip::<f64>(&[0, 3], &[], "<f8", 8);
    }

    #[test]
    fn special_values_keep_their_bits() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.npy");
        let v = [f32::NAN, -0.0, f32::INFINITY, f32::MIN_POSITIVE / 2.0];
        write(&p, &[4], &v).unwrap();
        let (_, back) = read::<f32>(&p).unwrap();
        let bits = |x: &[f32]| x.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&v));
    }

    #[test]
    fn reads_files_numpy_wrote() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("np.npy");
        std::fs::write(&p, NUMPY_F4).unwrap();
        assert_eq!(
            read::<f32>(&p).unwrap(),
            (vec![2, 3], vec![1.5, -2.0, 3.25, 0.0, 1e-3, -7.0])
        );
        std::fs::write(&p, NUMPY_F8).unwrap();
        assert_eq!(read::<f64>(&p).unwrap(), (vec![3], vec![0.1, -2.5, 1e300]));
        std::fs::write(&p, NUMPY_C8).unwrap();
        let c = |re, im| Complex32::new(re, im);
        let (shape, v) = read::<Complex32>(&p).unwrap();
        assert_eq!(shape, vec![2, 2]);
        assert_eq!(v, [c(1.0, 2.0), c(-3.5, 0.25), c(-0.0, -1.0), c(1e-3, 7.0)]);
        // Same data bytes as ours for the same array; the header differs only in the
        // shape's spelling (`(2, 2)` vs `(2, 2, )`), padded to the same length.
        let ours = dir.path().join("ours.npy");
        write(&ours, &shape, &v).unwrap();
        let ours = std::fs::read(&ours).unwrap();
        let (_, np_text, np_data) = header(NUMPY_C8);
        let (_, our_text, our_data) = header(&ours);
        assert_eq!((our_data, our_text.len()), (np_data, np_text.len()));
        assert_eq!(our_text.replace(", )", ")").trim_end(), np_text.trim_end());
    }

    #[test]
    fn wrong_shape_and_dtype_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.npy");
        let v = [Complex32::new(1.0, 2.0); 6];
        let e = write(&p, &[4], &v).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(!p.exists(), "nothing is written for a bad shape");
        assert!(write(&p, &[usize::MAX, 2], &v).is_err());
        write(&p, &[2, 3], &v).unwrap();
        assert_eq!(
            read::<f32>(&p).unwrap_err().kind(),
            io::ErrorKind::InvalidData
        );
        assert_eq!(
            read::<f64>(&p).unwrap_err().kind(),
            io::ErrorKind::InvalidData
        );
        std::fs::write(&p, &NUMPY_F4[..NUMPY_F4.len() - 2]).unwrap();
        assert!(read::<f32>(&p).is_err(), "truncated data");
        assert_eq!(
            read::<f32>(&dir.path().join("missing.npy"))
                .unwrap_err()
                .kind(),
            io::ErrorKind::NotFound
        );
    }
}
