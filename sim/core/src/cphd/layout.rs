//! The binary layout of a CPHD 1.0.1 file: the header's key-value block, the block
//! offsets, and the per-vector parameter (PVP) record twin writes.
//!
//! ```text
//! CPHD/1.0.1\n                          file type and version
//! KEY := VALUE\n ...                    the header's key-value pairs (ASCII)
//! \f\n                                  section terminator
//! (zeros up to XML_BLOCK_BYTE_OFFSET)
//! XML (XML_BLOCK_SIZE bytes) \f\n       the metadata, then a section terminator
//! (zeros up to PVP_BLOCK_BYTE_OFFSET)
//! PVP block                             NumVectors records of NumBytesPVP bytes, big-endian
//! (zeros up to SIGNAL_BLOCK_BYTE_OFFSET)
//! signal block                          NumVectors x NumSamples CF8 (big-endian f32 re, im)
//! ```
//!
//! Every block starts on a multiple of [`ALIGN`] bytes (as sarpy's writer places them).

use std::collections::BTreeMap;

/// The CPHD version twin writes.
pub const VERSION: &str = "1.0.1";
/// The XML namespace of CPHD 1.0.1.
pub const NAMESPACE: &str = "http://api.nsgreg.nga.mil/schema/cphd/1.0.1";
/// The section terminator: form feed, line feed.
pub const TERMINATOR: &[u8] = b"\x0c\n";
/// Blocks start on multiples of this many bytes.
pub const ALIGN: u64 = 64;
/// Bytes of one PVP word (every PVP offset and size counts 8-byte words).
pub const WORD: usize = 8;

/// The PVPs twin writes, in file order: name, size in words, format. Each starts where
/// the one before ends, so the record is 28 words (224 bytes).
pub const PVP_FIELDS: &[(&str, usize, &str)] = &[
    ("TxTime", 1, "F8"),
    ("TxPos", 3, XYZ),
    ("TxVel", 3, XYZ),
    ("RcvTime", 1, "F8"),
    ("RcvPos", 3, XYZ),
    ("RcvVel", 3, XYZ),
    ("SRPPos", 3, XYZ),
    ("aFDOP", 1, "F8"),
    ("aFRR1", 1, "F8"),
    ("aFRR2", 1, "F8"),
    ("FX1", 1, "F8"),
    ("FX2", 1, "F8"),
    ("TOA1", 1, "F8"),
    ("TOA2", 1, "F8"),
    ("TDTropoSRP", 1, "F8"),
    ("SC0", 1, "F8"),
    ("SCSS", 1, "F8"),
    ("SIGNAL", 1, "I8"),
];

/// The format of a three-vector PVP.
pub const XYZ: &str = "X=F8;Y=F8;Z=F8;";

/// The PVP fields with their offsets (words): (name, offset, size, format).
pub fn pvp_offsets() -> Vec<(&'static str, usize, usize, &'static str)> {
    let mut at = 0;
    PVP_FIELDS
        .iter()
        .map(|&(name, size, format)| {
            let o = at;
            at += size;
            (name, o, size, format)
        })
        .collect()
}

/// Bytes of one PVP record as twin writes it.
pub fn pvp_record_bytes() -> usize {
    PVP_FIELDS.iter().map(|f| f.1).sum::<usize>() * WORD
}

/// Where the blocks are: (byte offset, size in bytes) each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Blocks {
    /// The XML block (its size excludes the terminator after it).
    pub xml: (u64, u64),
    /// The PVP block.
    pub pvp: (u64, u64),
    /// The signal block.
    pub signal: (u64, u64),
}

impl Blocks {
    /// Bytes of the whole file.
    pub fn file_len(&self) -> u64 {
        self.signal.0 + self.signal.1
    }
}

fn align(n: u64) -> u64 {
    n.div_ceil(ALIGN) * ALIGN
}

