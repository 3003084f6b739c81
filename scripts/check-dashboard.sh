#!/usr/bin/env bash
# Loads the live dashboard in headless Chromium during a run and checks that
#   1. the three charts drew (data-points > 0, a non-empty y path), and
#   2. two DOM dumps taken one second apart differ in their plotted data
#      (the last cycle drawn and the y path),
# then keeps a screenshot of the page (1600x1000, taken after the second dump).
#
#   scripts/check-dashboard.sh [SCREENSHOT.png]        (default: target/dashboard.png)
#       a synthetic run (crates/ehvs-live/examples/live_demo.rs, 10 Hz for 20 s)
#   scripts/check-dashboard.sh --rig [SCREENSHOT.png]
#       `ehvs run --modbus` against `ehvs rig-server` (the README's screenshot,
#       docs/dashboard.png): both at time scale 2, the default triangle
#       reference over its full 100 s period (50 s of wall time), the
#       controller files of crates/ehvs-conformance/examples/controller_files.rs
#       (the built-in rig's inverse model, the paper's PID gains), on free
#       loopback ports. The dumps and the screenshot are taken about 40 s in
#       (rig time ~80 s); then the run must end with exit status 0, no io
#       errors and no sample slips.
#
# Skips (exit 0) where `chromium` is not installed (Debian: apt-get install
# -y chromium). Needs python3 (standard library only). Only loopback is
# used. Exit status: 0 ok or skipped, 1 a check failed, 2 a missing tool.
#
# Why not `chromium --dump-dom`: it dumps the DOM as soon as the page has
# loaded, before any event arrived (a 50 ms timer had fired once or twice),
# and --virtual-time-budget, which would let the page run, waits for
# network idle, which an open /events stream never is. So the two dumps
# come from the DevTools protocol over --remote-debugging-pipe
# (Runtime.evaluate of document.documentElement.outerHTML, python3 below),
# and so does the screenshot (Page.captureScreenshot): --screenshot picks
# its own moment, and on a 1 kHz run it caught the page before /history
# had arrived.
set -euo pipefail

cd "$(dirname "$0")/.."
mode=demo
if [ "${1:-}" = --rig ]; then
    mode=rig
    shift
fi
shot=${1:-target/dashboard.png}

if ! command -v chromium >/dev/null 2>&1; then
    echo "check-dashboard: skipped (chromium is not installed)"
    exit 0
fi

command -v python3 >/dev/null || { echo "check-dashboard: python3 not found" >&2; exit 2; }
work=$(mktemp -d)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    rm -rf "$work"
}
trap cleanup EXIT

if [ "$mode" = demo ]; then
    cargo build --release -q -p ehvs-live --example live_demo
    target/release/examples/live_demo --addr 127.0.0.1:0 --hz 10 --seconds 20 --linger 15 \
        >"$work/demo.out" 2>"$work/demo.err" &
    pids+=("$!")
    url=
    for _ in $(seq 100); do
        url=$(head -n1 "$work/demo.out" 2>/dev/null || true)
        [ -n "$url" ] && break
        sleep 0.1
    done
    case "$url" in
        http://127.0.0.1:*/) ;;
        *) echo "check-dashboard: the demo did not start: $(cat "$work/demo.err")" >&2; exit 1 ;;
    esac
    echo "check-dashboard: demo at $url ($(sed -n 2p "$work/demo.out"))"
    sleep 3
else
    cargo build --release -q -p ehvs-cli
    cargo build --release -q -p ehvs-conformance --example controller_files
    target/release/examples/controller_files "$work" >/dev/null
    scale=2
    target/release/ehvs rig-server --listen 127.0.0.1:0 --time-scale "$scale" \
        >"$work/srv.out" 2>"$work/srv.err" &
    pids+=("$!")
    addr=
    for _ in $(seq 100); do
        addr=$(sed -n '1s/.*listening on //p' "$work/srv.out" 2>/dev/null || true)
        [ -n "$addr" ] && break
        sleep 0.1
    done
    case "$addr" in
        127.0.0.1:*) ;;
        *) echo "check-dashboard: rig-server did not start: $(cat "$work/srv.err")" >&2; exit 1 ;;
    esac
    # Run from $work, so that the page names the files as the README does.
    run_args=(run --modbus "$addr" --inverse inverse.toml --pid pid.toml
              --time-scale "$scale" --duration 100 --dashboard 127.0.0.1:0)
    echo "check-dashboard: ehvs rig-server --listen $addr --time-scale $scale"
    echo "check-dashboard: ehvs ${run_args[*]}"
    ehvs=$PWD/target/release/ehvs
    (cd "$work" && exec "$ehvs" "${run_args[@]}" >run.out 2>run.err) &
    run_pid=$!
    pids+=("$run_pid")
    url=
    for _ in $(seq 100); do
        url=$(sed -n 's/^dashboard: //p' "$work/run.err" | head -n1)
        [ -n "$url" ] && break
        sleep 0.1
    done
    case "$url" in
        http://127.0.0.1:*/) ;;
        *) echo "check-dashboard: ehvs run did not serve a dashboard: $(cat "$work/run.err")" >&2; exit 1 ;;
    esac
    echo "check-dashboard: dashboard at $url"
    # The dumps come 3.5 s after the browser opens the page: ~40 s into the run.
    sleep 36
