//! A check of a file's HDF5 global heaps before the HDF5 library reads it. The library's
//! global-heap decoder loops for ever on one kind of damage: an object of index 0 and
//! size 0 inside a collection does not advance the decoder (found by the fuzz suite
//! with flipped bytes; variable-length strings — the configuration, session and random
//! state texts of a run file — live in global heaps). The check walks every collection
//! as the decoder would and refuses the file, naming the offset, where it would stop
//! advancing. Layout (HDF5 file format, global heap): signature `GCOL`, version 1, three
//! reserved bytes, the collection size (8 bytes, at least 4096), then objects of a
//! 16-byte header (index u16, references u16, 4 reserved, size u64) and their data
//! padded to 8 bytes.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::error::{Error, Result};

/// Size of a heap object's header, bytes (8-byte lengths, as colloidem's files have).
const OBJECT_HEADER: usize = 16;
/// Smallest collection the library writes, bytes.
const MIN_COLLECTION: usize = 4096;
/// Largest collection checked, bytes (the library writes 4 KiB up to the size of the
/// largest text; a larger "collection" is raw data that happens to read `GCOL`).
const MAX_COLLECTION: usize = 1 << 28;
/// Bytes read at a time while looking for collections.
const CHUNK: usize = 1 << 22;

/// Refuses the file at `path` if one of its global heap collections would make the
/// HDF5 decoder loop; any other damage is left to the library, which reports it.
pub fn check_global_heaps(path: &Path) -> Result<()> {
    let io = |e: std::io::Error| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let mut file = File::open(path).map_err(io)?;
    for start in signatures(&mut file).map_err(io)? {
        let mut head = [0u8; 16];
        file.seek(SeekFrom::Start(start)).map_err(io)?;
        if file.read_exact(&mut head).is_err() {
            continue;
        }
        // version 1 and zero reserved bytes: a real collection, not "GCOL" in raw data
        let size = u64::from_le_bytes(head[8..16].try_into().unwrap_or_default()) as usize;
        if head[4] != 1
            || head[5..8] != [0, 0, 0]
            || !(MIN_COLLECTION..=MAX_COLLECTION).contains(&size)
        {
            continue;
        }
        let mut collection = vec![0u8; size];
        file.seek(SeekFrom::Start(start)).map_err(io)?;
        if file.read_exact(&mut collection).is_err() {
            continue; // runs past the end: the library reports it
        }
        if let Some(object) = stuck_object(&collection) {
            return Err(Error::Invalid {
                parameter: format!("run file {}", path.display()),
                reason: format!(
                    "damaged: the HDF5 global heap at byte {start} has an empty object at byte {} \
                     (the file's texts cannot be read)",
                    start + object as u64
                ),
            });
        }
    }
    Ok(())
}

/// The offsets of every `GCOL` in the file.
fn signatures(file: &mut File) -> std::io::Result<Vec<u64>> {
    let mut found = Vec::new();
    let mut buf = vec![0u8; CHUNK + 3];
    let (mut base, mut carried) = (0u64, 0usize);
    loop {
        let n = file.read(&mut buf[carried..])?;
        if n == 0 {
            return Ok(found);
        }
        let filled = carried + n;
        for (k, w) in buf[..filled].windows(4).enumerate() {
            if w == b"GCOL" {
                found.push(base + k as u64);
            }
        }
        // keep the last three bytes: a signature may straddle two reads
        let keep = filled.min(3);
        buf.copy_within(filled - keep..filled, 0);
        base += (filled - keep) as u64;
        carried = keep;
    }
}

/// Where, in a collection (from its signature on), the decoder would stop advancing.
fn stuck_object(c: &[u8]) -> Option<usize> {
    let end = c.len();
    let mut p = 16;
    while p + OBJECT_HEADER <= end {
        let idx = u16::from_le_bytes([c[p], c[p + 1]]);
        let len = u64::from_le_bytes(c[p + 8..p + 16].try_into().ok()?) as usize;
        let need = if idx > 0 {
            OBJECT_HEADER.saturating_add(len.saturating_add(7) & !7)
        } else {
            len
        };
        if need == 0 {
            return Some(p);
        }
        if need > end - p {
            return None; // an overrun: the library reports it
        }
        p += need;
    }
    None // the trailing free space
}

#[cfg(test)]
mod tests {
    use super::*;

    fn collection() -> Vec<u8> {
        let mut c = vec![0u8; 4096];
        c[..4].copy_from_slice(b"GCOL");
        c[4] = 1;
        c[8..16].copy_from_slice(&4096u64.to_le_bytes());
        // object 1: 5 bytes of data (padded to 8)
        c[16..18].copy_from_slice(&1u16.to_le_bytes());
        c[24..32].copy_from_slice(&5u64.to_le_bytes());
        // the free space (object 0) takes the rest
        c[48..56].copy_from_slice(&((4096 - 40) as u64).to_le_bytes());
        c
    }

    /// A collection of one object and the free space is sound; with the free space's
    /// size zeroed it stops at that object, and the file is refused naming both offsets;
    /// "GCOL" in raw data (another version) is ignored. Found across a read boundary.
    #[test]
    fn an_empty_object_inside_a_collection_is_refused() {
        assert_eq!(stuck_object(&collection()), None);
        let mut bad = collection();
        bad[48..56].copy_from_slice(&0u64.to_le_bytes());
        assert_eq!(stuck_object(&bad), Some(40));

        let path = std::env::temp_dir().join(format!("colloidem-heap-{}.bin", std::process::id()));
        let offset = CHUNK - 2; // the signature straddles the first read
        let mut file = vec![7u8; offset];
        file.extend_from_slice(&bad);
        std::fs::write(&path, &file).unwrap();
        let message = check_global_heaps(&path).unwrap_err().to_string();
        assert!(
            message.contains(&format!("heap at byte {offset}")),
            "{message}"
        );
        assert!(
            message.contains(&format!("object at byte {}", offset + 40)),
            "{message}"
        );
        file[offset + 4] = 2;
        std::fs::write(&path, &file).unwrap();
        assert!(check_global_heaps(&path).is_ok());
        std::fs::remove_file(&path).unwrap();
    }
}
