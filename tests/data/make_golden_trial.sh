#!/usr/bin/env bash
# Records tests/data/charlie_trial.mcap, the golden trial the identification, log and replay
# tests read: helmtune-agent on the shipped config/charlie.json (simulated vessel: 40 deg/s
# servo, 2 Hz compass with 0.5 deg noise, waves), 10x real time, driven with helmtune-ctl:
# hold 90 deg, the relay experiment, approval of its proposal, a validation step on the Euler
# estimator, then one on the Kalman filter, then a clean stop. Rerun it (./dev build first)
# when the IDL changes: the tests check the file against itself and the official MCAP reader,
# not against numbers of one recording.
#   tests/data/make_golden_trial.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
agent=$build/onboard/helmtune-agent
ctl=$build/onboard/ctl/helmtune-ctl
for p in "$agent" "$ctl"; do
  [ -x "$p" ] || { echo "make_golden_trial: $p is missing: ./dev build first" >&2; exit 1; }
done
work=$(mktemp -d)
domain=$((200 + RANDOM % 30))
speed=10
"$agent" --config "$root/config/charlie.json" --speed "$speed" --duration 1500 \
  --domain "$domain" --vehicle charlie --state-dir "$work/state" --record-dir "$work/logs" \
  >"$work/agent.log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
c() { "$ctl" --domain "$domain" --vehicle charlie --timeout 20 "$@"; }
# The agent refuses an experiment or a validation until the heading has settled: ask again.
retry() { for _ in $(seq 60); do c "$@" && return 0; sleep 1; done; return 1; }
wait_trial() { sleep "$(awk -v t="$1" -v k="$speed" 'BEGIN { print t / k }')"; }  # $1 s of trial time

c heading 90
retry experiment
proposal=$(c watch --topics proposal --count 1 --duration 120 --heartbeat)
id=$(printf '%s\n' "$proposal" | sed -n 's/.* id=\([0-9]*\).*/\1/p' | head -n 1)
[ -n "$id" ] || { echo "make_golden_trial: no proposal: $proposal" >&2; exit 1; }
c approve "$id"
wait_trial 30
c estimator EB
retry validate
wait_trial 60
c estimator KF
retry validate --step -30
wait_trial 60
kill -TERM "$pid"
wait "$pid" || true
trap 'rm -rf "$work"' EXIT
files=("$work"/logs/*.mcap)
[ ${#files[@]} -eq 1 ] || { echo "make_golden_trial: expected one recording, got ${#files[@]}" >&2; exit 1; }
cp "${files[0]}" "$root/tests/data/charlie_trial.mcap"
ls -l "$root/tests/data/charlie_trial.mcap"
grep -E "accepted|rejected|identified|proposal|gains|->" "$work/agent.log" | head -n 40
