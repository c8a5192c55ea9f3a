//! The protocol's framing on standard input and output, with a cap on what one message
//! may cost. `lsp-server`'s own stdio reader allocates whatever `Content-Length` a
//! header announces before reading a byte of the body, so one header (`Content-Length:
//! 99999999999`) aborted the process or took gigabytes; here a body is read as it
//! arrives, a header line is bounded, and a message announcing more than
//! [`MAX_MESSAGE_BYTES`] is skipped (read and dropped in small pieces) and answered with
//! a JSON-RPC error whose `id` is null, as JSON-RPC 2.0 answers a request it could not
//! read. The server then keeps serving. A body that is not JSON is answered the same
//! way (`-32700`). Input that cannot be framed at all (a header line with no
//! `Content-Length`, a length that is not a number, the input ending inside a message)
//! ends the server with an error, which `psg lsp` reports with exit code 2.

use std::io::{self, BufRead, Read, Write};

use crossbeam_channel::{Receiver, Sender};
use lsp_server::Message;
use serde_json::{json, Value};

/// The largest message body psg reads: far above any document (a 200,000-definition
/// model is 7 MB) and far below what would hurt the machine.
pub const MAX_MESSAGE_BYTES: usize = 64 << 20;

/// The longest header line: real headers are some 30 bytes.
const MAX_HEADER_LINE: usize = 1024;

/// At most this many header lines before the empty line.
const MAX_HEADER_LINES: usize = 32;

/// JSON-RPC's codes for a body that is not JSON and for one that is not a message.
const PARSE_ERROR: i64 = -32700;
const INVALID_REQUEST: i64 = -32600;

/// What reading one frame gave.
#[derive(Debug, PartialEq, Eq)]
pub enum Frame {
    /// A body within the cap.
    Body(Vec<u8>),
    /// A body longer than the cap: it was read and dropped.
    TooLarge(u64),
    /// The input ended between messages.
    End,
}

/// Input that cannot be framed: the stream cannot be resynchronised after it.
#[derive(Debug)]
pub enum FrameError {
    Io(io::Error),
    /// A header line that is too long, not `Name: value`, or not ended by CRLF.
    BadHeader(String),
    /// A header block without a usable `Content-Length`.
    NoLength,
    /// The input ended inside a header or a body.
    Truncated,
}

impl std::fmt::Display for FrameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FrameError::Io(error) => write!(f, "reading the client's messages: {error}"),
            FrameError::BadHeader(line) => write!(f, "malformed message header {line:?}"),
            FrameError::NoLength => write!(f, "a message header without a Content-Length"),
            FrameError::Truncated => write!(f, "the input ended inside a message"),
        }
    }
}

impl std::error::Error for FrameError {}

/// Reads one header line (without its CRLF), at most [`MAX_HEADER_LINE`] bytes;
/// `None` at the end of the input before any byte.
fn header_line(input: &mut impl BufRead) -> Result<Option<Vec<u8>>, FrameError> {
    let mut line = Vec::new();
    // One byte more than the limit, to tell a line at the limit from a longer one.
    let read = input.by_ref().take(MAX_HEADER_LINE as u64 + 2).read_until(b'\n', &mut line).map_err(FrameError::Io)?;
    if read == 0 {
        return Ok(None);
    }
    if !line.ends_with(b"\n") {
        return Err(if line.len() > MAX_HEADER_LINE {
            FrameError::BadHeader(format!("{}…", String::from_utf8_lossy(&line[..40.min(line.len())])))
        } else {
            FrameError::Truncated
        });
    }
    line.pop();
    if line.pop() != Some(b'\r') {
        return Err(FrameError::BadHeader(String::from_utf8_lossy(&line).into_owned()));
    }
    Ok(Some(line))
}

