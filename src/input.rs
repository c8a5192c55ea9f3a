//! Reading input files with a bound: a model, a certificate or a controller is text
//! of some megabytes, and reading `/dev/zero`, a pipe that never ends or a huge file by
//! mistake must fail with a clear error, not take the machine's memory.

use std::io::Read;
use std::path::Path;

/// The largest input psg reads: 64 MiB, some ten times a model of 200,000 definitions.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// The text of `path`, if it is at most [`MAX_INPUT_BYTES`] long and UTF-8. Reads at
/// most one byte past the bound, whatever the file is (a device or a pipe has no
/// length to ask first).
pub fn read_text(path: &Path) -> std::io::Result<String> {
    read_text_bounded(path, MAX_INPUT_BYTES)
}

/// [`read_text`] with the bound given.
pub fn read_text_bounded(path: &Path, limit: u64) -> std::io::Result<String> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("it is larger than {} MiB, the most psg reads", limit >> 20),
        ));
    }
    String::from_utf8(bytes)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "stream did not contain valid UTF-8"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_over_the_bound_is_refused_and_one_at_it_is_read() {
        let dir = std::env::temp_dir().join(format!("psg-input-test-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("big.psg");
        let written = std::fs::write(&path, vec![b' '; 3 << 20]);
        assert!(written.is_ok(), "{written:?}");
        let refused = read_text_bounded(&path, 2 << 20);
        assert!(refused.as_ref().is_err_and(|e| e.to_string().contains("larger than 2 MiB")), "{refused:?}");
        assert_eq!(read_text_bounded(&path, 3 << 20).map(|text| text.len()).ok(), Some(3 << 20));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
