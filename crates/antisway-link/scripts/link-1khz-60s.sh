#!/usr/bin/env bash
# Measured run for docs/performance.md: host and emulated board as two processes over a
# pseudo-terminal (or UDP loopback), 1 kHz, 60 s, fuzzy PID on paper-calm. Prints a
# Markdown table row.
# Usage: crates/antisway-link/scripts/link-1khz-60s.sh pty|udp [extra args for both, e.g. --realtime 50]
set -euo pipefail
KIND=${1:?pty or udp}; shift
BIN=${ANTISWAY:-target/debug/antisway}
OUT=$(mktemp -d)
if [ "$KIND" = udp ]; then WHERE=(--udp 127.0.0.1:0); else WHERE=(--pty); fi
"$BIN" board-sim "${WHERE[@]}" --rate 1000 --duration 60 --wait-for-host 10 --summary "$OUT/board.json" "$@" \
    > "$OUT/board.out" 2> "$OUT/board.err" &
BOARD=$!
for _ in $(seq 50); do [ -s "$OUT/board.out" ] && break; sleep 0.1; done
if [ "$KIND" = udp ]; then
    PEER=(--udp "$(head -1 "$OUT/board.out" | awk '{print $3}')")
else
    PEER=(--port "$(head -1 "$OUT/board.out" | awk '{print $4}')")
fi
"$BIN" hil "${PEER[@]}" --rate 1000 --controller fuzzy-pid --duration 59.9 --quiet \
    --summary "$OUT/host.json" "$@" 2> "$OUT/host.err"
wait "$BOARD"
LOAD=$(cut -d' ' -f1-3 /proc/loadavg)
python3 - "$OUT" "$LOAD" "$KIND $*" <<'PY'
import json, sys
d, load, extra = sys.argv[1], sys.argv[2], sys.argv[3]
b = json.load(open(f"{d}/board.json")); h = json.load(open(f"{d}/host.json"))
p, j, t, rt = h["loop_period"], h["loop_jitter"], b["tick_lateness"], h["command_round_trip"]
print("| options | load avg (1/5/15 min) | board frames sent | host frames accepted / bad / lost | host frames sent | board accepted / bad / lost | late answers | host period p50/p99/max (ms) | host jitter p50/p99/max (ms) | board tick lateness p50/p99/max (ms) | round trip p50/p99 (ms) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
print(f"| {extra} | {load} | {b['frames_sent']} | {h['telemetry_accepted']} / {h['rx']['bad_frames']} / {h['rx']['lost']} | {h['frames_sent']} "
      f"| {b['rx']['frames_ok']} / {b['rx']['bad_frames']} / {b['rx']['lost']} | {b['late_answers']} of {b['telemetry_sent_ticks']} "
      f"| {p['p50_ms']:.3f} / {p['p99_ms']:.3f} / {p['max_ms']:.3f} | {j['p50_ms']:.3f} / {j['p99_ms']:.3f} / {j['max_ms']:.3f} "
      f"| {t['p50_ms']:.3f} / {t['p99_ms']:.3f} / {t['max_ms']:.3f} | {rt['p50_ms']:.3f} / {rt['p99_ms']:.3f} |")
print(f"(outcome {h['outcome']['kind']}, host cycles {h['cycles']}, controller steps {h['controller_steps']}, board overruns {b['overruns']}, "
      f"dropped by injection {b['dropped']}, dropped on a full output buffer: board {b['tx_buffer_full']}, host {h['tx_buffer_full']})")
PY
rm -rf "$OUT"