fi

chrome_flags=(--headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run
              --window-size=1600,1000 --user-data-dir="$work/profile")

python3 - "$url" "$work" "${chrome_flags[@]}" <<'PY'
import base64, json, os, re, subprocess, sys, time

url, work, flags = sys.argv[1], sys.argv[2], sys.argv[3:]

# --remote-debugging-pipe: Chromium reads commands on fd 3 and writes
# replies on fd 4, each a JSON text ended by a NUL byte.
to_chrome_r, to_chrome_w = os.pipe()
from_chrome_r, from_chrome_w = os.pipe()
def child_fds():
    # In the child, after the fork: the pipe ends onto fds 3 and 4 (via
    # fresh copies, so that neither overwrites the other).
    r, w = os.dup(to_chrome_r), os.dup(from_chrome_w)
    os.dup2(r, 3)
    os.dup2(w, 4)
chrome = subprocess.Popen(["chromium", *flags, "--remote-debugging-pipe", "about:blank"],
                          pass_fds=(3, 4), preexec_fn=child_fds,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
os.close(to_chrome_r)
os.close(from_chrome_w)
buf = b""
next_id = 0

def call(method, params=None, session=None):
    global buf, next_id
    next_id += 1
    msg = {"id": next_id, "method": method, "params": params or {}}
    if session:
        msg["sessionId"] = session
    os.write(to_chrome_w, json.dumps(msg).encode() + b"\0")
    while True:
        while b"\0" not in buf:
            chunk = os.read(from_chrome_r, 1 << 16)
            if not chunk:
                sys.exit("check-dashboard: chromium closed the pipe")
            buf += chunk
        raw, buf = buf.split(b"\0", 1)
        reply = json.loads(raw)
        if reply.get("id") == next_id:
            if "error" in reply:
                sys.exit(f"check-dashboard: {method}: {reply['error']}")
            return reply["result"]

def dom(session):
    r = call("Runtime.evaluate", {"expression": "document.documentElement.outerHTML",
                                  "returnByValue": True}, session)
    return r["result"]["value"]

try:
    target = call("Target.createTarget", {"url": url})["targetId"]
    session = call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    time.sleep(2.5)
    first = dom(session)
    time.sleep(1.0)
    second = dom(session)
    shot = call("Page.captureScreenshot", {"format": "png"}, session)["data"]
    call("Browser.close")
finally:
    chrome.wait(timeout=30)

for name, html in (("dom1", first), ("dom2", second)):
    with open(os.path.join(work, name + ".html"), "w") as f:
        f.write(html)
with open(os.path.join(work, "cdp.png"), "wb") as f:
    f.write(base64.b64decode(shot))

def chart(html, cid):
    m = re.search(r'<svg id="chart-%s"[^>]*>.*?</svg>' % cid, html, re.S)
    if not m:
        sys.exit(f"check-dashboard: no chart-{cid}")
    svg = m.group(0)
    points = re.search(r'data-points="(\d+)"', svg)
    last_k = re.search(r'data-last-k="(-?\d+)"', svg)
    paths = dict(re.findall(r'<path class="line (\w+)" d="([^"]*)"', svg))
    return (int(points.group(1)) if points else 0, int(last_k.group(1)) if last_k else -1, paths)

fail = []
for cid, line in (("flow", "y"), ("command", "v"), ("error", "e")):
    p1, k1, paths1 = chart(first, cid)
    p2, k2, paths2 = chart(second, cid)
    d1, d2 = paths1.get(line, ""), paths2.get(line, "")
    print(f"check-dashboard: chart-{cid}: {p1} -> {p2} points, last cycle {k1} -> {k2}, "
          f"{line} path {len(d1)} -> {len(d2)} chars")
    if p1 <= 0 or not d1.startswith("M"):
        fail.append(f"chart-{cid} did not draw")
    if k2 <= k1 or d1 == d2:
        fail.append(f"chart-{cid}: the two dumps one second apart plot the same data")
for ov in ("flow", "command", "error"):
    if not re.search(r'<svg id="overview-%s"[^>]*data-buckets="[1-9]' % ov, second):
        fail.append(f"overview-{ov} did not draw")
if fail:
    sys.exit("check-dashboard: FAILED: " + "; ".join(fail))
print("check-dashboard: charts drew and moved between the dumps")
PY

if [ "$mode" = rig ]; then
    rc=0
    wait "$run_pid" || rc=$?
    grep -E "^ehvs run:|io errors|sample slips|final safe command|tracking_(rms|max)" "$work/run.out" \
        | sed 's/^/check-dashboard: run: /'
    if [ "$rc" -ne 0 ] || ! grep -q "^io errors: 0 cycles" "$work/run.out" \
        || ! grep -q "^sample slips: 0$" "$work/run.out"; then
        echo "check-dashboard: FAILED: the run ended with exit status $rc: $(cat "$work/run.err")" >&2
        exit 1
    fi
fi

mkdir -p "$(dirname "$shot")"
cp "$work/cdp.png" "$shot"
echo "check-dashboard: screenshot $shot"
echo "check-dashboard: ok"
