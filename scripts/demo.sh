#!/usr/bin/env bash
# make demo: start vantaged on a temp data dir (embedded SQLite), upload the
# Delft roof waypoints (derived from ../shared/data, see data/README.md), run
# a route job with live progress, export the mission into ./out/, stop.
set -euo pipefail
BUILD="${1:-build}"
VANTAGED="$BUILD/server/vantaged"
VANTAGE="$BUILD/clients/cli/vantage"
DATA="$(mktemp -d -t vantage-demo-XXXXXX)"
PORT_FILE="$DATA/port"
mkdir -p out

"$VANTAGED" --listen 127.0.0.1:0 --port-file "$PORT_FILE" --data-dir "$DATA/data" \
  --workers 2 --log-level warn 2> "$DATA/vantaged.log" &
PID=$!
cleanup() {
  kill -TERM "$PID" 2>/dev/null || true
  wait "$PID" 2>/dev/null || true
  rm -rf "$DATA"
}
trap cleanup EXIT
for _ in $(seq 100); do [ -s "$PORT_FILE" ] && break; sleep 0.05; done
export VANTAGE_SERVER="127.0.0.1:$(cat "$PORT_FILE")"
"$VANTAGE" health > /dev/null

echo "== vantaged serving on $VANTAGE_SERVER (data dir $DATA/data)"
echo "== upload: 160 roof waypoints over the Delft AHN3 area (EPSG:7415)"
SCENE=$("$VANTAGE" scene upload --kind waypoints --crs EPSG:7415 --name delft-roofs \
  data/demo/delft_roof_waypoints.csv | tee /dev/stderr | tail -n 1)

echo "== route job: take off in the street at (84900, 447500, 0), visit every waypoint, return"
JOB=$("$VANTAGE" job submit --type route --scene "$SCENE" \
  --set takeoff.x=84900 --set takeoff.y=447500 --set takeoff.z=0 \
  --set time_budget_s=5 --set seed=1 | tail -n 1)
"$VANTAGE" job watch "$JOB"

echo "== result"
"$VANTAGE" job get "$JOB"
"$VANTAGE" mission get "$JOB" | awk "NR <= 8"
echo "   ..."
"$VANTAGE" mission export "$JOB" --format json --out-dir out
"$VANTAGE" mission export "$JOB" --format csv --out-dir out
echo "== done: missions in ./out/"
