//! `ehvs rig-server` keeps accepting after accept errors: started with its
//! descriptor limit lowered to 64 (inherited from this test process, which
//! lowers its own soft limit around the spawn only), it is flooded with
//! more connections than it can take, so its accepts fail with EMFILE. It
//! must say so on stderr (`rig-server: accept failed: …`), and once the
//! flood is closed serve a Modbus request on a new connection: the magic
//! 0x4548 of input register 5 (crates/ehvs-runtime/REGISTERS.md).
//!
//! One test in its own binary: the lowered limit must not meet another
//! test's sockets.

#![cfg(unix)]

mod runtime_support;

use std::net::TcpStream;
use std::time::Duration;

use runtime_support::Server;
use tokio_modbus::Slave;
use tokio_modbus::client::Reader as _;

const LIMIT: u64 = 64;
const FLOOD: usize = 120;

#[test]
fn accept_errors_do_not_stop_rig_server() {
    let (soft, hard) = rlimit::getrlimit(rlimit::Resource::NOFILE).unwrap();
    rlimit::setrlimit(rlimit::Resource::NOFILE, LIMIT, hard).unwrap();
    let server = Server::start_with("127.0.0.1:0", 10.0, 1, &["--max-connections", "1000"]);
    rlimit::setrlimit(rlimit::Resource::NOFILE, soft, hard).unwrap();

    let flood: Vec<TcpStream> = (0..FLOOD)
        .filter_map(|_| TcpStream::connect(server.addr).ok())
        .collect();
    assert!(
        server.wait_event("accept failed", Duration::from_secs(10)),
        "{} connections, events:\n{}",
        flood.len(),
        server.events()
    );
    drop(flood);
    std::thread::sleep(Duration::from_millis(300));

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    // The server backs off up to 1 s between failed accepts: try for 10 s.
    let t0 = std::time::Instant::now();
    let magic = loop {
        let got = rt.block_on(async {
            let mut ctx = tokio::time::timeout(
                Duration::from_secs(2),
                tokio_modbus::client::tcp::connect_slave(server.addr, Slave(1)),
            )
            .await
            .ok()?
            .ok()?;
            tokio::time::timeout(Duration::from_secs(2), ctx.read_input_registers(5, 1))
                .await
                .ok()?
                .ok()?
                .ok()
        });
        if let Some(words) = got {
            break words[0];
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "no reply after the flood:\n{}",
            server.events()
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert_eq!(magic, 0x4548);
    assert!(server.events().contains("accepting again in"));
}
