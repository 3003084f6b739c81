//! Modbus TCP or RTU as an [`Io`], driven by a [`DeviceProfile`].
//!
//! * Connect: TCP resolves the profile's `HOST:PORT` (host names too:
//!   `localhost:5040`) and tries each address in turn with TCP_NODELAY
//!   (tokio-modbus does not set it; without it a request can sit out a
//!   40 ms Nagle/delayed-ACK stall); RTU opens the serial line (8 data
//!   bits, the profile's baud, parity and stop bits). A profile with
//!   `[identity]` then has its device-information block read and checked
//!   (magic, map version, command full scale = the profile's); the flow
//!   full scale it publishes replaces the profile's, and
//!   [`ModbusIo::device_info`] gives the rig's sample time and step.
//! * Each cycle, [`Io::read_flow`]: the flow, status, sample counter and
//!   applied command, one request per table for items whose registers
//!   touch (the native map: one request of input registers 0–4), each
//!   checked against the profile ([`crate::profile`]).
//! * [`Io::write_command`]: the command (FC 06 for a 16-bit type unless the
//!   profile says FC 16); the FC 06 echo must repeat the address and value
//!   (tokio-modbus only `debug_assert`s it), an FC 16 reply the address and
//!   count; with `readback` the register is read back and must hold what
//!   was sent. Then the profile's `[watchdog]` register, with a counter
//!   that goes up by one per successful command write (u16, wrapping).
//! * RTU has no transaction ids: before each request the client discards
//!   whatever the line received since the last transaction, so a reply
//!   that came after its timeout is never taken for the next one.
//! * Every call, connect included, is bounded by the profile's timeout
//!   (the loop sets it below its period). On a timeout, a transport error
//!   or a reply that does not fit (wrong length, wrong echo, wrong device)
//!   the link is dropped (a late reply must never be taken for the next
//!   one); an exception reply or a refused value leaves it up.
//!
//! # One reading, one sample
//! Items in registers that do not touch take one request each, so they are
//! not read at one instant. With a sample counter, its request comes first
//! and once more after the others; a counter that moved in between means
//! the device stepped during the reads, and the reading is taken again
//! (refused if it moves twice). This costs one request per cycle when the
//! counter is not in the flow's request (ehvs's own map has them together).
//! Without a counter a step between two requests cannot be seen.
//!
//! # Without a sample counter
//! Timing then comes from the host clock alone. The log still shows every
//! host-side problem (a late cycle, a deadline miss, a failed or refused
//! request), but it cannot detect a device that sampled twice or not at all
//! between two reads (a stale or skipped sample reads as a plausible
//! flow), a device clock running at another rate, or a command that the
//! device applied a sample late: those need the device's own counter (and
//! its applied-command register), so the slip column stays 0.
//!
//! The client owns a single-threaded tokio runtime and blocks on it for
//! each call, so the loop stays a plain thread with its own precise clock
//! and the async machinery stays inside this backend.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use tokio::net::TcpStream;
use tokio_modbus::client::{Client as _, Context};
use tokio_modbus::{ExceptionCode, Request, Response, Slave};

use crate::io::{FlowReading, Io, IoError, IoOp, WriteAck};
use crate::profile::{DeviceProfile, Link, Location, Parity, Table};
use crate::register_map::{DEVICE_INFO_LEN, DeviceInfo, MapError, native_profile};

/// Where and how to connect: the device's profile.
#[derive(Debug, Clone, PartialEq)]
pub struct ModbusConfig {
    /// The profile (link, unit id, timeout, registers).
    pub profile: DeviceProfile,
}

impl ModbusConfig {
    /// ehvs's native map at `addr` over TCP with timeout `timeout`
    /// (`--modbus ADDR`).
    #[must_use]
    pub fn new(addr: SocketAddr, timeout: Duration) -> Self {
        Self::native(&addr.to_string(), timeout)
    }

    /// ehvs's native map at `HOST:PORT` (resolved at each connect).
    #[must_use]
    pub fn native(address: &str, timeout: Duration) -> Self {
        Self {
            profile: native_profile()
                .with_tcp_address(address)
                .with_timeout(timeout),
        }
    }