/// The header's text for `b`, terminator included.
pub fn header_text(b: &Blocks) -> String {
    format!(
        "CPHD/{VERSION}\n\
         XML_BLOCK_SIZE := {}\n\
         XML_BLOCK_BYTE_OFFSET := {}\n\
         PVP_BLOCK_SIZE := {}\n\
         PVP_BLOCK_BYTE_OFFSET := {}\n\
         SIGNAL_BLOCK_SIZE := {}\n\
         SIGNAL_BLOCK_BYTE_OFFSET := {}\n\
         CLASSIFICATION := UNCLASSIFIED\n\
         RELEASE_INFO := UNRESTRICTED\n\x0c\n",
        b.xml.1, b.xml.0, b.pvp.1, b.pvp.0, b.signal.1, b.signal.0
    )
}

/// Place blocks of the given sizes (bytes) after the header. The header's length depends
/// on the offsets it names, so the XML offset is grown until the header fits before it.
pub fn layout(xml_len: u64, pvp_len: u64, signal_len: u64) -> Blocks {
    let place = |xml_at: u64| {
        let pvp_at = align(xml_at + xml_len + TERMINATOR.len() as u64);
        let signal_at = align(pvp_at + pvp_len);
        Blocks {
            xml: (xml_at, xml_len),
            pvp: (pvp_at, pvp_len),
            signal: (signal_at, signal_len),
        }
    };
    let mut b = place(ALIGN);
    while header_text(&b).len() as u64 > b.xml.0 {
        b = place(b.xml.0 + ALIGN);
    }
    b
}

/// A parsed header: the version after `CPHD/`, the key-value pairs, and where the header
/// ends (the byte after its terminator).
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// The version string (`1.0.1`).
    pub version: String,
    /// The key-value pairs.
    pub fields: BTreeMap<String, String>,
    /// Bytes of the header, terminator included.
    pub len: usize,
}

/// Longest header read (bytes): a real one has ~10 short lines.
const MAX_HEADER: usize = 64 * 1024;

/// Parse the header at the start of `bytes`; the error says what is wrong.
pub fn parse_header(bytes: &[u8]) -> Result<Header, String> {
    let end = bytes.len().min(MAX_HEADER);
    let mut lines = bytes[..end].split_inclusive(|&b| b == b'\n');
    let first = lines.next().unwrap_or_default();
    let version = std::str::from_utf8(first)
        .ok()
        .and_then(|l| l.strip_prefix("CPHD/"))
        .map(|v| v.trim_end().to_string())
        .ok_or("not a CPHD file: it does not start with \"CPHD/\"")?;
    let mut len = first.len();
    let mut fields = BTreeMap::new();
    for line in lines {
        len += line.len();
        if line == TERMINATOR {
            return Ok(Header {
                version,
                fields,
                len,
            });
        }
        let text = std::str::from_utf8(line)
            .map_err(|_| format!("header line {} is not text", fields.len() + 2))?;
        let (k, v) = text
            .trim_end()
            .split_once(" := ")
            .ok_or_else(|| format!("header line {:?} is not KEY := VALUE", text.trim_end()))?;
        fields.insert(k.trim().to_string(), v.trim().to_string());
    }
    Err("the header has no section terminator (\\f\\n): truncated or not CPHD".into())
}

impl Header {
    /// The unsigned number under `key`.
    pub fn number(&self, key: &str) -> Result<u64, String> {
        let v = self
            .fields
            .get(key)
            .ok_or_else(|| format!("the header has no {key}"))?;
        v.parse()
            .map_err(|_| format!("header {key} := {v:?} is not a byte count"))
    }

