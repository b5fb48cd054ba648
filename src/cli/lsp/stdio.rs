//! Framed JSON-RPC over stdin and stdout (`Content-Length` headers), on two threads, as
//! `lsp_server::Connection::stdio` does, except that a malformed message is logged and
//! skipped instead of ending the server: only the end of stdin ends the reader.

use std::io::{BufRead, Read, Write};

use crossbeam_channel::{Receiver, Sender};
use lsp_server::{Connection, Message};

/// The largest message read, in bytes: a larger one is read and dropped in pieces, so a
/// hostile `Content-Length` never allocates.
const MAX_MESSAGE: usize = 64 << 20;

/// A connection over this process's stdin and stdout, and the two threads behind it.
pub fn connection() -> (
    Connection,
    std::thread::JoinHandle<()>,
    std::thread::JoinHandle<()>,
) {
    let (to_server, receiver) = crossbeam_channel::unbounded::<Message>();
    let (sender, from_server) = crossbeam_channel::unbounded::<Message>();
    let reader = std::thread::spawn(move || {
        let stdin = std::io::stdin();
        read_loop(&mut stdin.lock(), &to_server);
    });
    let writer = std::thread::spawn(move || write_loop(&from_server));
    (Connection { sender, receiver }, reader, writer)
}

/// Reads messages until the end of `input` (or the server hangs up).
pub fn read_loop(input: &mut dyn BufRead, to_server: &Sender<Message>) {
    loop {
        match read_message(input) {
            Ok(Some(Ok(msg))) => {
                if to_server.send(msg).is_err() {
                    return;
                }
            }
            Ok(Some(Err(e))) => eprintln!("fcmsim lsp: skipped a malformed message: {e}"),
            Ok(None) => return,
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return,
            Err(e) => {
                eprintln!("fcmsim lsp: cannot read stdin: {e}");
                return;
            }
        }
    }
}

fn write_loop(from_server: &Receiver<Message>) {
    let stdout = std::io::stdout();
    for msg in from_server {
        let mut out = stdout.lock();
        if let Err(e) = msg.write(&mut out) {
            eprintln!("fcmsim lsp: cannot write stdout: {e}");
            return;
        }
        let _ = out.flush();
    }
}

/// One framed message: `None` at the end of the input, `Some(Err)` for a frame whose
/// headers or body are not a JSON-RPC message (the frame is consumed, so the next one
/// reads).
fn read_message(input: &mut dyn BufRead) -> std::io::Result<Option<Result<Message, String>>> {
    let mut size: Option<usize> = None;
    let mut bad_header = None;
    let mut line = String::new();
    let mut any = false;
    loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            return Ok(if any {
                Some(Err("the input ended inside a message's headers".to_string()))
            } else {
                None
            });
        }
        any = true;
        let l = line.trim_end_matches(['\r', '\n']);
        if l.is_empty() {
            if size.is_none() && bad_header.is_none() {
                // A stray blank line between messages.
                any = false;
                continue;
            }
            break;
        }
        match l.split_once(':') {
            Some((name, value)) if name.trim().eq_ignore_ascii_case("content-length") => {
                match value.trim().parse::<usize>() {
                    Ok(n) => size = Some(n),
                    Err(_) => bad_header = Some(format!("bad Content-Length `{}`", value.trim())),
                }
            }
            Some(_) => {}
            None => bad_header = Some(format!("malformed header {l:?}")),
        }
    }
    let Some(size) = size else {
        return Ok(Some(Err(
            bad_header.unwrap_or_else(|| "no Content-Length".to_string())
        )));
    };
    if size > MAX_MESSAGE {
        std::io::copy(&mut input.take(size as u64), &mut std::io::sink())?;
        return Ok(Some(Err(format!(
            "a message of {size} bytes, over the limit of {MAX_MESSAGE}"
        ))));
    }
    let mut body = vec![0; size];
    input.read_exact(&mut body)?;
    if let Some(h) = bad_header {
        return Ok(Some(Err(h)));
    }
    Ok(Some(
        serde_json::from_slice::<Message>(&body)
            .map_err(|e| format!("not a JSON-RPC message: {e}")),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_malformed_frame_is_skipped() {
        let good = r#"{"jsonrpc":"2.0","method":"exit"}"#;
        let input = format!(
            "Content-Length: 5\r\n\r\n{{nope\r\nContent-Length: {}\r\n\r\n{good}",
            good.len()
        );
        let (tx, rx) = crossbeam_channel::unbounded();
        read_loop(&mut input.as_bytes(), &tx);
        let got: Vec<Message> = rx.try_iter().collect();
        assert_eq!(got.len(), 1);
        assert!(matches!(&got[0], Message::Notification(n) if n.method == "exit"));
    }
}