    /// Any profile.
    #[must_use]
    pub fn from_profile(profile: DeviceProfile) -> Self {
        Self { profile }
    }

    /// The bound on each call.
    #[must_use]
    pub fn timeout(&self) -> Duration {
        self.profile.timeout
    }
}

/// A serial line that discards what it received before each request it
/// sends: RTU has no transaction ids, so a reply that came after its
/// timeout must not be read as the next request's.
struct FreshReplies(tokio_serial::SerialStream);

impl tokio::io::AsyncRead for FreshReplies {
    fn poll_read(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        buf: &mut tokio::io::ReadBuf<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut self.0).poll_read(cx, buf)
    }
}

impl tokio::io::AsyncWrite for FreshReplies {
    fn poll_write(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
        buf: &[u8],
    ) -> std::task::Poll<std::io::Result<usize>> {
        use tokio_serial::SerialPort as _;
        // Nothing of this request's reply can have arrived yet.
        let _ = self.0.clear(tokio_serial::ClearBuffer::Input);
        std::pin::Pin::new(&mut self.0).poll_write(cx, buf)
    }

    fn poll_flush(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut self.0).poll_flush(cx)
    }

    fn poll_shutdown(
        mut self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<std::io::Result<()>> {
        std::pin::Pin::new(&mut self.0).poll_shutdown(cx)
    }
}

/// One item read every cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Item {
    Flow,
    Status,
    Counter,
    Applied,
}

/// One read request and the items in it.
#[derive(Debug, Clone, PartialEq)]
struct Block {
    table: Table,
    start: u16,
    count: u16,
    items: Vec<(Item, Location)>,
}

/// Items grouped into requests: per table, items whose registers touch or
/// overlap share one request (at most 125 registers).
fn read_plan(p: &DeviceProfile) -> Vec<Block> {
    let mut items: Vec<(Item, Location)> = vec![(Item::Flow, p.flow.location)];
    if let Some(s) = p.status {
        items.push((Item::Status, s.location));
    }
    if let Some(c) = p.sample_counter {
        items.push((Item::Counter, c));
    }
    if let Some(a) = p.applied_command {
        items.push((Item::Applied, a));
    }
    items.sort_by_key(|(_, l)| (l.table == Table::Holding, l.register));
    let mut blocks: Vec<Block> = Vec::new();
    for (item, loc) in items {
        let span = loc.span();
        if let Some(b) = blocks.last_mut() {
            let end = u32::from(b.start) + u32::from(b.count);
            let new_end = end.max(span.end);
            if b.table == loc.table && span.start <= end && new_end - u32::from(b.start) <= 125 {
                b.count = (new_end - u32::from(b.start)) as u16;
                b.items.push((item, loc));
                continue;
            }
        }
        blocks.push(Block {
            table: loc.table,
            start: loc.register,
            count: loc.format.registers(),
            items: vec![(item, loc)],
        });
    }
    blocks
}

/// One item of a [`Snapshot`].
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotItem {
    /// The profile section.
    pub name: &'static str,
    /// The table.
    pub table: Table,
    /// The first register.
    pub register: u16,
    /// The registers as read.
    pub words: Vec<u16>,
    /// The raw value (`None` if the words do not decode).
    pub raw: Option<f64>,
    /// The scaled value (V, L/min, sample number, bits), `None` if refused.
    pub value: Option<f64>,
    /// Its unit: `V`, `L/min`, `samples`, `bits`.
    pub unit: &'static str,
}

/// Everything [`ModbusIo::snapshot`] read, raw and scaled, for
/// `ehvs device check`.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Each item of the profile, in the profile's order.
    pub items: Vec<SnapshotItem>,
    /// The reading the loop would have taken from the same registers.
    pub reading: Result<FlowReading, IoError>,
}

/// A Modbus link to a device (see the [module docs](self)).
pub struct ModbusIo {
    config: ModbusConfig,
    /// The profile in use: the configured one, its flow scale replaced by
    /// the device's published one after an identity check.
    profile: DeviceProfile,
    plan: Vec<Block>,
    rt: tokio::runtime::Runtime,
    ctx: Option<Context>,
    info: Option<DeviceInfo>,
    peer: Option<String>,
    heartbeat: u16,
}

