//! Limits on what the loaders read, so that a hostile or mistaken input fails fast with
//! a message instead of exhausting memory or blocking.
//!
//! Every file the workspace reads as input (model files of every format, scenario files,
//! `cdpr qp` problems) goes through [`read_input_file`], which refuses
//!
//! * a path that is not a regular file (a FIFO, a socket, a device), before opening it:
//!   opening a FIFO blocks until some other process writes to it, which may be never;
//! * a file longer than the limit, with its measured size and the limit.
//!
//! The XML importers also cap the text that entity references may add to a document
//! ([`MAX_ENTITY_EXPANSION_BYTES`]): a small file can declare one large entity and
//! reference it many times, and the parser would build the whole expansion in memory;
//! and the depth to which elements nest ([`MAX_XML_DEPTH`]).
//!
//! ```
//! use cdpr_model::limits::{MAX_INPUT_BYTES, read_input_file};
//! let dir = std::env::temp_dir().join(format!("cdpr-limits-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! let file = dir.join("small.toml");
//! std::fs::write(&file, "name = 'x'\n")?;
//! assert_eq!(read_input_file(&file, MAX_INPUT_BYTES)?, "name = 'x'\n");
//! // Four bytes are more than a limit of three, and the message says both.
//! let err = read_input_file(&file, 3).unwrap_err();
//! assert_eq!(err.kind(), std::io::ErrorKind::FileTooLarge);
//! assert!(err.to_string().contains("limit of 3 bytes"), "{err}");
//! // A directory is not a file to read.
//! assert_eq!(read_input_file(&dir, 3).unwrap_err().kind(), std::io::ErrorKind::InvalidInput);
//! std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), std::io::Error>(())
//! ```

use std::format;
use std::io::{self, Read};
use std::path::Path;
use std::string::String;

/// The largest input file read (bytes): 16 MiB. The largest model files in use are a few
/// hundred kilobytes; a mesh, the one large thing a robot description can hold, is a
/// separate file that no loader reads.
pub const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

/// The most text (bytes) that XML entity references may add to a document: 1 MiB. Files
/// in use declare no entities, or a few short ones.
pub const MAX_ENTITY_EXPANSION_BYTES: u64 = 1024 * 1024;

/// The deepest nesting of XML elements read: 64 levels. Robot files nest a handful; one
/// of the XML libraries recurses once per level, and a file nested a hundred thousand
/// levels deep would overflow its stack.
pub const MAX_XML_DEPTH: usize = 64;

/// What kind of thing a path that is not a regular file is, for the message.
fn kind_of(file_type: std::fs::FileType) -> &'static str {
    if file_type.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if file_type.is_socket() {
            return "a socket";
        }
        if file_type.is_block_device() || file_type.is_char_device() {
            return "a device";
        }
    }
    "not a regular file"
}

fn not_regular(file_type: std::fs::FileType) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{}, not a regular file: only regular files are read", kind_of(file_type)),
    )
}

/// Reads the UTF-8 text of the regular file at `path`, at most `limit` bytes.
///
/// The file type is checked on the path's metadata before the file is opened, and the
/// size both there and while reading (a file may grow, and some report a size of 0).
///
/// # Errors
/// [`io::ErrorKind::InvalidInput`] when the path is not a regular file (a directory, a
/// FIFO, a socket, a device), [`io::ErrorKind::FileTooLarge`] when it holds more than
/// `limit` bytes, with the size and the limit in the message; the errors of opening and
/// reading, and [`io::ErrorKind::InvalidData`] for text that is not UTF-8.
pub fn read_input_file(path: &Path, limit: u64) -> io::Result<String> {
    let metadata = std::fs::metadata(path)?;
    if !metadata.is_file() {
        return Err(not_regular(metadata.file_type()));
    }
    if metadata.len() > limit {
        return Err(io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!(
                "{} bytes, more than the limit of {limit} bytes for an input file",
                metadata.len()
            ),
        ));
    }
    let file = std::fs::File::open(path)?;
    let mut text = String::new();
    file.take(limit.saturating_add(1)).read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        // Larger than its metadata said: it grew, or it is a file that reports no size.
        return Err(io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!("more than the limit of {limit} bytes for an input file"),
        ));
    }
    Ok(text)
}
