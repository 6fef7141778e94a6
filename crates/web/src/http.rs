//! The HTTP side of the page: one request head read within bounds and parsed (httparse), the
//! answers (the page's embedded files, the status JSON, errors), and the WebSocket handshake's
//! checks and reply.

use tokio::io::{AsyncRead, AsyncReadExt as _, AsyncWrite, AsyncWriteExt as _};

/// The largest request head read, bytes.
pub const MAX_HEAD: usize = 8 * 1024;
/// Headers parsed at most.
const MAX_HEADERS: usize = 32;

/// The page (`GET /`).
pub const INDEX_HTML: &str = include_str!("../assets/index.html");
/// Its script (`GET /app.js`).
pub const APP_JS: &str = include_str!("../assets/app.js");
/// Its style (`GET /style.css`).
pub const STYLE_CSS: &str = include_str!("../assets/style.css");

/// A request's head: what the server looks at.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Head {
    /// `GET`, `POST`, …
    pub method: String,
    /// The path, without the query.
    pub path: String,
    /// `Host`.
    pub host: Option<String>,
    /// `Origin`.
    pub origin: Option<String>,
    /// Whether `Connection` has `upgrade` and `Upgrade` is `websocket`.
    pub upgrade: bool,
    /// `Sec-WebSocket-Key`.
    pub ws_key: Option<String>,
    /// `Sec-WebSocket-Version`.
    pub ws_version: Option<String>,
}

/// Why a head could not be read.
#[derive(Debug, thiserror::Error)]
pub enum HeadError {
    /// The connection failed or closed early.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// More than [`MAX_HEAD`] bytes without the end of the head.
    #[error("request head longer than {MAX_HEAD} bytes")]
    TooLong,
    /// Not HTTP/1.x.
    #[error("not an HTTP request: {0}")]
    Parse(String),
}

/// Parses a complete head; `Ok(None)` if `bytes` does not yet hold all of it.
pub fn parse_head(bytes: &[u8]) -> Result<Option<Head>, HeadError> {
    let mut headers = [httparse::EMPTY_HEADER; MAX_HEADERS];
    let mut req = httparse::Request::new(&mut headers);
    match req.parse(bytes) {
        Ok(httparse::Status::Partial) => Ok(None),
        Err(e) => Err(HeadError::Parse(e.to_string())),
        Ok(httparse::Status::Complete(_)) => {
            let text = |v: &[u8]| String::from_utf8_lossy(v).trim().to_owned();
            let mut head = Head {
                method: req.method.unwrap_or_default().to_owned(),
                path: req
                    .path
                    .unwrap_or("/")
                    .split('?')
                    .next()
                    .unwrap_or("/")
                    .to_owned(),
                ..Head::default()
            };
            let (mut connection_upgrade, mut upgrade_ws) = (false, false);
            for h in req.headers.iter() {
                let value = text(h.value);
                match h.name.to_ascii_lowercase().as_str() {
                    "host" => head.host = Some(value),
                    "origin" => head.origin = Some(value),
                    "connection" => {
                        connection_upgrade = value
                            .split(',')
                            .any(|t| t.trim().eq_ignore_ascii_case("upgrade"))
                    }
                    "upgrade" => upgrade_ws = value.eq_ignore_ascii_case("websocket"),
                    "sec-websocket-key" => head.ws_key = Some(value),
                    "sec-websocket-version" => head.ws_version = Some(value),
                    _ => {}
                }
            }
            head.upgrade = connection_upgrade && upgrade_ws;
            Ok(Some(head))
        }
    }
}

/// Reads one request head, at most [`MAX_HEAD`] bytes. Bytes after the head (a body, which no
/// request here has) are not read on purpose: the caller answers and closes, or upgrades.
pub async fn read_head<S: AsyncRead + Unpin>(stream: &mut S) -> Result<Head, HeadError> {
    let mut buf = vec![0u8; MAX_HEAD];
    let mut filled = 0;
    loop {
        let n = stream.read(&mut buf[filled..]).await?;
        if n == 0 {
            return Err(HeadError::Io(std::io::ErrorKind::UnexpectedEof.into()));
        }
        filled += n;
        if let Some(head) = parse_head(&buf[..filled])? {
            return Ok(head);
        }
        if filled == MAX_HEAD {
            return Err(HeadError::TooLong);
        }
    }
}

/// Writes a complete response and closes the connection.
pub async fn respond<S: AsyncWrite + Unpin>(
    stream: &mut S,
    status: &str,
    content_type: &str,
    body: &[u8],
) -> std::io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n\
         Content-Security-Policy: default-src 'self'; connect-src 'self'\r\n\
         Connection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes()).await?;
    stream.write_all(body).await?;
    stream.flush().await?;
    stream.shutdown().await
}

/// A plain-text error response.
pub async fn error<S: AsyncWrite + Unpin>(
    stream: &mut S,
    status: &str,
    why: &str,
) -> std::io::Result<()> {
    respond(stream, status, "text/plain; charset=utf-8", why.as_bytes()).await
}

/// The 101 answer to a WebSocket request, or why it is not one.
pub fn upgrade_response(head: &Head) -> Result<String, &'static str> {
    if !head.upgrade {
        return Err("expected a WebSocket upgrade (Connection: Upgrade, Upgrade: websocket)");
    }
    if head.ws_version.as_deref() != Some("13") {
        return Err("WebSocket version 13 only");
    }
    let key = head.ws_key.as_deref().ok_or("no Sec-WebSocket-Key")?;
    let accept = tokio_tungstenite::tungstenite::handshake::derive_accept_key(key.as_bytes());
    Ok(format!(
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Accept: {accept}\r\n\r\n"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_head_is_parsed_when_complete() {
        let req = b"GET /ws?x=1 HTTP/1.1\r\nHost: 127.0.0.1:8040\r\nOrigin: http://127.0.0.1:8040\r\n\
                    Connection: keep-alive, Upgrade\r\nUpgrade: websocket\r\n\
                    Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
        assert!(parse_head(&req[..20]).unwrap().is_none());
        let head = parse_head(req).unwrap().unwrap();
        assert_eq!((head.method.as_str(), head.path.as_str()), ("GET", "/ws"));
        assert_eq!(head.host.as_deref(), Some("127.0.0.1:8040"));
        assert!(head.upgrade);
        // RFC 6455's example key and its accept value.
        let r = upgrade_response(&head).unwrap();
        assert!(
            r.contains("Sec-WebSocket-Accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo="),
            "{r}"
        );
        let plain = parse_head(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n")
            .unwrap()
            .unwrap();
        assert!(!plain.upgrade && upgrade_response(&plain).is_err());
        assert!(parse_head(b"\x16\x03\x01 TLS hello\r\n\r\n").is_err());
    }

    #[test]
    fn the_page_is_embedded_and_names_its_parts() {
        for id in [
            "demonstrate",
            "learn",
            "replay",
            "hold",
            "omega",
            "\"r\"",
            "\"g\"",
        ] {
            assert!(INDEX_HTML.contains(id), "{id}");
        }
        assert!(INDEX_HTML.contains("/app.js") && INDEX_HTML.contains("/style.css"));
        // Nothing from elsewhere: every URL the page names is its own.
        assert!(!INDEX_HTML.contains("//") && !APP_JS.contains("http"));
        assert!(APP_JS.contains("getCoalescedEvents") && APP_JS.contains("WebSocket"));
    }
}
