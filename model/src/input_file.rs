//! Reading a file a user named, bounded: a config, a calibration, an RFT or α
//! table, a recording. Every such read goes through [`read_bounded`], so a
//! device (`/dev/zero`), an endless pipe or a file far larger than its kind
//! can be is refused with an error instead of filling memory.

use std::io::{Error, ErrorKind, Read};
use std::os::unix::fs::FileTypeExt;
use std::path::Path;

/// The largest text input (a config, a calibration, a table): 16 MiB.
pub const TEXT_FILE_LIMIT: u64 = 16 << 20;

/// The bytes of the file at `path`, at most `limit` of them. A character or
/// block device is refused; a pipe is read up to the limit; a larger input is
/// an error naming the limit (`ErrorKind::InvalidData`).
pub fn read_bounded(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let kind = file.metadata()?.file_type();
    if kind.is_char_device() || kind.is_block_device() {
        return Err(Error::new(ErrorKind::InvalidInput, "a device, not a file"));
    }
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(Error::new(
            ErrorKind::InvalidData,
            format!("larger than the {limit} bytes allowed for it"),
        ));
    }
    Ok(bytes)
}

/// [`read_bounded`] with [`TEXT_FILE_LIMIT`], as UTF-8 text.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_bounded(path, TEXT_FILE_LIMIT)?)
        .map_err(|e| Error::new(ErrorKind::InvalidData, e.utf8_error()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_is_refused_without_reading_it() {
        let err = read_text(Path::new("/dev/zero")).expect_err("refused");
        assert_eq!(err.kind(), ErrorKind::InvalidInput, "{err}");
    }

    #[test]
    fn a_file_over_the_limit_is_refused_and_one_at_it_read() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("f");
        std::fs::write(&path, [7u8; 10]).expect("write");
        assert_eq!(read_bounded(&path, 10).expect("at the limit").len(), 10);
        let err = read_bounded(&path, 9).expect_err("over");
        assert_eq!(err.kind(), ErrorKind::InvalidData);
        assert!(err.to_string().contains("9 bytes"), "{err}");
    }

    #[test]
    fn text_that_is_not_utf8_is_an_error() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("f");
        std::fs::write(&path, [0xff, 0xfe]).expect("write");
        assert_eq!(
            read_text(&path).expect_err("refused").kind(),
            ErrorKind::InvalidData
        );
    }
}