impl std::fmt::Debug for ModbusIo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModbusIo")
            .field("profile", &self.profile.source)
            .field("connected", &self.ctx.is_some())
            .field("peer", &self.peer)
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

fn exception_name(code: ExceptionCode) -> String {
    format!("{code:?}")
}

fn protocol(op: IoOp, message: impl Into<String>) -> IoError {
    IoError::Protocol {
        op,
        message: message.into(),
    }
}

fn timeout_error(op: IoOp, timeout: Duration) -> IoError {
    IoError::Timeout {
        op,
        timeout_s: timeout.as_secs_f64(),
    }
}

/// Runs `fut` on `rt` within `timeout`, mapping both error layers.
fn call<T>(
    rt: &tokio::runtime::Runtime,
    op: IoOp,
    timeout: Duration,
    fut: impl Future<Output = tokio_modbus::Result<T>>,
) -> Result<T, IoError> {
    let out = rt.block_on(async { tokio::time::timeout(timeout, fut).await });
    match out {
        Err(_) => Err(timeout_error(op, timeout)),
        Ok(Err(e)) => Err(transport(op, e)),
        Ok(Ok(Err(code))) => Err(IoError::Exception {
            op,
            code: u8::from(code),
            name: exception_name(code),
        }),
        Ok(Ok(Ok(v))) => Ok(v),
    }
}

fn transport(op: IoOp, e: tokio_modbus::Error) -> IoError {
    match e {
        // tokio-modbus reports a connection closed by the peer as the last
        // OS error, which is then "Success (os error 0)".
        tokio_modbus::Error::Transport(io) if io.raw_os_error() == Some(0) => IoError::Transport {
            op,
            message: "connection closed by the device".into(),
        },
        tokio_modbus::Error::Transport(io) => IoError::Transport {
            op,
            message: io.to_string(),
        },
        tokio_modbus::Error::Protocol(p) => protocol(op, p.to_string()),
    }
}

/// Reads `count` registers of `table` from `start`, checking the length.
fn read_block(
    rt: &tokio::runtime::Runtime,
    ctx: &mut Context,
    op: IoOp,
    timeout: Duration,
    table: Table,
    start: u16,
    count: u16,
) -> Result<Vec<u16>, IoError> {
    let req = match table {
        Table::Input => Request::ReadInputRegisters(start, count),
        Table::Holding => Request::ReadHoldingRegisters(start, count),
    };
    let words = match call(rt, op, timeout, ctx.call(req))? {
        Response::ReadInputRegisters(w) | Response::ReadHoldingRegisters(w) => w,
        other => return Err(protocol(op, format!("unexpected reply {other:?}"))),
    };
    if words.len() != usize::from(count) {
        return Err(protocol(
            op,
            format!(
                "{table} registers {start}..: {} registers in the reply, asked for {count}",
                words.len()
            ),
        ));
    }
    Ok(words)
}

