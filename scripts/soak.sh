#!/usr/bin/env bash
# One-hour soak of the online guard at 1 kHz: one `slipguard sidecar` runs the whole time
# while `slipguard sim` plays the paper's Task 1 (which the guard corrects) again and again,
# each run a new robot process (a new publisher the sidecar must pick up). Every 10 s the
# sidecar's resident memory is sampled; at the end the sidecar is stopped with SIGTERM and
# its statistics (cycle-time percentiles, overruns, states, rejections) are summarised with
# the memory trend and the robots' results.
#
#   scripts/soak.sh [SECONDS] [OUT_DIR]     (default 3600 s, target/soak)
#
# Run it on an otherwise idle machine: the percentiles are the machine's as much as ours.
set -euo pipefail
secs="${1:-3600}"
out="${2:-target/soak}"
bin="${SLIPGUARD_BIN:-target/release/slipguard}"
[ -x "$bin" ] || cargo build --release -p slipguard-rt --bin slipguard
mkdir -p "$out"
"$bin" scenario --out "$out/task1" task1 >/dev/null
prefix="slipguard_soak_$$"
# SLIPGUARD_SOAK_RT=1: the sidecar with the real-time set-up (memory locked, SCHED_FIFO 80,
# pinned to the last CPU), as it would run beside a Franka control loop.
rt_args=()
if [ "${SLIPGUARD_SOAK_RT:-0}" = 1 ]; then
  rt_args=(--lock-memory --priority 80 --cpu $(( $(nproc) - 1 )))
fi
"$bin" sidecar --quiet --prefix "$prefix" --grasp "$out/task1/grasp.toml" \
  --stats "$out/sidecar.json" "${rt_args[@]}" </dev/null &
car=$!
trap 'kill -9 $car 2>/dev/null || true' EXIT
sleep 1
: > "$out/rss.txt"
: > "$out/runs.txt"
start=$(date +%s)
next_sample=$start
runs=0
failed=0
while [ $(( $(date +%s) - start )) -lt "$secs" ]; do
  if ! kill -0 $car 2>/dev/null; then
    echo "the sidecar died after $(( $(date +%s) - start )) s" >&2
    exit 1
  fi
  if "$bin" sim --quiet --prefix "$prefix" --trajectory "$out/task1/trajectory.csv" \
      --preroll-ms 100 --summary "$out/sim.json" --log "$out/executed.csv" </dev/null; then
    runs=$((runs + 1))
    # Each run's executed trajectory, re-analysed from scratch: clean or not.
    if "$bin" analyze --grasp "$out/task1/grasp.toml" --trajectory "$out/executed.csv" \
        >/dev/null 2>&1; then echo "clean" >> "$out/runs.txt"; else echo "slips" >> "$out/runs.txt"; fi
  else
    failed=$((failed + 1))
  fi
  now=$(date +%s)
  if [ "$now" -ge "$next_sample" ]; then
    # seconds, VmRSS, RssAnon (heap and stacks), RssShmem (the iceoryx2 segments), kB
    echo "$((now - start)) $(awk '/^(VmRSS|RssAnon|RssShmem):/ {printf "%s ", $2}' /proc/$car/status)" \
      >> "$out/rss.txt"
    next_sample=$((now + 10))
  fi
done
kill -TERM $car
wait $car || true
trap - EXIT
python3 - "$out" "$runs" "$failed" <<'PY'
import json, sys
out, runs, failed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
s = json.load(open(f"{out}/sidecar.json"))
rss = [tuple(map(int, l.split())) for l in open(f"{out}/rss.txt") if l.strip()]
verdicts = [l.strip() for l in open(f"{out}/runs.txt")]
c = s["cycle_ns"]
summary = {
    "seconds": rss[-1][0] if rss else 0,
    "realtime": s.get("realtime"),
    "cycles": s["cycles"],
    "overruns": s["overruns"],
    "cycle_us": {k: round(c[k] / 1e3, 1) for k in ("p50", "p99", "p999", "max") if k in c},
    "states": dict(zip(["OK", "CORRECTED", "UNRESOLVED", "STALE_INPUT", "BAD_INPUT"], s["states"])),
    "rejected_inputs": s["rejected_inputs"],
    "corrections": s["corrections"],
    "robot_runs": runs, "robot_runs_failed": failed,
    "runs_clean": verdicts.count("clean"), "runs_slipping": verdicts.count("slips"),
    "rss_kib_first_last_max": [rss[0][1], rss[-1][1], max(r[1] for r in rss)] if rss else None,
    "rss_anon_kib_first_last_max": [rss[0][2], rss[-1][2], max(r[2] for r in rss)] if rss else None,
    "rss_shmem_kib_first_last": [rss[0][3], rss[-1][3]] if rss else None,
}
# Growth after the first minute (start-up, the first runs touching the guard's buffers):
# the anonymous memory's slope over the rest, kB per hour.
late = [r for r in rss if r[0] >= 60]
if len(late) >= 2 and late[-1][0] > late[0][0]:
    summary["rss_anon_growth_kib_per_h_after_60s"] = round(
        (late[-1][2] - late[0][2]) * 3600 / (late[-1][0] - late[0][0]), 1)
json.dump(summary, open(f"{out}/summary.json", "w"), indent=2)
print(json.dumps(summary, indent=2))
PY
