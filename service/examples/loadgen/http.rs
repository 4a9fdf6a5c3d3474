//! A minimal HTTP/1.1 keep-alive client over tokio for the load generator: one request
//! at a time per connection, answers with a `Content-Length` (what the service sends for
//! every route the load generator uses; a chunked answer, the event stream, is an
//! error). Its buffer is reused, so a lookup allocates nothing once it has grown.

use std::io::{Error, ErrorKind, Result};
use std::net::SocketAddr;
use tokio::net::TcpStream;

/// One keep-alive connection with its token.
pub struct Conn {
    stream: TcpStream,
    addr: SocketAddr,
    auth: String,
    /// Bytes read (initialized; `filled` of them hold the current answer).
    buf: Vec<u8>,
    filled: usize,
    /// The current answer's body within `buf`.
    body: std::ops::Range<usize>,
    closed: bool,
}

impl Conn {
    /// Connects to `addr` (TCP_NODELAY) with an optional bearer token.
    pub async fn open(addr: SocketAddr, token: Option<&str>) -> Result<Conn> {
        let stream = TcpStream::connect(addr).await?;
        stream.set_nodelay(true)?;
        Ok(Conn {
            stream,
            addr,
            auth: token.map_or(String::new(), |t| format!("Authorization: Bearer {t}\r\n")),
            buf: vec![0; 64 << 10],
            filled: 0,
            body: 0..0,
            closed: false,
        })
    }

    /// The body of the last answer.
    pub fn body(&self) -> &[u8] {
        &self.buf[self.body.clone()]
    }

    /// `method path` with `body` (and `Content-Type: content_type` when it is not empty);
    /// returns the status. Reconnects first if the server closed the connection.
    pub async fn request(
        &mut self,
        method: &str,
        path: &str,
        content_type: &str,
        body: &[u8],
    ) -> Result<u16> {
        if self.closed {
            self.stream = TcpStream::connect(self.addr).await?;
            self.stream.set_nodelay(true)?;
            self.closed = false;
        }
        let mut head = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\n{}",
            self.addr, self.auth
        );
        if !content_type.is_empty() {
            head.push_str(&format!("Content-Type: {content_type}\r\n"));
        }
        if method != "GET" {
            head.push_str(&format!("Content-Length: {}\r\n", body.len()));
        }
        head.push_str("\r\n");
        let mut out = head.into_bytes();
        out.extend_from_slice(body);
        self.write_all(&out).await?;
        self.read_answer().await
    }

    async fn write_all(&self, mut data: &[u8]) -> Result<()> {
        while !data.is_empty() {
            self.stream.writable().await?;
            match self.stream.try_write(data) {
                Ok(n) => data = &data[n..],
                Err(e) if e.kind() == ErrorKind::WouldBlock => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    /// Reads into `buf[filled..]`, growing it when full; `false` at end of stream.
    async fn read_more(&mut self) -> Result<()> {
        if self.filled == self.buf.len() {
            self.buf.resize(2 * self.buf.len(), 0);
        }
        loop {
            self.stream.readable().await?;
            match self.stream.try_read(&mut self.buf[self.filled..]) {
                Ok(0) => {
                    self.closed = true;
                    return Err(Error::new(ErrorKind::UnexpectedEof, "connection closed"));
                }
                Ok(n) => {
                    self.filled += n;
                    return Ok(());
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => {}
                Err(e) => return Err(e),
            }
        }
    }

    async fn read_answer(&mut self) -> Result<u16> {
        self.filled = 0;
        let head_end = loop {
            if let Some(k) = self.buf[..self.filled]
                .windows(4)
                .position(|w| w == b"\r\n\r\n")
            {
                break k + 4;
            }
            self.read_more().await?;
        };
        let bad = |m: &str| Error::new(ErrorKind::InvalidData, m.to_string());
        let head = std::str::from_utf8(&self.buf[..head_end]).map_err(|_| bad("head not UTF-8"))?;
        let status: u16 = head
            .get(9..12)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad("no status"))?;
        let mut length = None;
        for line in head.lines().skip(1) {
            let Some((k, v)) = line.split_once(':') else {
                continue;
            };
            let (k, v) = (k.trim(), v.trim());
            if k.eq_ignore_ascii_case("content-length") {
                length = v.parse::<usize>().ok();
            } else if k.eq_ignore_ascii_case("transfer-encoding") {
                return Err(bad("chunked answers are not supported"));
            } else if k.eq_ignore_ascii_case("connection") && v.eq_ignore_ascii_case("close") {
                self.closed = true;
            }
        }
        let end = head_end + length.ok_or_else(|| bad("no Content-Length"))?;
        if self.buf.len() < end {
            self.buf.resize(end, 0);
        }
        while self.filled < end {
            self.read_more().await?;
        }
        self.body = head_end..end;
        Ok(status)
    }
}