impl ModbusIo {
    /// A client for `config`, not yet connected.
    ///
    /// # Errors
    /// The operating system's error if the runtime cannot be created.
    pub fn new(config: ModbusConfig) -> std::io::Result<Self> {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_io()
            .enable_time()
            .build()?;
        let profile = config.profile.clone();
        Ok(Self {
            plan: read_plan(&profile),
            profile,
            config,
            rt,
            ctx: None,
            info: None,
            peer: None,
            heartbeat: 0,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &ModbusConfig {
        &self.config
    }

    /// The profile in use (after an identity check: with the device's
    /// flow full scale).
    #[must_use]
    pub fn profile(&self) -> &DeviceProfile {
        &self.profile
    }

    /// The device information read at the last connect (profiles with
    /// `[identity]` only).
    #[must_use]
    pub fn device_info(&self) -> Option<DeviceInfo> {
        self.info
    }

    /// The address (TCP) or serial path (RTU) of the open link.
    #[must_use]
    pub fn peer(&self) -> Option<&str> {
        self.peer.as_deref()
    }

    /// Drops the link after an error that leaves it in an unknown state.
    fn drop_on(&mut self, e: &IoError) {
        if matches!(
            e,
            IoError::Timeout { .. } | IoError::Transport { .. } | IoError::Protocol { .. }
        ) {
            self.ctx = None;
        }
    }

    fn open_tcp(&self, address: &str, deadline: Instant) -> Result<(Context, String), IoError> {
        let op = IoOp::Connect;
        let timeout = self.config.timeout();
        let slave = Slave(self.profile.unit_id);
        let address = address.to_owned();
        let attempt = async move {
            let addrs: Vec<SocketAddr> = tokio::net::lookup_host(address.as_str())
                .await
                .map_err(|e| format!("{address}: {e}"))?
                .collect();
            let mut last = format!("{address}: no address");
            for a in addrs {
                match TcpStream::connect(a).await {
                    Ok(stream) => {
                        stream.set_nodelay(true).map_err(|e| format!("{a}: {e}"))?;
                        return Ok((tokio_modbus::client::tcp::attach_slave(stream, slave), a));
                    }
                    Err(e) => last = format!("{a}: {e}"),
                }
            }
            Err(last)
        };
        let left = deadline.saturating_duration_since(Instant::now());
        match self
            .rt
            .block_on(async { tokio::time::timeout(left, attempt).await })
        {
            Err(_) => Err(timeout_error(op, timeout)),
            Ok(Err(message)) => Err(IoError::Transport { op, message }),
            Ok(Ok((ctx, a))) => Ok((ctx, a.to_string())),
        }
    }

    fn open_rtu(
        &mut self,
        s: &crate::profile::SerialSettings,
    ) -> Result<(Context, String), IoError> {
        let op = IoOp::Connect;
        let builder = tokio_serial::new(&s.path, s.baud)
            .data_bits(tokio_serial::DataBits::Eight)
            .parity(match s.parity {
                Parity::None => tokio_serial::Parity::None,
                Parity::Even => tokio_serial::Parity::Even,
                Parity::Odd => tokio_serial::Parity::Odd,
            })
            .stop_bits(if s.stop_bits == 2 {
                tokio_serial::StopBits::Two
            } else {
                tokio_serial::StopBits::One
            });
        let _guard = self.rt.enter();
        let fail = |e: tokio_serial::Error| IoError::Transport {
            op,
            message: format!("{}: {e}", s.path),
        };
        let stream = tokio_serial::SerialStream::open(&builder).map_err(fail)?;
        use tokio_serial::SerialPort as _;
        stream.clear(tokio_serial::ClearBuffer::All).map_err(fail)?;
        let stream = FreshReplies(stream);
        Ok((
            tokio_modbus::client::rtu::attach_slave(stream, Slave(self.profile.unit_id)),
            s.path.clone(),
        ))
    }

    fn open(&mut self) -> Result<(Context, String, Option<DeviceInfo>), IoError> {
        let op = IoOp::Connect;
        let timeout = self.config.timeout();
        let deadline = Instant::now() + timeout;
        let link = self.config.profile.link.clone();
        let (mut ctx, peer) = match &link {
            Link::Tcp { address } => self.open_tcp(address, deadline)?,
            Link::Rtu(s) => self.open_rtu(s)?,
        };
        let Some(start) = self.config.profile.identity else {
            return Ok((ctx, peer, None));
        };
        let words = read_block(
            &self.rt,
            &mut ctx,
            op,
            timeout,
            Table::Input,
            start,
            DEVICE_INFO_LEN,
        )?;
        let info = DeviceInfo::decode(&words).map_err(|e| protocol(op, e.to_string()))?;
        let command = &self.config.profile.command;
        let [_, v1] = command.map.physical_points();
        if (info.command_full_scale_v - v1.abs()).abs() > 1e-9 * v1.abs() {
            return Err(protocol(
                op,
                format!(
                    "the device's command full scale is {} V, the profile's {} V",
                    info.command_full_scale_v,
                    v1.abs()
                ),
            ));
        }
        Ok((ctx, peer, Some(info)))
    }

    /// Adopts the device's published flow full scale.
    fn adopt(&mut self, info: Option<DeviceInfo>) -> Result<(), IoError> {
        let mut profile = self.config.profile.clone();
        if let Some(info) = info {
            let fs = info.flow_full_scale_lpm;
            profile.flow.map =
                crate::linear_map::LinearMap::new(profile.flow.map.raw_points(), [-fs, fs])
                    .map_err(|e| {
                        protocol(
                            IoOp::Connect,
                            format!("published flow full scale {fs}: {e}"),
                        )
                    })?;
        }
        self.profile = profile;
        Ok(())
    }

    /// Decodes one item of a block.
    fn item_value(
        &self,
        item: Item,
        loc: &Location,
        words: &[u16],
    ) -> Result<(f64, Option<f64>), MapError> {
        let value_err = |item, raw, reason: String| MapError::Value {
            item,
            table: loc.table,
            register: loc.register,
            raw,
            reason,
        };
        let name = item_name(item);
        let raw = loc
            .format
            .decode(words)
            .map_err(|e| value_err(name, f64::NAN, e.to_string()))?;
        let value = match item {
            Item::Flow => self.profile.flow.lpm_of(raw),
            Item::Applied => self.profile.command.volts_of(raw),
            Item::Status | Item::Counter => Some(raw),
        };
        Ok((raw, value))
    }

    fn decode_reading(&self, blocks: &[(Block, Vec<u16>)]) -> Result<FlowReading, IoError> {
        let op = IoOp::Read;
        let out = |source| IoError::OutOfRange { op, source };
        let mut r = FlowReading {
            y_lpm: f64::NAN,
            raw: f64::NAN,
            status_bits: None,
            sample: None,
            sample_bits: 0,
            applied_v: None,
        };
        // Status first: a refused status explains an odd value.
        let mut ordered: Vec<(Item, Location, &[u16])> = Vec::new();
        for (b, words) in blocks {
            for (item, loc) in &b.items {
                let at = usize::from(loc.register - b.start);
                let n = usize::from(loc.format.registers());
                ordered.push((*item, *loc, &words[at..at + n]));
            }
        }
        ordered.sort_by_key(|(i, _, _)| *i != Item::Status);
        for (item, loc, w) in ordered {
            let (raw, value) = self.item_value(item, &loc, w).map_err(out)?;
            let refused = |reason: &str| {
                out(MapError::Value {
                    item: item_name(item),
                    table: loc.table,
                    register: loc.register,
                    raw,
                    reason: reason.to_owned(),
                })
            };
            match item {
                Item::Status => {
                    let bits = raw as u16;
                    let mask = self.profile.status.map_or(0, |s| s.refuse_mask);
                    if bits & mask != 0 {
                        return Err(out(MapError::Status {
                            register: loc.register,
                            bits,
                            refused: bits & mask,
                        }));
                    }
                    r.status_bits = Some(bits);
                }
                Item::Flow => {
                    r.raw = raw;
                    r.y_lpm = value.ok_or_else(|| refused("outside valid_raw"))?;
                }
                // u16 or u32 by the profile: exact.
                Item::Counter => {
                    r.sample = Some(raw as u32);
                    r.sample_bits = if loc.format.registers() == 1 { 16 } else { 32 };
                }
                Item::Applied => {
                    r.applied_v = Some(value.ok_or_else(|| refused("outside valid_raw"))?);
                }
            }
        }
        Ok(r)
    }

    /// Every block of the plan, as one sample. Items in several requests
    /// are not read at one instant: when the profile has a sample counter,
    /// its block is read first and once more after the others, and a
    /// counter that moved in between (the device stepped during the reads)
    /// means the whole reading is taken again; if it moves again, the
    /// reading is refused as out of range (the link stays up).
    fn read_blocks(&mut self, op: IoOp) -> Result<Vec<(Block, Vec<u16>)>, IoError> {
        let timeout = self.config.timeout();
        let Some(ctx) = self.ctx.as_mut() else {
            return Err(IoError::NotConnected { op });
        };
        let n = self.plan.len();
        let counter = (n > 1)
            .then(|| {
                self.plan
                    .iter()
                    .position(|b| b.items.iter().any(|(i, _)| *i == Item::Counter))
            })
            .flatten();
        let mut last = Vec::new();
        for _ in 0..2 {
            let mut out = Vec::with_capacity(n);
            let order = counter
                .into_iter()
                .chain((0..n).filter(|&i| Some(i) != counter));
            for i in order {
                let b = &self.plan[i];
                let words = read_block(&self.rt, ctx, op, timeout, b.table, b.start, b.count)?;
                out.push((b.clone(), words));
            }
            let Some(c) = counter else {
                return Ok(out);
            };
            let b = &self.plan[c];
            let again = read_block(&self.rt, ctx, op, timeout, b.table, b.start, b.count)?;
            if again == out[0].1 {
                return Ok(out);
            }
            last = again;
        }
        let loc = self
            .profile
            .sample_counter
            .unwrap_or(self.profile.flow.location);
        // The counter's value as last read (its block starts at it or before).
        let at = usize::from(
            loc.register
                .saturating_sub(counter.map_or(0, |c| self.plan[c].start)),
        );
        let raw = last
            .get(at..at + usize::from(loc.format.registers()))
            .and_then(|w| loc.format.decode(w).ok())
            .unwrap_or(0.0);
        Err(IoError::OutOfRange {
            op,
            source: MapError::Value {
                item: item_name(Item::Counter),
                table: loc.table,
                register: loc.register,
                raw,
                reason: "changed while the registers were read, twice: not one sample".into(),
            },
        })
    }

    /// Reads every item of the profile once (the command register too),
    /// raw and scaled, and the reading the loop would take from them.
    /// Writes nothing.
    ///
    /// # Errors
    /// A transport, timeout or protocol error of a read (the link is then
    /// dropped); a refused value is not an error here but shows in
    /// [`Snapshot::reading`].
    pub fn snapshot(&mut self) -> Result<Snapshot, IoError> {
        let op = IoOp::Read;
        let blocks = self.read_blocks(op);
        let blocks = match blocks {
            Ok(b) => b,
            Err(e) => {
                self.drop_on(&e);
                return Err(e);
            }
        };
        let c = self.profile.command.location;
        let timeout = self.config.timeout();
        let command_words = match self.ctx.as_mut() {
            Some(ctx) => read_block(
                &self.rt,
                ctx,
                op,
                timeout,
                Table::Holding,
                c.register,
                c.format.registers(),
            ),
            None => Err(IoError::NotConnected { op }),
        };
        let mut items = Vec::new();
        match command_words {
            Ok(words) => {
                let raw = c.format.decode(&words).ok();
                items.push(SnapshotItem {
                    name: "command",
                    table: Table::Holding,
                    register: c.register,
                    value: raw.and_then(|r| self.profile.command.volts_of(r)),
                    raw,
                    words,
                    unit: "V",
                });
            }
            Err(e @ IoError::Exception { .. }) => {
                // Write-only on some devices: shown as unreadable.
                let _ = e;
                items.push(SnapshotItem {
                    name: "command",
                    table: Table::Holding,
                    register: c.register,
                    words: Vec::new(),
                    raw: None,
                    value: None,
                    unit: "V",
                });
            }
            Err(e) => {
                self.drop_on(&e);
                return Err(e);
            }
        }
        for (b, words) in &blocks {
            for (item, loc) in &b.items {
                let at = usize::from(loc.register - b.start);
                let w = &words[at..at + usize::from(loc.format.registers())];
                let (raw, value) = match self.item_value(*item, loc, w) {
                    Ok((raw, value)) => (Some(raw), value),
                    Err(_) => (None, None),
                };
                items.push(SnapshotItem {
                    name: item_name(*item),
                    table: loc.table,
                    register: loc.register,
                    words: w.to_vec(),
                    raw,
                    value,
                    unit: match item {
                        Item::Flow => "L/min",
                        Item::Applied => "V",
                        Item::Counter => "samples",
                        Item::Status => "bits",
                    },
                });
            }
        }
        Ok(Snapshot {
            items,
            reading: self.decode_reading(&blocks),
        })
    }

    fn write_raw(&mut self, raw: f64) -> Result<Option<f64>, IoError> {
        let op = IoOp::Write;
        let timeout = self.config.timeout();
        let cmd = self.profile.command;
        let loc = cmd.location;
        let Some(ctx) = self.ctx.as_mut() else {
            return Err(IoError::NotConnected { op });
        };
        let (words, n) = loc.format.encode(raw).map_err(|e| {
            protocol(op, format!("command raw {raw}: {e}")) // validated: unreachable
        })?;
        let words = &words[..n];
        let mut confirmed_raw = None;
        if cmd.multiple {
            let rsp = call(
                &self.rt,
                op,
                timeout,
                ctx.call(Request::WriteMultipleRegisters(
                    loc.register,
                    words.to_vec().into(),
                )),
            )?;
            match rsp {
                Response::WriteMultipleRegisters(a, q)
                    if a == loc.register && usize::from(q) == n => {}
                other => {
                    return Err(protocol(
                        op,
                        format!(
                            "FC 16 reply {other:?} does not match register {} × {n}",
                            loc.register
                        ),
                    ));
                }
            }
        } else {
            let rsp = call(
                &self.rt,
                op,
                timeout,
                ctx.call(Request::WriteSingleRegister(loc.register, words[0])),
            )?;
            match rsp {
                Response::WriteSingleRegister(a, w) if a == loc.register && w == words[0] => {
                    confirmed_raw = Some(raw);
                }
                other => {
                    return Err(protocol(
                        op,
                        format!(
                            "FC 06 echo {other:?} differs from register {} = {:#06x}",
                            loc.register, words[0]
                        ),
                    ));
                }
            }
        }
        if cmd.readback {
            let back = read_block(
                &self.rt,
                ctx,
                op,
                timeout,
                Table::Holding,
                loc.register,
                loc.format.registers(),
            )?;
            if back != words {
                return Err(protocol(
                    op,
                    format!(
                        "read-back of register {}: {back:04x?}, written {words:04x?}",
                        loc.register
                    ),
                ));
            }
            confirmed_raw = Some(raw);
        }
        if let Some(r) = self.profile.watchdog {
            let w = self.heartbeat;
            let rsp = call(
                &self.rt,
                op,
                timeout,
                ctx.call(Request::WriteSingleRegister(r, w)),
            )?;
            if rsp != Response::WriteSingleRegister(r, w) {
                return Err(protocol(
                    op,
                    format!("watchdog register {r}: FC 06 echo {rsp:?} differs from {w}"),
                ));
            }
            self.heartbeat = w.wrapping_add(1);
        }
        Ok(confirmed_raw.map(|r| cmd.map.to_physical(r)))
    }
}

fn item_name(item: Item) -> &'static str {
    match item {
        Item::Flow => "flow",
        Item::Status => "status",
        Item::Counter => "sample_counter",
        Item::Applied => "applied_command",
    }
}

impl Io for ModbusIo {
    fn connect(&mut self) -> Result<(), IoError> {
        self.ctx = None;
        self.peer = None;
        let (ctx, peer, info) = self.open()?;
        self.adopt(info)?;
        self.ctx = Some(ctx);
        self.peer = Some(peer);
        self.info = info;
        Ok(())
    }

    fn is_connected(&self) -> bool {
        self.ctx.is_some()
    }

    fn read_flow(&mut self) -> Result<FlowReading, IoError> {
        let out = self
            .read_blocks(IoOp::Read)
            .and_then(|b| self.decode_reading(&b));
        if let Err(e) = &out {
            self.drop_on(e);
        }
        out
    }

    fn write_command(&mut self, v_v: f64) -> Result<WriteAck, IoError> {
        let op = IoOp::Write;
        let cmd = self.profile.command;
        let raw = cmd.raw_for(v_v).map_err(|e| IoError::OutOfRange {
            op,
            source: MapError::Command(e),
        })?;
        let out = self.write_raw(raw);
        match out {
            Ok(confirmed_v) => Ok(WriteAck {
                sent_v: cmd.map.to_physical(raw),
                confirmed_v,
            }),
            Err(e) => {
                self.drop_on(&e);
                Err(e)
            }
        }
    }

    fn command_range_v(&self) -> (f64, f64) {
        (self.profile.command.min_v, self.profile.command.max_v)
    }

    fn disconnect(&mut self) {
        self.ctx = None;
        self.peer = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn native_reads_one_block() {
        let plan = read_plan(&native_profile());
        assert_eq!(plan.len(), 1);
        assert_eq!(
            (plan[0].table, plan[0].start, plan[0].count),
            (Table::Input, 0, 5)
        );
    }
}
