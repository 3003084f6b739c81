#!/usr/bin/env bash
# Loop timing of `ehvs run` against `ehvs rig-server` on loopback (T_s 0.1 s
# at time scale 10: a 10 ms cycle, 3000 cycles), with the live dashboard and
# 0 and then 5 viewers reading /events (curl), and the loop jitter and
# per-cycle I/O latency of the bare loop for the native map and a 32-bit
# float profile (crates/ehvs-conformance/examples/jitter.rs).
#
#   scripts/measure-jitter.sh [CYCLES]      (default 3000)
#
# Prints `uptime` first: the figures mean little on a loaded machine.
# Loopback only.
set -euo pipefail
cd "$(dirname "$0")/.."
cycles=${1:-3000}
uptime
cargo build --release -q -p ehvs-cli
cargo build --release -q -p ehvs-conformance --example jitter --example controller_files
work=$(mktemp -d)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    rm -rf "$work"
}
trap cleanup EXIT
target/release/examples/controller_files "$work" >/dev/null
for map in native f32; do
    echo "== jitter example, $map map"
    target/release/examples/jitter "$cycles" 10 200 40 "$map" | grep -E "cycles at|cycle start error|io latency|busy|deadline misses|loop:" || true
done
duration=$(python3 -c "print(($cycles - 1) * 0.1)")
for viewers in 0 5; do
    target/release/ehvs rig-server --listen 127.0.0.1:0 --time-scale 10 >"$work/srv.out" 2>/dev/null &
    srv=$!
    pids+=("$srv")
    for _ in $(seq 50); do [ -s "$work/srv.out" ] && break; sleep 0.1; done
    addr=$(head -n1 "$work/srv.out" | sed 's/.*listening on //')
    target/release/ehvs run --modbus "$addr" --inverse "$work/inverse.toml" --pid "$work/pid.toml" \
        --time-scale 10 --duration "$duration" --dashboard 127.0.0.1:0 \
        >"$work/run.out" 2>"$work/run.err" &
    run=$!
    pids+=("$run")
    url=
    for _ in $(seq 50); do
        url=$(sed -n 's/^dashboard: //p' "$work/run.err" | head -n1)
        [ -n "$url" ] && break
        sleep 0.1
    done
    for _ in $(seq "$viewers"); do
        curl -sN "${url}events" >/dev/null &
        pids+=("$!")
    done
    wait "$run" || true
    echo "== ehvs run --dashboard, $viewers viewers"
    grep -E "cycles, period|cycle start error|busy|scheduling|io errors|sample slips" "$work/run.out"
    kill "$srv" 2>/dev/null || true
done