/// Reads one message's frame: the headers, then the body as it arrives (never more
/// than `cap` bytes held; a longer body is read and dropped).
pub fn read_frame(input: &mut impl BufRead, cap: usize) -> Result<Frame, FrameError> {
    let mut length: Option<u64> = None;
    let mut lines = 0;
    loop {
        let Some(line) = header_line(input)? else {
            return if lines == 0 { Ok(Frame::End) } else { Err(FrameError::Truncated) };
        };
        lines += 1;
        if line.is_empty() {
            break;
        }
        if lines > MAX_HEADER_LINES {
            return Err(FrameError::BadHeader("more than 32 header lines".to_string()));
        }
        let text = String::from_utf8_lossy(&line);
        let Some((name, value)) = text.split_once(':') else {
            return Err(FrameError::BadHeader(text.into_owned()));
        };
        if name.trim().eq_ignore_ascii_case("Content-Length") {
            length = Some(value.trim().parse::<u64>().map_err(|_| FrameError::BadHeader(text.to_string()))?);
        }
    }
    let length = length.ok_or(FrameError::NoLength)?;
    if length > cap as u64 {
        let skipped = io::copy(&mut input.by_ref().take(length), &mut io::sink()).map_err(FrameError::Io)?;
        return if skipped < length { Err(FrameError::Truncated) } else { Ok(Frame::TooLarge(length)) };
    }
    // Grown as bytes arrive, so a small body announcing a large length costs little.
    let mut body = Vec::new();
    input.by_ref().take(length).read_to_end(&mut body).map_err(FrameError::Io)?;
    if (body.len() as u64) < length {
        return Err(FrameError::Truncated);
    }
    Ok(Frame::Body(body))
}

/// A JSON-RPC error for a message that could not be read: its `id` is null.
fn unreadable(code: i64, message: String) -> Value {
    json!({ "jsonrpc": "2.0", "id": null, "error": { "code": code, "message": message } })
}

/// What the reader passes on: a message for the server, or an error to answer with.
pub enum Incoming {
    Message(Message),
    Unreadable(Value),
}

/// Reads messages from `input` until it ends or cannot be framed; each one goes to
/// `messages`, each error answer to `errors`. Stops after the `exit` notification.
pub fn read_messages(
    input: &mut impl BufRead,
    cap: usize,
    messages: &Sender<Message>,
    errors: &Sender<Value>,
) -> Result<(), FrameError> {
    loop {
        match read_incoming(input, cap)? {
            None => return Ok(()),
            Some(Incoming::Message(message)) => {
                let exit = matches!(&message, Message::Notification(n) if n.method == "exit");
                if messages.send(message).is_err() || exit {
                    return Ok(());
                }
            }
            Some(Incoming::Unreadable(answer)) => {
                if errors.send(answer).is_err() {
                    return Ok(());
                }
            }
        }
    }
}

/// One message, or the answer to a message that could not be read; `None` at the end.
pub fn read_incoming(input: &mut impl BufRead, cap: usize) -> Result<Option<Incoming>, FrameError> {
    Ok(Some(match read_frame(input, cap)? {
        Frame::End => return Ok(None),
        Frame::TooLarge(length) => Incoming::Unreadable(unreadable(
            INVALID_REQUEST,
            format!("psg lsp: a message of {length} bytes is over the limit of {cap} bytes; it was skipped"),
        )),
        Frame::Body(body) => match serde_json::from_slice::<Message>(&body) {
            Ok(message) => Incoming::Message(message),
            Err(error) => {
                let code = if serde_json::from_slice::<Value>(&body).is_ok() { INVALID_REQUEST } else { PARSE_ERROR };
                Incoming::Unreadable(unreadable(code, format!("psg lsp: not a JSON-RPC message: {error}")))
            }
        },
    }))
}

