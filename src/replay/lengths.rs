//! Length checks on a record body before it goes to the MCAP parser. The
//! parser reserves memory for a string, byte array or chunk by the length
//! the file claims (up to 4 GB for a u32 length, more for a u64), before it
//! finds that the record is shorter: a damaged log could make the reader
//! abort on an allocation. Every length-prefixed field must fit in what is
//! left of its record, and a chunk may not claim to decompress to more
//! than [`MAX_CHUNK_BYTES`].

/// Largest uncompressed chunk accepted, bytes (slope writes 4 MiB chunks).
pub(crate) const MAX_CHUNK_BYTES: u64 = 1 << 30;

struct Cursor<'a> {
    body: &'a [u8],
    pos: usize,
}

impl Cursor<'_> {
    fn take(&mut self, n: u64, what: &str) -> Result<&[u8], String> {
        let left = self.body.len() - self.pos;
        if n > left as u64 {
            return Err(format!(
                "{what} claims {n} bytes, but only {left} remain in the record"
            ));
        }
        let s = &self.body[self.pos..self.pos + n as usize];
        self.pos += n as usize;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        let b = self.take(8, what)?;
        Ok(u64::from_le_bytes(b.try_into().unwrap_or_default()))
    }
    fn skip(&mut self, n: u64) -> Result<(), String> {
        self.take(n, "a fixed field").map(|_| ())
    }
    /// A string or byte array with a u32 length.
    fn bytes32(&mut self, what: &str) -> Result<(), String> {
        let n = self.u32(what)?;
        self.take(n.into(), what).map(|_| ())
    }
    /// A map with a u32 byte length; string pairs are checked one by one.
    fn map(&mut self, what: &str, strings: bool) -> Result<(), String> {
        let n = self.u32(what)?;
        let inner = self.take(n.into(), what)?;
        if strings {
            let mut c = Cursor {
                body: inner,
                pos: 0,
            };
            while c.pos < inner.len() {
                c.bytes32(what)?;
                c.bytes32(what)?;
            }
        }
        Ok(())
    }
}

/// Checks the length-prefixed fields of a record body (MCAP spec field order).
pub(crate) fn check_record(opcode: u8, body: &[u8]) -> Result<(), String> {
    let mut c = Cursor { body, pos: 0 };
    let name = |what: &str| format!("record 0x{opcode:02x}: {what}");
    match opcode {
        0x01 => {
            c.bytes32(&name("header profile"))?;
            c.bytes32(&name("header library"))?;
        }
        0x03 => {
            c.skip(2)?;
            c.bytes32(&name("schema name"))?;
            c.bytes32(&name("schema encoding"))?;
            c.bytes32(&name("schema data"))?;
        }
        0x04 => {
            c.skip(4)?;
            c.bytes32(&name("channel topic"))?;
            c.bytes32(&name("channel message encoding"))?;
            c.map(&name("channel metadata"), true)?;
        }
        0x06 => {
            c.skip(16)?;
            let size = c.u64(&name("chunk uncompressed size"))?;
            c.skip(4)?;
            c.bytes32(&name("chunk compression"))?;
            let n = c.u64(&name("chunk records"))?;
            c.take(n, &name("chunk records"))?;
            check_chunk_size(size)?;
        }
        0x07 => {
            c.skip(2)?;
            c.map(&name("message index entries"), false)?;
        }
        0x08 => {
            c.skip(32)?;
            c.map(&name("chunk index message index offsets"), false)?;
            c.skip(8)?;
            c.bytes32(&name("chunk index compression"))?;
            c.skip(8)?;
            check_chunk_size(c.u64(&name("chunk index uncompressed size"))?)?;
        }
        0x09 => {
            c.skip(16)?;
            c.bytes32(&name("attachment name"))?;
            c.bytes32(&name("attachment media type"))?;
            let n = c.u64(&name("attachment data"))?;
            c.take(n, &name("attachment data"))?;
        }
        0x0A => {
            c.skip(40)?;
            c.bytes32(&name("attachment index name"))?;
            c.bytes32(&name("attachment index media type"))?;
        }
        0x0B => {
            c.skip(42)?;
            c.map(&name("statistics channel counts"), false)?;
        }
        0x0C => {
            c.bytes32(&name("metadata name"))?;
            c.map(&name("metadata"), true)?;
        }
        0x0D => {
            c.skip(16)?;
            c.bytes32(&name("metadata index name"))?;
        }
        _ => {}
    }
    Ok(())
}

fn check_chunk_size(size: u64) -> Result<(), String> {
    if size > MAX_CHUNK_BYTES {
        return Err(format!(
            "a chunk claims {size} uncompressed bytes, more than the {MAX_CHUNK_BYTES} this reader accepts"
        ));
    }
    Ok(())
}

/// Checks every record of a summary section (`opcode, u64 length, body` each).
pub(crate) fn check_section(mut bytes: &[u8]) -> Result<(), String> {
    while bytes.len() >= 9 {
        let len = u64::from_le_bytes(bytes[1..9].try_into().unwrap_or_default());
        let Some(body) = usize::try_from(len)
            .ok()
            .and_then(|l| bytes.get(9..9usize.checked_add(l)?))
        else {
            // A cut record: the MCAP reader reports it.
            return Ok(());
        };
        check_record(bytes[0], body)?;
        bytes = &bytes[9 + body.len()..];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_string_longer_than_its_record_is_refused() {
        // Channel: id, schema id, topic of length 0xff000000 in a 12-byte record.
        let mut body = vec![1, 0, 1, 0];
        body.extend_from_slice(&0xff00_0000u32.to_le_bytes());
        body.extend_from_slice(b"/dem");
        let e = check_record(0x04, &body).unwrap_err();
        assert!(
            e.contains("claims 4278190080 bytes, but only 4 remain"),
            "{e}"
        );
        // The same record with a fitting topic passes.
        let mut ok = vec![1, 0, 1, 0];
        ok.extend_from_slice(&4u32.to_le_bytes());
        ok.extend_from_slice(b"/dem");
        ok.extend_from_slice(&0u32.to_le_bytes());
        ok.extend_from_slice(&0u32.to_le_bytes());
        assert_eq!(check_record(0x04, &ok), Ok(()));
    }
}