    /// The block at `(KEY_BYTE_OFFSET, KEY_SIZE)` for block name `name` ("XML", "PVP",
    /// "SIGNAL").
    pub fn block(&self, name: &str) -> Result<(u64, u64), String> {
        let size = match name {
            "XML" => "XML_BLOCK_SIZE".to_string(),
            n => format!("{n}_BLOCK_SIZE"),
        };
        Ok((
            self.number(&format!("{name}_BLOCK_BYTE_OFFSET"))?,
            self.number(&size)?,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pvp_record_is_28_contiguous_words_in_schema_order() {
        let o = pvp_offsets();
        assert_eq!(pvp_record_bytes(), 224);
        // Offsets from CPHD 1.0.1's PVPType sequence, each field after the one before.
        let want = [
            ("TxTime", 0),
            ("TxPos", 1),
            ("TxVel", 4),
            ("RcvTime", 7),
            ("RcvPos", 8),
            ("RcvVel", 11),
            ("SRPPos", 14),
            ("aFDOP", 17),
            ("aFRR1", 18),
            ("aFRR2", 19),
            ("FX1", 20),
            ("FX2", 21),
            ("TOA1", 22),
            ("TOA2", 23),
            ("TDTropoSRP", 24),
            ("SC0", 25),
            ("SCSS", 26),
            ("SIGNAL", 27),
        ];
        let got: Vec<(&str, usize)> = o.iter().map(|f| (f.0, f.1)).collect();
        assert_eq!(got, want);
        assert!(o.iter().all(|f| (f.2 == 3) == (f.3 == XYZ)));
    }

    #[test]
    fn blocks_are_aligned_and_follow_each_other() {
        for (x, p, s) in [(1, 224, 512), (5000, 224 * 4360, 8 * 64 * 4360), (63, 0, 0)] {
            let b = layout(x, p, s);
            let h = header_text(&b);
            assert!(h.len() as u64 <= b.xml.0, "header overlaps the XML");
            for (at, _) in [b.xml, b.pvp, b.signal] {
                assert_eq!(at % ALIGN, 0);
            }
            assert!(
                b.xml.0 + x + 2 <= b.pvp.0,
                "XML and terminator before the PVPs"
            );
            assert!(b.pvp.0 + p <= b.signal.0);
            assert_eq!(b.file_len(), b.signal.0 + s);
        }
    }

    #[test]
    fn header_round_trips_and_ends_with_the_terminator() {
        let b = layout(1234, 224 * 3, 8 * 16 * 3);
        let h = header_text(&b);
        assert!(h.starts_with("CPHD/1.0.1\nXML_BLOCK_SIZE := 1234\n"));
        assert!(h.ends_with("RELEASE_INFO := UNRESTRICTED\n\x0c\n"));
        let mut bytes = h.clone().into_bytes();
        bytes.extend_from_slice(b"<?xml");
        let p = parse_header(&bytes).unwrap();
        assert_eq!(p.version, "1.0.1");
        assert_eq!(p.len, h.len());
        assert_eq!(p.block("XML").unwrap(), b.xml);
        assert_eq!(p.block("PVP").unwrap(), b.pvp);
        assert_eq!(p.block("SIGNAL").unwrap(), b.signal);
        assert_eq!(p.fields["CLASSIFICATION"], "UNCLASSIFIED");
    }

    #[test]
    fn bad_headers_say_why() {
        let e = |b: &[u8]| parse_header(b).unwrap_err();
        assert!(e(b"\x89PNG\r\n").contains("does not start with"));
        assert!(e(b"CPHD/1.0.1\nXML_BLOCK_SIZE := 1\n").contains("no section terminator"));
        assert!(e(b"CPHD/1.0.1\nXML_BLOCK_SIZE = 1\n\x0c\n").contains("KEY := VALUE"));
        let h = parse_header(b"CPHD/1.0.1\nPVP_BLOCK_SIZE := x\n\x0c\n").unwrap();
        assert!(
            h.number("PVP_BLOCK_SIZE")
                .unwrap_err()
                .contains("not a byte count")
        );
        assert!(
            h.block("XML")
                .unwrap_err()
                .contains("no XML_BLOCK_BYTE_OFFSET")
        );
    }
}