/// Writes the server's messages and the error answers to `output` until the server
/// closes its channel (error answers still waiting then are dropped: the session is
/// over).
pub fn write_messages(
    output: &mut impl Write,
    messages: &Receiver<Message>,
    errors: &Receiver<Value>,
) -> io::Result<()> {
    loop {
        crossbeam_channel::select! {
            recv(messages) -> message => match message {
                Ok(message) => message.write(output)?,
                Err(_) => return Ok(()),
            },
            recv(errors) -> answer => match answer {
                Ok(answer) => {
                    let body = answer.to_string();
                    write!(output, "Content-Length: {}\r\n\r\n{body}", body.len())?;
                    output.flush()?;
                }
                // The reader stopped; the server's messages go on until it closes.
                Err(_) => {
                    for message in messages.iter() {
                        message.write(output)?;
                    }
                    return Ok(());
                }
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(input: &[u8], cap: usize) -> Vec<Result<Frame, String>> {
        let mut reader = io::BufReader::new(input);
        let mut out = Vec::new();
        loop {
            match read_frame(&mut reader, cap) {
                Ok(Frame::End) => return out,
                Ok(frame) => out.push(Ok(frame)),
                Err(error) => {
                    out.push(Err(error.to_string()));
                    return out;
                }
            }
        }
    }

    #[test]
    fn frames_are_read_and_oversized_ones_skipped() {
        let input = b"Content-Length: 2\r\n\r\n{}content-length:3\r\nContent-Type: x\r\n\r\nabcContent-Length: 5\r\n\r\n12345Content-Length: 1\r\n\r\nz";
        assert_eq!(
            frames(input, 4),
            vec![
                Ok(Frame::Body(b"{}".to_vec())),
                Ok(Frame::Body(b"abc".to_vec())),
                Ok(Frame::TooLarge(5)),
                Ok(Frame::Body(b"z".to_vec()))
            ]
        );
    }

    #[test]
    fn a_huge_length_with_a_short_body_is_truncated_not_allocated() {
        let input = b"Content-Length: 18446744073709551615\r\n\r\n{}";
        assert_eq!(frames(input, MAX_MESSAGE_BYTES), vec![Err(FrameError::Truncated.to_string())]);
        let input = b"Content-Length: 60000000\r\n\r\n{}";
        assert_eq!(frames(input, MAX_MESSAGE_BYTES), vec![Err(FrameError::Truncated.to_string())]);
        let input = b"Content-Length: 99999999999999999999999\r\n\r\n{}";
        assert!(matches!(frames(input, MAX_MESSAGE_BYTES).as_slice(), [Err(_)]));
    }

    #[test]
    fn bad_headers_are_errors() {
        for input in [
            &b"Content-Length 2\r\n\r\n{}"[..],
            b"Content-Length: 2\n\n{}",
            b"X: y\r\n\r\n{}",
            b"Content-Length: -1\r\n\r\n",
        ] {
            assert!(matches!(frames(input, 100).as_slice(), [Err(_)]), "{:?}", String::from_utf8_lossy(input));
        }
        let long = [b"X: ".to_vec(), vec![b'a'; 5000], b"\r\n".to_vec()].concat();
        assert!(matches!(frames(&long, 100).as_slice(), [Err(_)]));
    }

    #[test]
    fn unreadable_bodies_are_answered_with_a_null_id() {
        let input = b"Content-Length: 3\r\n\r\n{x}Content-Length: 2\r\n\r\n[]";
        let mut reader = io::BufReader::new(&input[..]);
        for code in [PARSE_ERROR, INVALID_REQUEST] {
            match read_incoming(&mut reader, 100) {
                Ok(Some(Incoming::Unreadable(answer))) => {
                    assert_eq!(answer["id"], Value::Null);
                    assert_eq!(answer["error"]["code"], code);
                }
                _ => panic!("expected an error answer"),
            }
        }
    }

    proptest::proptest! {
        /// Any bytes: no panic, no body over the cap, and the reader always makes
        /// progress or stops.
        #[test]
        fn the_header_parser_survives_any_input(input in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300)) {
            let mut reader = io::BufReader::new(&input[..]);
            for _ in 0..=input.len() {
                match read_frame(&mut reader, 16) {
                    Ok(Frame::Body(body)) => proptest::prop_assert!(body.len() <= 16),
                    Ok(Frame::TooLarge(length)) => proptest::prop_assert!(length > 16),
                    Ok(Frame::End) | Err(_) => break,
                }
            }
        }

        /// Well-formed frames with any bodies and header spellings read back as
        /// written, with the oversized ones skipped.
        #[test]
        fn well_formed_frames_round_trip(
            bodies in proptest::collection::vec(proptest::collection::vec(proptest::prelude::any::<u8>(), 0..40), 0..6),
            spelling in 0..3usize,
        ) {
            let mut input = Vec::new();
            for body in &bodies {
                let header = ["Content-Length: ", "content-length:", "CONTENT-LENGTH:   "][spelling];
                input.extend_from_slice(format!("Content-Type: application/vscode-jsonrpc\r\n{header}{}\r\n\r\n", body.len()).as_bytes());
                input.extend_from_slice(body);
            }
            let expected: Vec<Result<Frame, String>> = bodies
                .iter()
                .map(|body| Ok(if body.len() > 20 { Frame::TooLarge(body.len() as u64) } else { Frame::Body(body.clone()) }))
                .collect();
            proptest::prop_assert_eq!(frames(&input, 20), expected);
        }
    }
}
